#include "semfield/train/model.h"

#include <algorithm>
#include <cmath>

#include "semfield/render/compositing.h"
#include "semfield/render/neus.h"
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
  // Per pixel: the ray, its window or its cast (the hit's t and index, point, f and ∇f),
  // its result; the maps (depth, opacity, normal, and three per segment).
  const double cast = sizeof(double) + sizeof(std::size_t) + 7 * sizeof(float) + 1;
  const double per_pixel = sizeof(Ray) + sizeof(RenderedRay) + std::max(3.0 * sizeof(float), cast) +
                           (5.0 + 3 * dataset.SegmentCount()) * sizeof(float);
  estimate.Add("output.view_map_stride", "one view's maps", pixels * per_pixel);
  const double longest_ray = options.LongestRaySamples(MarchStep(options, dataset));
  // A batch's samples: t, Δ, position, f, ∇f (9 floats), and their per-ray buffers.
  estimate.Add("render.step", "a rendering batch's samples",
               kRenderBatch * longest_ray * (9 + 3) * sizeof(float));
  return estimate;
}

std::vector<RenderedRay> Model::RenderRays(std::span<const Ray> rays,
                                           const RayCaster* surface) const {
  const NeusSettings neus = this->neus();
  RaySampleBatch batch;
  FieldScratch scratch;
  std::vector<float> sdf, gradient;
  // Composites rays[r] (within windows[r] if given) into out[r], for r in a batch; with
  // `front_lost`, also the light the ray had lost before its first sample, σ(−s·f) / |cos θ|
  // there (the leak of the window's front; 0 for a ray without samples).
  auto composite = [&](std::span<const Ray> part, std::span<const Eigen::Vector2f> windows,
                       RenderedRay* out, float* front_lost = nullptr) {
    MarchRays(part, scene_.training_box, &occupancy_, march_, 0, batch, windows);
    const std::size_t n = batch.SampleCount();
    sdf.resize(n);
    gradient.resize(3 * n);
    field_->ForwardWithGradient(batch.position.data(), n, sdf.data(), gradient.data(), scratch);
#pragma omp parallel for schedule(dynamic, 64)
    for (std::int64_t r = 0; r < static_cast<std::int64_t>(part.size()); ++r) {
      const std::int64_t b = batch.ray_begin[r];
      const int count = static_cast<int>(batch.ray_begin[r + 1] - b);
      const RaySamplesView<float> samples{sdf.data() + b, gradient.data() + 3 * b,
                                          batch.t.data() + b, batch.step.data() + b, count};
      const Eigen::Vector3f direction = part[r].direction.cast<float>();
      const auto c = CompositeRay<float>(samples, direction, neus);
      out[r] = {c.depth, c.opacity, c.Normal()};
      if (!front_lost) continue;
      front_lost[r] = 0;
      if (count == 0) continue;
      const Eigen::Map<const Eigen::Vector3f> g(gradient.data() + 3 * b);
      const float cosine = std::abs(g.dot(direction)) / std::max(g.norm(), 1e-12f);
      front_lost[r] =
          Logistic(-static_cast<float>(neus.s) * sdf[b]) / std::max(cosine, kGrazingCosine);
    }
  };
  std::vector<RenderedRay> out(rays.size());
  std::vector<Eigen::Vector2f> windows;
  std::vector<float> front_lost;
  std::vector<Ray> rest_rays;
  std::vector<std::size_t> rest_index;
  std::vector<RenderedRay> rest_out;
  const double step = march_.step;
  // Windows are sized for a tenth of the leak that sends a ray round again.
  const double log_leak = std::log(10 / kSurfaceWindowLeak);
  for (std::size_t first = 0; first < rays.size(); first += kRenderBatch) {
    const std::span<const Ray> part =
        rays.subspan(first, std::min(kRenderBatch, rays.size() - first));
    if (!surface) {
      composite(part, {}, out.data() + first);
      continue;
    }
    windows.assign(part.size(), Eigen::Vector2f(1, 0));  // empty: the ray misses
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t r = 0; r < static_cast<std::int64_t>(part.size()); ++r) {
      const RayHit hit = surface->Intersect(part[r]);
      if (!hit.Hit()) continue;
      const double cosine = std::max(std::abs(hit.normal.dot(part[r].direction)),
                                     static_cast<double>(kGrazingCosine));
      const double reach = std::min((log_leak - std::log(cosine)) / (neus.s * cosine) + step,
                                    kSurfaceWindowSteps * step);
      windows[r] =
          Eigen::Vector2f(static_cast<float>(hit.t - reach), static_cast<float>(hit.t + reach));
    }
    front_lost.resize(part.size());
    composite(part, windows, out.data() + first, front_lost.data());
    // Rays the window did not absorb, or that entered it with light already lost: again,
    // the whole ray.
    rest_rays.clear();
    rest_index.clear();
    for (std::size_t r = 0; r < part.size(); ++r)
      if (windows[r].x() < windows[r].y() &&
          (out[first + r].opacity < 1 - kSurfaceWindowLeak || front_lost[r] > kSurfaceWindowLeak)) {
        rest_rays.push_back(part[r]);
        rest_index.push_back(first + r);
      }
    rest_out.resize(rest_rays.size());
    composite(rest_rays, {}, rest_out.data());
    for (std::size_t k = 0; k < rest_rays.size(); ++k) out[rest_index[k]] = rest_out[k];
  }
  return out;
}

