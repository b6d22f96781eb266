#include "semfield/eval/surface_metrics.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "semfield/core/error.h"
#include "semfield/eval/point_tree.h"
#include "semfield/eval/visibility.h"
#include "semfield/mesh/mesh_ops.h"

namespace semfield {
namespace {

// For each query, the index of and distance to its nearest point of the tree.
void Nearest(const PointTree& tree, const std::vector<Eigen::Vector3d>& queries,
             std::vector<std::uint32_t>& index, std::vector<double>& distance) {
  index.resize(queries.size());
  distance.resize(queries.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(queries.size()); ++i) {
    double d2 = 0;
    tree.knnSearch(queries[i].data(), 1, &index[i], &d2);
    distance[i] = std::sqrt(d2);
  }
}

bool Meets(const TriangleMesh& m, const Eigen::Vector3i& t, const SceneBox& box) {
  const Eigen::Vector3d lo = m.vertices[t[0]].cwiseMin(m.vertices[t[1]]).cwiseMin(m.vertices[t[2]]);
  const Eigen::Vector3d hi = m.vertices[t[0]].cwiseMax(m.vertices[t[1]]).cwiseMax(m.vertices[t[2]]);
  return (lo.array() <= box.hi.array()).all() && (hi.array() >= box.lo.array()).all();
}

}  // namespace

void SurfaceMetricOptions::Check(std::string_view prefix) const {
  if (samples < 1) ThrowSettingError(prefix, "samples", "must be positive");
  if (!(fscore_threshold > 0)) ThrowSettingError(prefix, "fscore_threshold", "must be positive");
  if (region) region->Check();
}

SceneBox RegionOfInterest(const TriangleMesh& truth) {
  if (truth.triangles.empty()) throw InputError("region of interest: the truth mesh is empty");
  // The substrate is the plane of the largest upward-facing area (a substrate slab's bottom
  // face points down, so it does not compete).
  std::vector<std::pair<double, double>> up;  // (height, area) of upward triangles
  for (const Eigen::Vector3i& t : truth.triangles) {
    const Eigen::Vector3d& a = truth.vertices[t[0]];
    const Eigen::Vector3d n = (truth.vertices[t[1]] - a).cross(truth.vertices[t[2]] - a);
    if (n.z() > 0.999 * n.norm()) up.emplace_back(a.z(), 0.5 * n.norm());
  }
  if (up.empty())
    throw InputError("region of interest: the truth mesh has no substrate plane (no upward face)");
  std::sort(up.begin(), up.end());
  double substrate = up.front().first, best = 0;
  for (std::size_t i = 0; i < up.size();) {
    std::size_t j = i;
    double area = 0;
    for (; j < up.size() && up[j].first - up[i].first < 1e-9 * (1 + std::abs(up[i].first)); ++j)
      area += up[j].second;
    if (area > best) best = area, substrate = up[i].first;
    i = j;
  }
  SceneBox box{Eigen::Vector3d::Constant(INFINITY), Eigen::Vector3d::Constant(-INFINITY)};
  const double eps = 1e-9 * (1 + std::abs(substrate));
  for (const auto& v : truth.vertices) {
    if (v.z() <= substrate + eps) continue;
    box.lo = box.lo.cwiseMin(v);
    box.hi = box.hi.cwiseMax(v);
  }
  if (!(box.hi.z() > substrate))
    throw InputError("region of interest: the truth mesh has no specimen above its substrate");
  const Eigen::Vector3d size = box.hi - box.lo;
  const double height = box.hi.z() - substrate;
  box.lo.head<2>() -= 0.1 * size.head<2>();
  box.hi.head<2>() += 0.1 * size.head<2>();
  box.lo.z() = substrate - 0.1 * height;
  box.hi.z() += 0.1 * height;
  return box;
}

SurfaceSamples SampleSurface(const TriangleMesh& mesh, const SceneBox& region, int count,
                             std::uint64_t seed,
                             const std::function<bool(const Eigen::Vector3d&)>& keep) {
  std::vector<std::size_t> candidates;
  std::vector<double> cumulative;
  double total = 0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if (!Meets(mesh, t, region)) continue;
    const double area = 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]])
                                  .norm();
    if (!(area > 0)) continue;
    total += area;
    candidates.push_back(i);
    cumulative.push_back(total);
  }
  SurfaceSamples out;
  if (candidates.empty()) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Candidates are drawn in batches in one sequence and tested in parallel, so the samples do
  // not depend on the thread count. Give up on a surface that barely meets the box.
  SurfaceSamples batch;
  std::vector<char> kept;
  for (std::int64_t tries = 0;
       static_cast<int>(out.points.size()) < count && tries < 50ll * count;) {
    batch.points.clear();
    batch.normals.clear();
    const int wanted = std::max(1024, count - static_cast<int>(out.points.size()));
    for (int n = 0; n < wanted; ++n, ++tries) {
      const std::size_t k = std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * total) -
                            cumulative.begin();
      const Eigen::Vector3i& t = mesh.triangles[candidates[std::min(k, candidates.size() - 1)]];
      double a = u(rng), b = u(rng);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const Eigen::Vector3d& p0 = mesh.vertices[t[0]];
      const Eigen::Vector3d p =
          p0 + a * (mesh.vertices[t[1]] - p0) + b * (mesh.vertices[t[2]] - p0);
      if (!region.Contains(p)) continue;
      batch.points.push_back(p);
      batch.normals.push_back(
          (mesh.vertices[t[1]] - p0).cross(mesh.vertices[t[2]] - p0).normalized());
    }
    kept.assign(batch.points.size(), 1);
    if (keep) {
#pragma omp parallel for schedule(dynamic, 256)
      for (std::int64_t i = 0; i < static_cast<std::int64_t>(kept.size()); ++i)
        kept[i] = keep(batch.points[i]);
    }
    for (std::size_t i = 0; i < kept.size() && static_cast<int>(out.points.size()) < count; ++i)
      if (kept[i]) {
        out.points.push_back(batch.points[i]);
        out.normals.push_back(batch.normals[i]);
      }
  }
  return out;
}

