#include "semfield/baseline/tsdf_fusion.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "semfield/core/error.h"
#include "semfield/core/stopwatch.h"

namespace semfield {
namespace {

constexpr int kBlock = 8;  // voxels per block side: one OpenVDB leaf node
constexpr int kBlockVoxels = kBlock * kBlock * kBlock;
// 2²⁰ blocks are 537 M voxels: ~5 GB with the fused values and the OpenVDB leaves.
constexpr std::int64_t kMaxActiveBlocks = std::int64_t{1} << 20;

// Distance between neighbouring depth samples at z-depth z, scene units (the larger axis).
double PixelFootprint(const Camera& camera, double z) {
  const double s = std::max(camera.PixelSizeX(), camera.PixelSizeY());
  return camera.projection() == Projection::kOrthographic ? s : z * s;
}

void CheckView(const TsdfView& view, std::size_t i) {
  const std::string name = "depth view " + std::to_string(i + 1);
  if (!view.camera || !view.z_depth) throw std::logic_error(name + " has no camera or depth map");
  if (view.z_depth->rows() != view.camera->height() || view.z_depth->cols() != view.camera->width())
    throw InputError(name + ": the depth map's size differs from the camera's");
  if (view.confidence && (view.confidence->rows() != view.z_depth->rows() ||
                          view.confidence->cols() != view.z_depth->cols()))
    throw InputError(name + ": the confidence map's size differs from the depth map's");
}

// Z-depth at continuous pixel coordinates (u, v): bilinear between the four nearest pixel
// centres when all four have depth and agree within `spread` (one surface), else the nearest
// pixel's (at an occlusion edge, interpolating would invent a surface between the two).
// False where the nearest pixel has no depth. `nearest` receives that pixel's index.
bool SampleDepth(const FloatImage& depth, double u, double v, double spread, double* z,
                 Eigen::Index* nearest) {
  const int W = static_cast<int>(depth.cols()), H = static_cast<int>(depth.rows());
  const double x = u - 0.5, y = v - 0.5;
  const int c0 = static_cast<int>(std::floor(x)), r0 = static_cast<int>(std::floor(y));
  const double fx = x - c0, fy = y - r0;
  const int ca = std::clamp(c0, 0, W - 1), cb = std::clamp(c0 + 1, 0, W - 1);
  const int ra = std::clamp(r0, 0, H - 1), rb = std::clamp(r0 + 1, 0, H - 1);
  const int cn = fx < 0.5 ? ca : cb, rn = fy < 0.5 ? ra : rb;
  *nearest = static_cast<Eigen::Index>(rn) * W + cn;
  const float zn = depth.data()[*nearest];
  if (!std::isfinite(zn)) return false;
  const float z00 = depth(ra, ca), z01 = depth(ra, cb), z10 = depth(rb, ca), z11 = depth(rb, cb);
  const bool all_finite =
      std::isfinite(z00) && std::isfinite(z01) && std::isfinite(z10) && std::isfinite(z11);
  if (all_finite && std::max({z00, z01, z10, z11}) - std::min({z00, z01, z10, z11}) <= spread) {
    *z = (1 - fy) * ((1 - fx) * z00 + fx * z01) + fy * ((1 - fx) * z10 + fx * z11);
  } else {
    *z = zn;
  }
  return true;
}

struct Grid {
  Eigen::Vector3d origin;  // world position of voxel (0, 0, 0)
  double h = 0;            // voxel edge
  Eigen::Vector3i voxels, blocks;

