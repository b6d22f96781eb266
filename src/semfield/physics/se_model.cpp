#include "semfield/physics/se_model.h"
#include "semfield/core/gaussian.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "semfield/core/error.h"

namespace semfield {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

bool NonNegative(double v) { return std::isfinite(v) && v >= 0; }

std::uint64_t Mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}

// Value in [−1, 1] at an integer lattice point.
double LatticeValue(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t h = Mix(seed ^ 0x9e3779b97f4a7c15ULL);
  h = Mix(h ^ static_cast<std::uint64_t>(i));
  h = Mix(h ^ static_cast<std::uint64_t>(j));
  h = Mix(h ^ static_cast<std::uint64_t>(k));
  return static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// Trilinear value noise with a smoothstep fade: continuous, band-limited near 1/lattice.
double ValueNoise(const Eigen::Vector3d& x, std::uint64_t seed) {
  const Eigen::Vector3d f = x.array().floor();
  const std::int64_t i = static_cast<std::int64_t>(f.x()), j = static_cast<std::int64_t>(f.y()),
                     k = static_cast<std::int64_t>(f.z());
  Eigen::Vector3d t = x - f;
  t = (t.array() * t.array() * (3.0 - 2.0 * t.array())).matrix();
  double value = 0;
  for (int c = 0; c < 8; ++c) {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    const double w = (di ? t.x() : 1 - t.x()) * (dj ? t.y() : 1 - t.y()) * (dk ? t.z() : 1 - t.z());
    value += w * LatticeValue(i + di, j + dj, k + dk, seed);
  }
  return value;
}

// Separable Gaussian blur (σ in pixels), borders clamped.
FloatImage GaussianBlur(const FloatImage& image, double sigma) {
  if (sigma <= 0) return image;
  const std::vector<float> kernel = GaussianKernel(sigma);
  const int radius = static_cast<int>(kernel.size() / 2);
  const int rows = static_cast<int>(image.rows()), cols = static_cast<int>(image.cols());
  FloatImage horizontal(rows, cols), out(rows, cols);
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float acc = 0;
      for (int k = -radius; k <= radius; ++k)
        acc += kernel[k + radius] * image(r, std::clamp(c + k, 0, cols - 1));
      horizontal(r, c) = acc;
    }
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float acc = 0;
      for (int k = -radius; k <= radius; ++k)
        acc += kernel[k + radius] * horizontal(std::clamp(r + k, 0, rows - 1), c);
      out(r, c) = acc;
    }
  return out;
}

}  // namespace

void SeOptions::Check(std::string_view prefix) const {
  if (!NonNegative(gain)) ThrowSettingError(prefix, "gain", "must be >= 0");
  if (!NonNegative(exponent)) ThrowSettingError(prefix, "exponent", "must be >= 0");
  if (!NonNegative(max_tilt_deg) || max_tilt_deg >= 89.0)
    ThrowSettingError(prefix, "max_tilt_deg", "must lie in [0, 89) degrees");
  if (!NonNegative(edge_gain)) ThrowSettingError(prefix, "edge_gain", "must be >= 0");
  if (!(edge_length_um > 0) || !std::isfinite(edge_length_um))
    ThrowSettingError(prefix, "edge_length_um", "must be > 0");
  if (!(edge_step_um > 0) || !std::isfinite(edge_step_um))
    ThrowSettingError(prefix, "edge_step_um", "must be > 0");
  if (!NonNegative(edge_blur_um)) ThrowSettingError(prefix, "edge_blur_um", "must be >= 0");
  if (!NonNegative(side_gain)) ThrowSettingError(prefix, "side_gain", "must be >= 0");
  if (!std::isfinite(side_polar_deg) || !std::isfinite(side_azimuth_deg))
    ThrowSettingError(prefix, "side_polar_deg", "must be finite");
  if (!NonNegative(texture_amplitude) || texture_amplitude >= 1)
    ThrowSettingError(prefix, "texture_amplitude", "must lie in [0, 1)");
  if (!(texture_wavelength_um > 0) || !std::isfinite(texture_wavelength_um))
    ThrowSettingError(prefix, "texture_wavelength_um", "must be > 0");
  if (!NonNegative(noise_sigma)) ThrowSettingError(prefix, "noise_sigma", "must be >= 0");
}

