#include "semfield/sim/view_synthesis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/geometry/segment_shadows.h"

namespace semfield {

void ViewRenderOptions::Check(std::string_view prefix) const {
  detector.Check(std::string(prefix) + "detector.");
  bse.Check();
  if (bse.SegmentCount() != detector.SegmentCount())
    ThrowSettingError(prefix, "bse", "needs one parameter set per detector segment");
  if (detector.SegmentCount() > kMaxSegments)
    ThrowSettingError(prefix, "detector.segment_azimuths_deg",
                      "at most " + std::to_string(kMaxSegments) + " segments");
  if (shadow_rays_per_segment < 1) ThrowSettingError(prefix, "shadow_rays", "must be >= 1");
  if (!(bse_noise_sigma >= 0) || !std::isfinite(bse_noise_sigma))
    ThrowSettingError(prefix, "bse_noise_sigma", "must be >= 0");
  if (!(shadow_offset_um > 0)) ThrowSettingError(prefix, "shadow_offset_um", "must be > 0");
  se.Check(std::string(prefix) + "se.");
}

namespace {

// Stream identifiers of the counter-based random numbers.
enum Stream : std::uint64_t { kShadow = 1, kBseNoise = 2, kSeNoise = 3 };

std::uint8_t Quantize(double value) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0));
}

}  // namespace

ViewTruth RenderView(const RayCaster& scene, const Camera& camera, int view_index,
                     const ViewRenderOptions& options,
                     std::vector<std::atomic<std::uint8_t>>* visible) {
  options.Check();
  const int width = camera.width(), height = camera.height();
  const int segments = options.bse_images ? options.detector.SegmentCount() : 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const BseForwardModel model(options.detector.segment_azimuths_deg);
  const SegmentShadowSampler sampler(options.detector, camera.R(), options.shadow_rays_per_segment);
  const std::uint64_t seed =
      counter_random::Hash(options.seed, static_cast<std::uint64_t>(view_index));

  ViewTruth truth;
  truth.depth = FloatImage::Constant(height, width, nan);
  truth.normal_x = truth.normal_y = truth.normal_z = truth.depth;
  truth.occluded.assign(segments, FloatImage::Zero(height, width));
  truth.shadow.assign(segments, FloatImage::Zero(height, width));
  truth.shadow_free.assign(segments, FloatImage::Zero(height, width));
  truth.segments.assign(segments, ByteImage::Zero(height, width));
  // SE inputs: the normal in the §6 camera frame, z-depth in µm and the surface albedo.
  FloatImage m_x, m_y, m_z, albedo;
  if (options.se_image) {
    m_x = m_y = m_z = truth.depth;
    albedo = FloatImage::Ones(height, width);
  }

  // Pass 1: what each pixel sees, F, and the SE inputs.
  std::vector<Eigen::Vector3d> points(static_cast<size_t>(width) * height);
#pragma omp parallel for schedule(dynamic, 8)
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const Ray ray = camera.PixelCentreRay(col, row);
      const RayHit hit = scene.Intersect(ray);
      if (!hit.Hit()) continue;
      if (visible && hit.triangle >= 0)
        (*visible)[hit.triangle].store(1, std::memory_order_relaxed);
      const Eigen::Vector3d p = ray.At(hit.t);
      const Eigen::Vector3d& n = hit.normal;
      points[static_cast<size_t>(row) * width + col] = p;
      truth.depth(row, col) = static_cast<float>(camera.WorldToCamera(p).z());
      truth.normal_x(row, col) = static_cast<float>(n.x());
      truth.normal_y(row, col) = static_cast<float>(n.y());
      truth.normal_z(row, col) = static_cast<float>(n.z());
      for (int s = 0; s < segments; ++s)
        truth.shadow_free[s](row, col) =
            static_cast<float>(model.Evaluate(options.bse, s, n, camera.R()));
      if (options.se_image) {
        const Eigen::Vector3d m = BseCameraNormal(n, camera.R());
        m_x(row, col) = static_cast<float>(m.x());
        m_y(row, col) = static_cast<float>(m.y());
        m_z(row, col) = static_cast<float>(m.z());
        albedo(row, col) = static_cast<float>(SeAlbedo(options.se, p, options.seed));
      }
    }
  }

  // Pass 2: occluded fractions, a tile of 4 × 4 pixels at a time (their rays through one
  // stratum share a packet), rows of tiles handed out dynamically (their cost varies a lot).
  constexpr int kTile = 4;
  static_assert(kTile * kTile <= SegmentShadowSampler::kMaxGroup);
  const int tile_rows = segments > 0 ? (height + kTile - 1) / kTile : 0;
