#include "semfield/train/model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "semfield/render/compositing.h"
#include "semfield/render/ray_marcher.h"

namespace semfield {

namespace {
constexpr std::size_t kRenderBatch = 8192;  // rays marched and evaluated together
}  // namespace

MemoryEstimate EstimateViewMapMemory(const TrainingOptions& options, const Dataset& dataset,
                                     int stride) {
  MemoryEstimate estimate;
  if (stride <= 0) return estimate;
  const double pixels = std::ceil(static_cast<double>(dataset.Width()) / stride) *
                        std::ceil(static_cast<double>(dataset.Height()) / stride);
  // Per pixel: the ray, its window and result; the maps (depth, opacity, normal, and three
  // per segment).
  const double per_pixel = sizeof(Ray) + sizeof(RenderedRay) + 3 * sizeof(float) +
                           (5.0 + 3 * dataset.SegmentCount()) * sizeof(float);
  estimate.Add("output.view_map_stride", "one view's maps", pixels * per_pixel);
  const double longest_ray = options.LongestRaySamples();
  // A batch's samples: t, Δ, position, f, ∇f (9 floats), and their per-ray buffers.
  estimate.Add("render.step", "a rendering batch's samples",
               kRenderBatch * longest_ray * (9 + 3) * sizeof(float));
  return estimate;
}

std::vector<RenderedRay> Model::RenderRays(std::span<const Ray> rays,
                                           const RayCaster* surface) const {
  const NeusSettings neus = this->neus();
  RaySampleBatch batch;
  std::vector<float> sdf, gradient;
  // Composites rays[r] (within windows[r] if given) into out[r], for r in a batch.
  auto composite = [&](std::span<const Ray> part, std::span<const Eigen::Vector2f> windows,
                       RenderedRay* out) {
    MarchRays(part, scene_.training_box, &occupancy_, march_, 0, batch, windows);
    const std::size_t n = batch.SampleCount();
    sdf.resize(n);
    gradient.resize(3 * n);
    field_->ForwardWithGradient(batch.position.data(), n, sdf.data(), gradient.data());
#pragma omp parallel for schedule(dynamic, 64)
    for (std::int64_t r = 0; r < static_cast<std::int64_t>(part.size()); ++r) {
      const std::int64_t b = batch.ray_begin[r];
      const RaySamplesView<float> samples{sdf.data() + b, gradient.data() + 3 * b,
                                          batch.t.data() + b, batch.step.data() + b,
                                          static_cast<int>(batch.ray_begin[r + 1] - b)};
      const auto c = CompositeRay<float>(samples, part[r].direction.cast<float>(), neus);
      out[r] = {c.depth, c.opacity, c.Normal()};
    }
  };
  std::vector<RenderedRay> out(rays.size());
  std::vector<Eigen::Vector2f> windows;
  std::vector<float> hit_t;
  std::vector<Ray> rest_rays;
  std::vector<Eigen::Vector2f> rest_windows;
  std::vector<std::size_t> rest_index;
  std::vector<RenderedRay> rest_out;
  for (std::size_t first = 0; first < rays.size(); first += kRenderBatch) {
    const std::span<const Ray> part =
        rays.subspan(first, std::min(kRenderBatch, rays.size() - first));
    if (!surface) {
      composite(part, {}, out.data() + first);
      continue;
    }
    const float before = static_cast<float>(kSurfaceWindowSteps * march_.step);
    windows.assign(part.size(), Eigen::Vector2f(1, 0));  // empty: the ray misses
    hit_t.assign(part.size(), 0);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t r = 0; r < static_cast<std::int64_t>(part.size()); ++r) {
      const RayHit hit = surface->Intersect(part[r]);
      if (!hit.Hit()) continue;
      hit_t[r] = static_cast<float>(hit.t);
      windows[r] = Eigen::Vector2f(hit_t[r] - before, hit_t[r] + before);
    }
    composite(part, windows, out.data() + first);
    // Rays whose window did not absorb them (a blurry field, a grazing ray): again, from the
    // same start to the end of the box.
    rest_rays.clear();
    rest_windows.clear();
    rest_index.clear();
    for (std::size_t r = 0; r < part.size(); ++r)
      if (windows[r].x() < windows[r].y() && out[first + r].opacity < 1 - kSurfaceWindowLeak) {
        rest_rays.push_back(part[r]);
        rest_windows.emplace_back(windows[r].x(), std::numeric_limits<float>::infinity());
        rest_index.push_back(first + r);
      }
    rest_out.resize(rest_rays.size());
    composite(rest_rays, rest_windows, rest_out.data());
    for (std::size_t k = 0; k < rest_rays.size(); ++k) out[rest_index[k]] = rest_out[k];
  }
  return out;
}

ViewMaps Model::RenderViewMaps(int view, const ViewMapOptions& options,
                               const RayCaster* surface) const {
  const TrainingScene& scene = scene_;
  const TrainingView& tv = scene.views[view];
  const int stride = options.stride;
  const int H = (scene.height + stride - 1) / stride, W = (scene.width + stride - 1) / stride;
  std::vector<Ray> rays;
  rays.reserve(static_cast<std::size_t>(H) * W);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) rays.push_back(scene.PixelRay(view, c * stride, r * stride));
  const std::vector<RenderedRay> rendered = RenderRays(rays, surface);

  ViewMaps maps;
  maps.index = tv.index;
  maps.z_depth = FloatImage::Constant(H, W, NAN);
  maps.opacity.resize(H, W);
  for (auto& n : maps.normal) n = FloatImage::Constant(H, W, NAN);
  const BseForwardModel& model = bse_model_;
  const BseParameters params = bse_parameters();
  const int K = model.SegmentCount();
  maps.predicted.assign(K, FloatImage::Constant(H, W, NAN));
  maps.shadow.assign(K, FloatImage::Constant(H, W, NAN));
  maps.mask.assign(K, FloatImage::Zero(H, W));
  const double alpha = options.shadow_alpha;
  const bool masking = options.shadow_mask;
  const Eigen::Vector3d axis = tv.camera->ViewDirection();
  for (int r = 0; r < H; ++r) {
    for (int c = 0; c < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const RenderedRay& ray = rendered[i];
      maps.opacity(r, c) = ray.opacity;
      // Half the opacity: the ray has crossed the surface rather than grazed it.
      if (ray.opacity < 0.5f) continue;
      const double distance = ray.depth / scene.frame.scale;  // scene units along the unit ray
      maps.z_depth(r, c) = static_cast<float>(distance * rays[i].direction.dot(axis));
      const Eigen::Vector3d n = ray.normal.cast<double>();
      for (int k = 0; k < 3; ++k) maps.normal[k](r, c) = ray.normal[k];
      if (!ComputeBseAngles(n, tv.camera->R()).Valid()) continue;
      for (int q = 0; q < K; ++q) {
        const double F = model.Evaluate(params, q, n, tv.camera->R());
        maps.predicted[q](r, c) = static_cast<float>(F);
        if (!tv.HasBse()) continue;
        const double residual = std::abs(F - tv.segments[q](r * stride, c * stride));
        maps.shadow[q](r, c) = static_cast<float>(residual);
        const bool predicted = tv.predicted_shadow.At(c * stride, r * stride) >> q & 1u;
        maps.mask[q](r, c) =
            (!predicted && (!masking || residual < alpha * std::abs(params.d[q]))) ? 1.0f : 0.0f;
      }
    }
  }
  return maps;
}

}  // namespace semfield