double SeAlbedo(const SeOptions& options, const Eigen::Vector3d& point_um, std::uint64_t seed) {
  // Two octaves: the coarse one at 2× the wavelength carries most of the contrast, the fine
  // one gives stereo pixel-level detail.
  const Eigen::Vector3d x = point_um / options.texture_wavelength_um;
  const double noise = 0.65 * ValueNoise(0.5 * x, seed) + 0.35 * ValueNoise(x, seed + 1);
  return 1.0 + options.texture_amplitude * noise;
}

FloatImage RenderSeSignal(const SeOptions& options, const SeInputs& in) {
  options.Check("se.");
  const FloatImage& nx = *in.normal_x;
  const FloatImage& ny = *in.normal_y;
  const FloatImage& nz = *in.normal_z;
  const FloatImage& z = *in.z_depth_um;
  const int rows = static_cast<int>(nx.rows()), cols = static_cast<int>(nx.cols());
  const double pixel = in.pixel_size_um;

  // Edge indicator: convex curvature (divergence of the image-plane normal, x right, y up)
  // on continuous surface, and the upper side of depth steps. A step is a jump of the z-depth
  // beyond what the surface's own slope makes over the pixel (m_x/m_z per unit of x, −m_y/m_z
  // per row): a steep but smooth face is not an edge.
  const double max_slope = std::tan(89 * kDegree);  // a wall seen edge-on: finite
  FloatImage edges = FloatImage::Zero(rows, cols);
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (!std::isfinite(nx(r, c))) continue;
      const double mz = std::max(static_cast<double>(nz(r, c)), 1e-6);
      const double slope_x = std::clamp(nx(r, c) / mz, -max_slope, max_slope) * pixel;
      const double slope_row = -std::clamp(ny(r, c) / mz, -max_slope, max_slope) * pixel;
      // z-depth of the neighbour (dr, dc) beyond the tangent plane's: > 0 lies farther away.
      auto excess = [&](int dr, int dc) {
        return z(r + dr, c + dc) - z(r, c) - (dc * slope_x + dr * slope_row);
      };
      auto continuous = [&](int dr, int dc) {
        const int rr = r + dr, cc = c + dc;
        return rr >= 0 && rr < rows && cc >= 0 && cc < cols && std::isfinite(nx(rr, cc)) &&
               std::abs(excess(dr, dc)) < options.edge_step_um;
      };
      double edge = 0;
      double divergence = 0;
      for (const auto& [dr, dc] : {std::pair{0, 1}, {0, -1}, {1, 0}, {-1, 0}}) {
        const int rr = r + dr, cc = c + dc;
        if (rr < 0 || rr >= rows || cc < 0 || cc >= cols) continue;
        if (!std::isfinite(nx(rr, cc)) || excess(dr, dc) > options.edge_step_um) {
          edge = 1;  // the neighbour is far below (or nothing): this pixel is on a rim
        }
      }
      if (continuous(0, 1) && continuous(0, -1))
        divergence += (nx(r, c + 1) - nx(r, c - 1)) / (2 * pixel);
      if (continuous(1, 0) && continuous(-1, 0))
        divergence -= (ny(r + 1, c) - ny(r - 1, c)) / (2 * pixel);  // rows grow downward
      edge = std::max(edge, std::clamp(divergence * options.edge_length_um, 0.0, 1.0));
      edges(r, c) = static_cast<float>(edge);
    }
  const FloatImage spread = GaussianBlur(edges, options.edge_blur_um / pixel);

  const double min_cos = std::cos(options.max_tilt_deg * kDegree);
  const double sp = options.side_polar_deg * kDegree, sa = options.side_azimuth_deg * kDegree;
  const Eigen::Vector3d side(std::sin(sp) * std::cos(sa), std::sin(sp) * std::sin(sa),
                             std::cos(sp));
  FloatImage signal = FloatImage::Zero(rows, cols);
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (!std::isfinite(nx(r, c))) continue;
      const Eigen::Vector3d m(nx(r, c), ny(r, c), nz(r, c));
      const double cos_theta = std::max(m.z(), min_cos);
      const double tilt = options.gain * (*in.albedo)(r, c) / std::pow(cos_theta, options.exponent);
      signal(r, c) = static_cast<float>(tilt + options.edge_gain * spread(r, c) +
                                        options.side_gain * std::max(m.dot(side), 0.0));
    }
  return signal;
}

}  // namespace semfield