#pragma omp parallel for schedule(dynamic, 1)
  for (int tile_row = 0; tile_row < tile_rows; ++tile_row) {
    for (int col0 = 0; col0 < width; col0 += kTile) {
      // The tile's pixels that see the mesh, as points; only their random streams differ
      // from segment to segment.
      std::array<std::pair<int, int>, kTile * kTile> pixel;
      std::array<ShadowPoint, kTile * kTile> group;
      int count = 0;
      for (int row = tile_row * kTile; row < std::min(height, (tile_row + 1) * kTile); ++row)
        for (int col = col0; col < std::min(width, col0 + kTile); ++col)
          if (std::isfinite(truth.depth(row, col))) {
            pixel[count] = {row, col};
            group[count++] = {points[static_cast<std::size_t>(row) * width + col],
                              Eigen::Vector3d(truth.normal_x(row, col), truth.normal_y(row, col),
                                              truth.normal_z(row, col))
                                  .normalized()};
          }
      std::array<double, kTile * kTile> fractions;
      for (int s = 0; s < segments; ++s) {
        for (int g = 0; g < count; ++g)
          group[g].random = counter_random::Hash(
              seed, kShadow, static_cast<std::uint64_t>(pixel[g].first) * width + pixel[g].second,
              s);
        sampler.OccludedFractions(scene, s, {group.data(), static_cast<size_t>(count)},
                                  options.shadow_offset_um, options.shadow_early_out,
                                  {fractions.data(), static_cast<size_t>(count)});
        for (int g = 0; g < count; ++g)
          truth.occluded[s](pixel[g].first, pixel[g].second) = static_cast<float>(fractions[g]);
      }
    }
  }

  // Pass 3: shadows, noise, 8 bits.
#pragma omp parallel for schedule(static)
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const std::uint64_t pixel = static_cast<std::uint64_t>(row) * width + col;
      const bool hit = std::isfinite(truth.depth(row, col));
      for (int s = 0; s < segments; ++s) {
        double value = 0;
        if (hit) {
          const double F = truth.shadow_free[s](row, col);
          const double psi = truth.occluded[s](row, col) * std::max(F - options.bse.c[s], 0.0);
          truth.shadow[s](row, col) = static_cast<float>(psi);
          value = F - psi;
        }
        const double noise =
            options.bse_noise_sigma *
            counter_random::Gaussian(counter_random::Hash(seed, kBseNoise, pixel, 2 * s),
                                     counter_random::Hash(seed, kBseNoise, pixel, 2 * s + 1));
        truth.segments[s](row, col) = Quantize(value + noise);
      }
    }
  }

  if (options.se_image) {
    // Pixel size in µm at the image centre (exact for orthographic cameras).
    // Scene units per pixel; for a pinhole camera at the mean depth of the view.
    double se_pixel_size = camera.PixelSizeX();
    if (camera.projection() == Projection::kPinhole) {
      double sum = 0;
      int count = 0;
      for (float z : truth.depth.reshaped())
        if (std::isfinite(z)) sum += z, ++count;
      se_pixel_size = (count ? sum / count : 1.0) / camera.K()(0, 0);
    }
    const FloatImage signal =
        RenderSeSignal(options.se, {&m_x, &m_y, &m_z, &truth.depth, &albedo, se_pixel_size});
    ByteImage se(height, width);
#pragma omp parallel for schedule(static)
    for (int row = 0; row < height; ++row)
      for (int col = 0; col < width; ++col) {
        const std::uint64_t pixel = static_cast<std::uint64_t>(row) * width + col;
        const double noise =
            options.se.noise_sigma *
            counter_random::Gaussian(counter_random::Hash(seed, kSeNoise, pixel, 0),
                                     counter_random::Hash(seed, kSeNoise, pixel, 1));
        se(row, col) = Quantize(signal(row, col) + noise);
      }
    truth.se = std::move(se);
  }
  return truth;
}

}  // namespace semfield