MemoryEstimate EstimateSurfaceMetricMemory(const SurfaceMetricOptions& options) {
  options.Check("eval.");
  MemoryEstimate estimate;
  // Per sample and surface: point and normal (grown by doubling), the batch they were drawn
  // in, the tree's index and nodes, the nearest neighbour, its distance and angle.
  estimate.Add("eval.samples", "samples of both surfaces with their search trees",
               2.0 * options.samples * 210);
  return estimate;
}

SurfaceMetrics CompareSurfaces(const TriangleMesh& reconstruction, const TriangleMesh& truth,
                               const SurfaceMetricOptions& options) {
  EstimateSurfaceMetricMemory(options).CheckFits(AvailableMemoryBytes(), "the surface metrics");
  SurfaceMetrics m;
  m.region = options.region ? *options.region : RegionOfInterest(truth);
  const SurfaceSamples rec = SampleSurface(reconstruction, m.region, options.samples, options.seed);
  std::unique_ptr<SeenByViews> views;
  std::function<bool(const Eigen::Vector3d&)> seen;
  if (!options.truth_views.empty()) {
    views = std::make_unique<SeenByViews>(truth, options.truth_views);
    seen = std::cref(*views);
  }
  const SurfaceSamples ref =
      SampleSurface(truth, m.region, options.samples, options.seed + 1, seen);
  if (ref.points.empty())
    throw InputError(std::string("surface metrics: the truth mesh has no surface in the region "
                                 "of interest") +
                     (views ? " that the views see" : ""));
  if (rec.points.empty())
    throw InputError(
        "surface metrics: the reconstruction has no surface in the region of interest");
  PointCloud rec_cloud{&rec.points}, ref_cloud{&ref.points};
  PointTree rec_tree(3, rec_cloud), ref_tree(3, ref_cloud);
  rec_tree.buildIndex();
  ref_tree.buildIndex();
  std::vector<std::uint32_t> to_ref, to_rec;
  std::vector<double> d_acc, d_comp;
  Nearest(ref_tree, rec.points, to_ref, d_acc);
  Nearest(rec_tree, ref.points, to_rec, d_comp);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
  };
  auto within = [&](const std::vector<double>& v) {
    return static_cast<double>(std::count_if(
               v.begin(), v.end(), [&](double d) { return d < options.fscore_threshold; })) /
           v.size();
  };
  m.accuracy = mean(d_acc);
  m.completeness = mean(d_comp);
  m.chamfer = 0.5 * (m.accuracy + m.completeness);
  m.precision = within(d_acc);
  m.recall = within(d_comp);
  m.fscore = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0;
  std::vector<double> angles(ref.points.size());
  for (std::size_t i = 0; i < ref.points.size(); ++i)
    angles[i] = std::acos(std::clamp(ref.normals[i].dot(rec.normals[to_rec[i]]), -1.0, 1.0)) * 180 /
                std::numbers::pi;
  m.normal_error_mean_deg = mean(angles);
  std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
  m.normal_error_median_deg = angles[angles.size() / 2];
  return m;
}

SupportSplit CompareSupportedSurfaces(const TriangleMesh& reconstruction,
                                      const std::vector<std::uint8_t>& supported,
                                      const TriangleMesh& truth,
                                      const SurfaceMetricOptions& options) {
  if (supported.size() != reconstruction.triangles.size())
    throw std::invalid_argument("CompareSupportedSurfaces: one flag per triangle expected");
  SurfaceMetricOptions part = options;
  if (!part.region) part.region = RegionOfInterest(truth);
  SupportSplit split;
  for (const bool is_supported : {true, false}) {
    std::vector<std::uint8_t> flags(supported.size());
    for (std::size_t t = 0; t < flags.size(); ++t) flags[t] = (supported[t] != 0) == is_supported;
    const TriangleMesh mesh = KeepTriangles(reconstruction, flags);
    double area = 0;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d centroid =
          (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3;
      if (part.region->Contains(centroid)) area += TriangleArea(mesh, t);
    }
    (is_supported ? split.supported_area : split.unsupported_area) = area;
    if (area == 0) continue;
    const SurfaceMetrics m = CompareSurfaces(mesh, truth, part);
    if (is_supported)
      split.supported = m;
    else
      split.unsupported_accuracy = m.accuracy;
  }
  return split;
}

}  // namespace semfield