  std::int64_t BlockIndex(int bx, int by, int bz) const {
    return (static_cast<std::int64_t>(bz) * blocks.y() + by) * blocks.x() + bx;
  }
  Eigen::Vector3i BlockOf(std::int64_t index) const {
    return {static_cast<int>(index % blocks.x()),
            static_cast<int>((index / blocks.x()) % blocks.y()),
            static_cast<int>(index / (static_cast<std::int64_t>(blocks.x()) * blocks.y()))};
  }
};

// Marks every block that has a voxel within τ of a back-projected depth sample, widened by
// half the distance to the neighbouring samples so that the surface between samples is
// covered too (capped, so that an occlusion edge's jump does not mark the gap).
void MarkBlocks(const TsdfView& view, const Grid& grid, double tau,
                std::vector<std::uint8_t>& marks) {
  const Camera& camera = *view.camera;
  const FloatImage& depth = *view.z_depth;
  const int W = camera.width(), H = camera.height();
  auto point = [&](int col, int row, Eigen::Vector3d* p) {
    const float z = depth(row, col);
    if (!std::isfinite(z) || z <= 0) return false;
    *p = camera.BackProject(col + 0.5, row + 0.5, z);
    return true;
  };
  const Eigen::Vector3d top = (grid.voxels.array() - 1).cast<double>();
  for (int row = 0; row < H; ++row)
    for (int col = 0; col < W; ++col) {
      Eigen::Vector3d p;
      if (!point(col, row, &p)) continue;
      const double footprint = PixelFootprint(camera, depth(row, col));
      double spacing = footprint;
      for (const auto& [dc, dr] :
           {std::pair{1, 0}, std::pair{0, 1}, std::pair{-1, 0}, std::pair{0, -1}}) {
        Eigen::Vector3d q;
        const int c = col + dc, r = row + dr;
        if (c < 0 || r < 0 || c >= W || r >= H || !point(c, r, &q)) continue;
        spacing = std::max(spacing, std::min((q - p).norm(), 4 * footprint));
      }
      const double reach = tau + 0.5 * spacing;
      const Eigen::Vector3d lo =
          ((p.array() - reach - grid.origin.array()) / grid.h).ceil().max(0.0);
      const Eigen::Vector3d hi =
          ((p.array() + reach - grid.origin.array()) / grid.h).floor().min(top.array());
      if ((lo.array() > hi.array()).any()) continue;  // outside the box
      const Eigen::Vector3i b0 = (lo.cast<int>().array() / kBlock).matrix(),
                            b1 = (hi.cast<int>().array() / kBlock).matrix();
      for (int bz = b0.z(); bz <= b1.z(); ++bz)
        for (int by = b0.y(); by <= b1.y(); ++by)
          for (int bx = b0.x(); bx <= b1.x(); ++bx)
            std::atomic_ref<std::uint8_t>(marks[grid.BlockIndex(bx, by, bz)])
                .store(1, std::memory_order_relaxed);
    }
}

// Fused signed distance of one voxel at world position x, or false if no view sees it
// from the front or within the band.
bool FuseVoxel(std::span<const TsdfView> views, const Eigen::Vector3d& x, double tau,
               float* value) {
  double sum = 0, weight = 0;
  for (const TsdfView& view : views) {
    const Camera& camera = *view.camera;
    const Eigen::Vector3d uvz = camera.Project(x);
    const double u = uvz.x(), v = uvz.y();
    if (!(uvz.z() > 0) || !(u >= 0 && v >= 0 && u < camera.width() && v < camera.height()))
      continue;
    double z;
    Eigen::Index nearest;
    if (!SampleDepth(*view.z_depth, u, v, tau, &z, &nearest)) continue;
    const double sdf = (z - uvz.z()) * camera.RayDistancePerDepth(u, v);
    if (sdf < -tau) continue;  // occluded: far behind the surface this view measures
    // SPEC §7 weights depth by 0.01 + 0.99·conf, so that zero-confidence depth still counts a
    // little; the same weights here.
    const double conf =
        view.confidence ? std::clamp(view.confidence->data()[nearest], 0.0f, 1.0f) : 1.0;
    const double w = 0.01 + 0.99 * conf;
    sum += w * std::min(sdf, tau);
    weight += w;
  }
  if (!(weight > 0)) return false;
  *value = static_cast<float>(sum / weight);
  return true;
}

}  // namespace

void TsdfOptions::Check(std::string_view prefix) const {
  if (!std::isfinite(voxel_size) || voxel_size < 0)
    ThrowSettingError(prefix, "voxel_size",
                      "must be a positive length in scene units (0: automatic)");
  if (!std::isfinite(truncation) || truncation < 1 || truncation > 64)
    ThrowSettingError(prefix, "truncation", "must be in [1, 64] voxels");
  if (max_voxels_per_side < 16 || max_voxels_per_side > 16384)
    ThrowSettingError(prefix, "max_voxels_per_side", "must be in [16, 16384]");
}

double AutomaticVoxelSize(std::span<const TsdfView> views, const SceneBox& box) {
  box.Check();
  double footprint = 0;
  int counted = 0;
  for (const TsdfView& view : views) {
    const double z = view.camera->Project(box.Centre()).z();
    if (!(z > 0) && view.camera->projection() == Projection::kPinhole) continue;
    footprint += PixelFootprint(*view.camera, z);
    ++counted;
  }
  const double by_box = (box.hi - box.lo).maxCoeff() / 512;
  return counted ? std::max(by_box, footprint / counted) : by_box;
}

TriangleMesh FuseDepthMaps(std::span<const TsdfView> views, const SceneBox& box,
                           const TsdfOptions& options, TsdfStats* stats) {
  options.Check("tsdf.");
  box.Check();
  if (views.empty()) throw InputError("TSDF fusion: no views with depth");
  for (std::size_t i = 0; i < views.size(); ++i) CheckView(views[i], i);
  TsdfStats local;
  TsdfStats& st = stats ? *stats : local;
  st = {};

  Grid grid;
  grid.origin = box.lo;
  grid.h = options.voxel_size > 0 ? options.voxel_size : AutomaticVoxelSize(views, box);
  const double extent = (box.hi - box.lo).maxCoeff();
  if (extent / grid.h + 1 > options.max_voxels_per_side)
    ThrowSettingError("tsdf.voxel_size",
                      "gives " + std::to_string(static_cast<long long>(extent / grid.h + 1)) +
                          " voxels along the scene box's longest side; at most " +
                          std::to_string(options.max_voxels_per_side) + " (use a larger voxel)");
  for (int k = 0; k < 3; ++k) {
    grid.voxels[k] = static_cast<int>(std::floor((box.hi[k] - box.lo[k]) / grid.h)) + 1;
    grid.blocks[k] = (grid.voxels[k] + kBlock - 1) / kBlock;
  }
  const double tau = options.truncation * grid.h;
  st.voxel_size = grid.h;
  st.truncation_distance = tau;
  st.voxels = grid.voxels;

  // Activation: views in parallel; a block is marked by storing 1, whichever view does it.
  Stopwatch start;
  const std::int64_t block_count =
      static_cast<std::int64_t>(grid.blocks.x()) * grid.blocks.y() * grid.blocks.z();
  std::vector<std::uint8_t> marks(block_count, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t v = 0; v < static_cast<std::int64_t>(views.size()); ++v)
    MarkBlocks(views[v], grid, tau, marks);
  std::vector<std::int64_t> active;
  for (std::int64_t i = 0; i < block_count; ++i)
    if (marks[i]) active.push_back(i);
  st.active_blocks = static_cast<std::int64_t>(active.size());
  if (st.active_blocks > kMaxActiveBlocks)
    ThrowSettingError("tsdf.voxel_size",
                      "the depth band covers " + std::to_string(st.active_blocks) +
                          " blocks of 8³ voxels, more than " + std::to_string(kMaxActiveBlocks) +
                          " (use a larger voxel)");
  st.seconds_activation = start.Seconds();

  // Fusion: blocks in parallel, each voxel's views in a fixed order (deterministic).
  start = Stopwatch();
  std::vector<float> values(active.size() * kBlockVoxels);
  std::vector<std::uint8_t> known(active.size() * kBlockVoxels, 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (std::int64_t j = 0; j < static_cast<std::int64_t>(active.size()); ++j) {
    const Eigen::Vector3i b = grid.BlockOf(active[j]) * kBlock;
    for (int v = 0; v < kBlockVoxels; ++v) {
      const Eigen::Vector3i ijk = b + Eigen::Vector3i(v >> 6, (v >> 3) & 7, v & 7);
      if ((ijk.array() >= grid.voxels.array()).any()) continue;
      const Eigen::Vector3d x = grid.origin + grid.h * ijk.cast<double>();
      known[j * kBlockVoxels + v] = FuseVoxel(views, x, tau, &values[j * kBlockVoxels + v]);
    }
  }
  st.seconds_fusion = start.Seconds();

  start = Stopwatch();
  openvdb::initialize();
  // Unknown voxels are inactive; their value (the background, free space) never makes a
  // triangle because triangles touching them are dropped below.
  openvdb::FloatGrid::Ptr vdb = openvdb::FloatGrid::create(static_cast<float>(tau));
  auto& tree = vdb->tree();
  for (std::size_t j = 0; j < active.size(); ++j) {
    const Eigen::Vector3i b = grid.BlockOf(active[j]) * kBlock;
    openvdb::FloatTree::LeafNodeType* leaf = nullptr;
    for (int v = 0; v < kBlockVoxels; ++v) {
      if (!known[j * kBlockVoxels + v]) continue;
      if (!leaf) leaf = tree.touchLeaf(openvdb::Coord(b.x(), b.y(), b.z()));
      // v is x-major (x = v >> 6), the order of an OpenVDB leaf's offsets.
      leaf->setValueOn(static_cast<openvdb::Index>(v), values[j * kBlockVoxels + v]);
      ++st.known_voxels;
    }
  }
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*vdb, points, triangles, quads, 0.0, 0.0);

  // A vertex lies inside its voxel cell; keep it only if all eight corners are known.
  const auto accessor = vdb->getConstAccessor();
  std::vector<int> remap(points.size(), -1);
  std::vector<std::uint8_t> usable(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const openvdb::Coord cell(static_cast<int>(std::floor(points[i].x())),
                              static_cast<int>(std::floor(points[i].y())),
                              static_cast<int>(std::floor(points[i].z())));
    bool all = true;
    for (int c = 0; c < 8 && all; ++c)
      all = accessor.isValueOn(cell.offsetBy(c & 1, (c >> 1) & 1, c >> 2));
    usable[i] = all;
  }
  TriangleMesh mesh;
  auto add = [&](unsigned a, unsigned b, unsigned c) {
    if (!usable[a] || !usable[b] || !usable[c]) {
      ++st.dropped_triangles;
      return;
    }
    Eigen::Vector3i t;
    const unsigned corners[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      int& index = remap[corners[k]];
      if (index < 0) {
        index = static_cast<int>(mesh.vertices.size());
        const openvdb::Vec3s& p = points[corners[k]];
        mesh.vertices.push_back(grid.origin + grid.h * Eigen::Vector3d(p.x(), p.y(), p.z()));
      }
      t[k] = index;
    }
    mesh.triangles.push_back(t);
  };
  // OpenVDB winds polygons counter-clockwise seen from the positive side: free space.
  for (const auto& t : triangles) add(t[0], t[1], t[2]);
  for (const auto& q : quads) {
    add(q[0], q[1], q[2]);
    add(q[0], q[2], q[3]);
  }
  st.seconds_meshing = start.Seconds();
  return mesh;
}

TriangleMesh FuseDatasetDepth(const Dataset& dataset, const TsdfOptions& options,
                              TsdfStats* stats) {
  options.Check("tsdf.");
  std::vector<TsdfView> views;
  for (const View& view : dataset.views)
    views.push_back({&view.camera, &view.depth, &view.confidence});
  return FuseDepthMaps(views, DatasetSceneBox(dataset), options, stats);
}

}  // namespace semfield