std::vector<RenderedRay> Model::CastRays(std::span<const Ray> rays,
                                         const RayCaster& surface) const {
  const std::int64_t n = static_cast<std::int64_t>(rays.size());
  std::vector<double> hit_t(rays.size(), -1);  // negative: a miss
#pragma omp parallel for schedule(dynamic, 256)
  for (std::int64_t r = 0; r < n; ++r) {
    const RayHit hit = surface.Intersect(rays[r]);
    if (hit.Hit()) hit_t[r] = hit.t;
  }
  std::vector<std::size_t> hits;
  for (std::size_t r = 0; r < rays.size(); ++r)
    if (hit_t[r] >= 0) hits.push_back(r);
  const std::int64_t m = static_cast<std::int64_t>(hits.size());
  std::vector<float> points(3 * hits.size()), sdf(hits.size()), gradient(3 * hits.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < m; ++k) {
    const Ray& ray = rays[hits[k]];
    Eigen::Map<Eigen::Vector3f>(points.data() + 3 * k) = ray.At(hit_t[hits[k]]).cast<float>();
  }
  FieldScratch scratch;
  field_->ForwardWithGradient(points.data(), hits.size(), sdf.data(), gradient.data(), scratch);

  std::vector<RenderedRay> out(rays.size());  // opacity 0 until cast
  const double half_step = 0.5 * march_.step;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < m; ++k) {
    const Eigen::Vector3d g =
        Eigen::Map<const Eigen::Vector3f>(gradient.data() + 3 * k).cast<double>();
    const Eigen::Vector3d& direction = rays[hits[k]].direction;
    const double slope = g.dot(direction), norm = g.norm();  // f's rate along the ray
    const double shift = -sdf[k] / slope;                    // Newton: to f = 0
    if (!(-slope >= kGrazingCosine * norm && norm > 0 && std::abs(shift) <= half_step)) continue;
    out[hits[k]] = {static_cast<float>(hit_t[hits[k]] + shift), 1.0f, (g / norm).cast<float>()};
  }
  // Hits the cast did not trust (still at opacity 0) are composited near the surface.
  std::vector<Ray> rest_rays;
  std::vector<std::size_t> rest_index;
  for (const std::size_t r : hits)
    if (out[r].opacity == 0) {
      rest_rays.push_back(rays[r]);
      rest_index.push_back(r);
    }
  const std::vector<RenderedRay> rest = RenderRays(rest_rays, &surface);
  for (std::size_t k = 0; k < rest.size(); ++k) out[rest_index[k]] = rest[k];
  return out;
}

bool Model::SharpAtTheStep() const {
  return M_PI / (std::sqrt(3.0) * neus().s) < 0.5 * march_.step;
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
  const std::vector<RenderedRay> rendered =
      surface && SharpAtTheStep() ? CastRays(rays, *surface) : RenderRays(rays, surface);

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
#pragma omp parallel for schedule(dynamic, 16)
  for (int r = 0; r < H; ++r) {
    std::vector<double> predicted(K);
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
      if (!model.EvaluateSegments(params, n, tv.camera->R(), predicted)) continue;
      for (int q = 0; q < K; ++q) {
        const double F = predicted[q];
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
