#include "semfield/train/predicted_shadows.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/geometry/segment_shadows.h"
#include "semfield/physics/detector.h"
#include "semfield/train/training_views.h"

namespace semfield {

void PredictedShadowOptions::Check(std::string_view prefix) const {
  if (grid < 2 || grid > 65536) ThrowSettingError(prefix, "grid", "must be in [2, 65536]");
  if (rays < 1 || rays > 1024) ThrowSettingError(prefix, "rays", "must be in [1, 1024]");
  if (!(max_occluded >= 0 && max_occluded < 1))
    ThrowSettingError(prefix, "max_occluded", "must be in [0, 1)");
  if (dilation < 0 || dilation > 64) ThrowSettingError(prefix, "dilation", "must be in [0, 64]");
}

namespace {

// The view's coarse depth on the grid as points (training coordinates) and a height-field
// mesh over them. A depth jump gives a steep wall between its two sides, which stands in for
// the side of the specimen that casts the shadow.
struct HeightField {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> vertex;  // per cell: index into mesh.vertices, −1 without depth
  TriangleMesh mesh;
};

HeightField MeshDepth(const TrainingScene& scene, int v, int stride) {
  const TrainingView& view = scene.views[v];
  HeightField f;
  f.width = (scene.width + stride - 1) / stride;
  f.height = (scene.height + stride - 1) / stride;
  f.points.resize(static_cast<std::size_t>(f.width) * f.height);
  f.vertex.assign(f.points.size(), -1);
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      const float d = view.depth(j * stride, i * stride);
      if (!std::isfinite(d)) continue;
      const std::size_t k = static_cast<std::size_t>(j) * f.width + i;
      f.points[k] = scene.PixelRay(v, i * stride, j * stride).At(d);
      f.vertex[k] = static_cast<int>(f.mesh.vertices.size());
      f.mesh.vertices.push_back(f.points[k]);
    }
  auto triangle = [&](int a, int b, int c) {
    if (a >= 0 && b >= 0 && c >= 0) f.mesh.triangles.emplace_back(a, b, c);
  };
  for (int j = 0; j + 1 < f.height; ++j)
    for (int i = 0; i + 1 < f.width; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * f.width + i;
      triangle(f.vertex[k], f.vertex[k + f.width], f.vertex[k + 1]);
      triangle(f.vertex[k + 1], f.vertex[k + f.width], f.vertex[k + f.width + 1]);
    }
  return f;
}

// The surface normal at a cell, facing the camera: from the smoother of the two one-sided
// differences along each grid axis, so that a cell beside a depth jump takes its own side's
// slope rather than the wall's. Zero when a neighbour is missing on both sides.
Eigen::Vector3d CellNormal(const HeightField& f, int i, int j, const Eigen::Vector3d& ray) {
  auto at = [&](int x, int y) -> const Eigen::Vector3d* {
    if (x < 0 || y < 0 || x >= f.width || y >= f.height) return nullptr;
    const std::size_t k = static_cast<std::size_t>(y) * f.width + x;
    return f.vertex[k] >= 0 ? &f.points[k] : nullptr;
  };
  const Eigen::Vector3d& p = *at(i, j);
  auto along = [&](const Eigen::Vector3d* before, const Eigen::Vector3d* after) {
    if (!after && !before) return Eigen::Vector3d(Eigen::Vector3d::Zero());
    if (!after) return Eigen::Vector3d(p - *before);
    const Eigen::Vector3d forward = *after - p;
    if (!before) return forward;
    const Eigen::Vector3d backward = p - *before;
    return std::abs(forward.dot(ray)) <= std::abs(backward.dot(ray)) ? forward : backward;
  };
  const Eigen::Vector3d du = along(at(i - 1, j), at(i + 1, j));
  const Eigen::Vector3d dv = along(at(i, j - 1), at(i, j + 1));
  Eigen::Vector3d n = du.cross(dv);
  if (!(n.squaredNorm() > 0)) return Eigen::Vector3d::Zero();
  n.normalize();
  return n.dot(ray) > 0 ? -n : n;
}

PredictedShadowMap PredictView(const TrainingScene& scene, int v, const DetectorGeometry& detector,
                               const PredictedShadowOptions& options) {
  const int stride =
      std::max(1, (std::max(scene.width, scene.height) + options.grid - 1) / options.grid);
  const HeightField f = MeshDepth(scene, v, stride);
  PredictedShadowMap map;
  map.stride = stride;
  map.width = f.width;
  map.height = f.height;
  map.segments_shadowed.assign(f.points.size(), 0);
  if (f.mesh.Empty()) return map;
  // Shadow rays start one grid spacing off the surface, above the height field's facets.
  std::vector<double> edges;
  for (std::size_t k = 0; k + 1 < f.points.size(); ++k)
    if (f.vertex[k] >= 0 && f.vertex[k + 1] >= 0 && (k + 1) % f.width != 0)
      edges.push_back((f.points[k + 1] - f.points[k]).norm());
  if (edges.empty()) return map;
  std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
  const double offset = edges[edges.size() / 2];
  const RayCaster caster(f.mesh, false);
  const TrainingView& view = scene.views[v];
  const SegmentShadowSampler sampler(detector, view.camera->R(), options.rays);
  const int K = detector.SegmentCount();
  std::vector<std::uint32_t> shadowed(f.points.size(), 0);
  // A tile of 4 × 4 cells at a time: their rays through one stratum share a packet.
  constexpr int kTile = 4;
  static_assert(kTile * kTile <= SegmentShadowSampler::kMaxGroup);
  const int tile_rows = (f.height + kTile - 1) / kTile;
#pragma omp parallel for schedule(dynamic, 1)
  for (int tile_row = 0; tile_row < tile_rows; ++tile_row)
    for (int i0 = 0; i0 < f.width; i0 += kTile) {
      std::array<std::size_t, kTile * kTile> cell;
      std::array<ShadowPoint, kTile * kTile> group;
      int count = 0;
      for (int j = tile_row * kTile; j < std::min(f.height, (tile_row + 1) * kTile); ++j)
        for (int i = i0; i < std::min(f.width, i0 + kTile); ++i) {
          const std::size_t k = static_cast<std::size_t>(j) * f.width + i;
          if (f.vertex[k] < 0) continue;
          const Eigen::Vector3d ray = scene.PixelRay(v, i * stride, j * stride).direction;
          const Eigen::Vector3d n = CellNormal(f, i, j, ray);
          if (!(n.squaredNorm() > 0)) continue;
          cell[count] = k;
          group[count++] = {f.points[k], n, 0};
        }
      std::array<double, kTile * kTile> hidden;
      for (int s = 0; s < K; ++s) {
        for (int g = 0; g < count; ++g)
          group[g].random =
              counter_random::Hash(static_cast<std::uint64_t>(view.index), cell[g], s);
        sampler.OccludedFractions(caster, s, {group.data(), static_cast<size_t>(count)}, offset,
                                  false, {hidden.data(), static_cast<size_t>(count)});
        for (int g = 0; g < count; ++g)
          if (hidden[g] > options.max_occluded) shadowed[cell[g]] |= 1u << s;
      }
    }
  // Widened by `dilation` cells: the coarse surface's shadow edges are off by its error.
  const int r = options.dilation;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      std::uint32_t bits = 0;
      for (int y = std::max(0, j - r); y <= std::min(f.height - 1, j + r); ++y)
        for (int x = std::max(0, i - r); x <= std::min(f.width - 1, i + r); ++x)
          bits |= shadowed[static_cast<std::size_t>(y) * f.width + x];
      map.segments_shadowed[static_cast<std::size_t>(j) * f.width + i] = bits;
    }
  return map;
}

}  // namespace

void PredictShadows(TrainingScene& scene, const std::vector<double>& segment_azimuths_deg,
                    const PredictedShadowOptions& options) {
  options.Check();
  DetectorGeometry detector;
  detector.segment_azimuths_deg = segment_azimuths_deg;
  if (detector.SegmentCount() > 32) throw InputError("predicted shadows: at most 32 BSE segments");
  for (std::size_t v = 0; v < scene.views.size(); ++v)
    if (scene.views[v].HasBse())
      scene.views[v].predicted_shadow = PredictView(scene, static_cast<int>(v), detector, options);
}

double PredictedShadowFraction(const TrainingScene& scene, int segments) {
  std::int64_t pairs = 0, shadowed = 0;
  for (const TrainingView& view : scene.views) {
    const PredictedShadowMap& map = view.predicted_shadow;
    for (int j = 0; j < map.height; ++j)
      for (int i = 0; i < map.width; ++i) {
        if (!std::isfinite(view.depth(j * map.stride, i * map.stride))) continue;
        pairs += segments;
        shadowed +=
            std::popcount(map.segments_shadowed[static_cast<std::size_t>(j) * map.width + i]);
      }
  }
  return pairs ? static_cast<double>(shadowed) / pairs : 0.0;
}

}  // namespace semfield
