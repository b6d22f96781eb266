#include "semfield/mesh/extract.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr int kBlock = 8;  // voxels per block side: one OpenVDB leaf node

}  // namespace

void ExtractionOptions::Check(std::string_view prefix) const {
  if (resolution < 16 || resolution > 4096)
    ThrowSettingError(prefix, "resolution", "must be in [16, 4096]");
  if (coarse_resolution < 4 || coarse_resolution > 1024)
    ThrowSettingError(prefix, "coarse_resolution", "must be in [4, 1024]");
  if (!(margin >= 0 && margin <= 10)) ThrowSettingError(prefix, "margin", "must be in [0, 10]");
  if (!(band >= 1 && band <= 1000)) ThrowSettingError(prefix, "band", "must be in [1, 1000]");
}

MemoryEstimate EstimateExtractionMemory(const ExtractionOptions& options, std::string_view prefix) {
  options.Check(prefix);
  const std::string key = std::string(prefix);
  MemoryEstimate estimate;
  const double n = options.resolution;
  const double coarse = std::pow(options.coarse_resolution + 1.0, 3);
  estimate.Add(key + "coarse_resolution", "the coarse pass's grid", coarse * 4 * sizeof(float));
  // Per block of the fine box: centre, value, two marks, its sign, its index.
  const double blocks = std::pow(n / kBlock + 1, 3);
  // Surface of kFaces box faces: its blocks (three layers with the dilation and the band) hold
  // OpenVDB leaves and the batch's points; its voxels become ~2 vertices and ~4 triangles,
  // which the mesh, its components and the ray caster of the visibility pass keep (~120 B).
  constexpr double kFaces = 4;
  const double surface_blocks = kFaces * 3 * std::pow(n / kBlock, 2);
  const double surface_voxels = kFaces * n * n;
  estimate.Add(
      key + "resolution", "the fine grid's blocks, voxels and the mesh",
      blocks * 32 + surface_blocks * kBlock * kBlock * kBlock * 6 + surface_voxels * 4 * 120);
  return estimate;
}

TriangleMesh ExtractSurface(const SdfFunction& sdf, const SceneBox& box,
                            const ExtractionOptions& options, ExtractionStats* stats) {
  options.Check();
  box.Check();
  ExtractionStats local;
  ExtractionStats& st = stats ? *stats : local;

  // Coarse pass: vertices of a C³ cell grid over the whole box.
  const int C = options.coarse_resolution;
  const Eigen::Vector3d coarse_cell = (box.hi - box.lo) / C;
  const int V = C + 1;
  std::vector<float> points(3 * static_cast<std::size_t>(V) * V * V),
      values(static_cast<std::size_t>(V) * V * V);
  for (int z = 0; z < V; ++z)
    for (int y = 0; y < V; ++y)
      for (int x = 0; x < V; ++x) {
        const std::size_t i = (static_cast<std::size_t>(z) * V + y) * V + x;
        const Eigen::Vector3d p = box.lo + Eigen::Vector3d(x, y, z).cwiseProduct(coarse_cell);
        for (int k = 0; k < 3; ++k) points[3 * i + k] = static_cast<float>(p[k]);
      }
  sdf(points.data(), values.size(), values.data());
  st.coarse_points = static_cast<std::int64_t>(values.size());
  Eigen::Vector3d lo = box.hi, hi = box.lo;
  bool any = false;
  for (int z = 0; z < C; ++z)
    for (int y = 0; y < C; ++y)
      for (int x = 0; x < C; ++x) {
        float fmin = INFINITY, fmax = -INFINITY;
        for (int c = 0; c < 8; ++c) {
          const float f =
              values[(static_cast<std::size_t>(z + (c >> 2)) * V + y + ((c >> 1) & 1)) * V + x +
                     (c & 1)];
          fmin = std::min(fmin, f);
          fmax = std::max(fmax, f);
        }
        if (fmin > 0 || fmax < 0) continue;  // no sign change among the corners
        any = true;
        const Eigen::Vector3d cell_lo = box.lo + Eigen::Vector3d(x, y, z).cwiseProduct(coarse_cell);
        lo = lo.cwiseMin(cell_lo);
        hi = hi.cwiseMax(cell_lo + coarse_cell);
      }
  if (!any) return {};
  const double pad = options.margin * (hi - lo).maxCoeff();
  SceneBox fine{(lo.array() - pad).max(box.lo.array()).matrix(),
                (hi.array() + pad).min(box.hi.array()).matrix()};
  st.fine_box = fine;

  // Fine grid: uniform voxels, `resolution` samples along the longest axis.
  const double h = (fine.hi - fine.lo).maxCoeff() / (options.resolution - 1);
  st.voxel_size = h;
  Eigen::Vector3i samples;
  for (int k = 0; k < 3; ++k)
    samples[k] = static_cast<int>(std::ceil((fine.hi[k] - fine.lo[k]) / h)) + 1;
  st.dense_points = static_cast<std::int64_t>(samples.x()) * samples.y() * samples.z();
  const Eigen::Vector3i blocks = (samples.array() + kBlock - 1) / kBlock;
  auto voxel_point = [&](int x, int y, int z) -> Eigen::Vector3d {
    return fine.lo + h * Eigen::Vector3d(x, y, z);
  };

  // Block pass: |f| at each block's centre decides whether the surface can be inside.
  const std::size_t block_count = static_cast<std::size_t>(blocks.x()) * blocks.y() * blocks.z();
  points.assign(3 * block_count, 0.0f);
  values.assign(block_count, 0.0f);
  auto block_index = [&](int bx, int by, int bz) {
    return (static_cast<std::size_t>(bz) * blocks.y() + by) * blocks.x() + bx;
  };
  for (int bz = 0; bz < blocks.z(); ++bz)
    for (int by = 0; by < blocks.y(); ++by)
      for (int bx = 0; bx < blocks.x(); ++bx) {
        const Eigen::Vector3d c = voxel_point(bx * kBlock, by * kBlock, bz * kBlock) +
                                  0.5 * (kBlock - 1) * h * Eigen::Vector3d::Ones();
        const std::size_t i = block_index(bx, by, bz);
        for (int k = 0; k < 3; ++k) points[3 * i + k] = static_cast<float>(c[k]);
      }
  sdf(points.data(), block_count, values.data());
  st.block_points = static_cast<std::int64_t>(block_count);
  const double reach = options.band * 0.5 * std::sqrt(3.0) * kBlock * h;
  std::vector<std::uint8_t> near(block_count, 0), active(block_count, 0);
  for (std::size_t i = 0; i < block_count; ++i) near[i] = std::abs(values[i]) < reach;
  // Dilate by one block, so that every cell a marching cube can touch next to an active
  // block is itself evaluated (tiles of inactive blocks carry only a sign).
  for (int bz = 0; bz < blocks.z(); ++bz)
    for (int by = 0; by < blocks.y(); ++by)
      for (int bx = 0; bx < blocks.x(); ++bx) {
        bool hit = false;
        for (int dz = -1; dz <= 1 && !hit; ++dz)
          for (int dy = -1; dy <= 1 && !hit; ++dy)
            for (int dx = -1; dx <= 1 && !hit; ++dx) {
              const int x = bx + dx, y = by + dy, z = bz + dz;
              if (x < 0 || y < 0 || z < 0 || x >= blocks.x() || y >= blocks.y() || z >= blocks.z())
                continue;
              hit = near[block_index(x, y, z)];
            }
        active[block_index(bx, by, bz)] = hit;
      }
  const std::vector<float> block_sdf = values;

  openvdb::initialize();
  const float background = static_cast<float>(reach + 1.0);
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(background);
  auto& tree = grid->tree();
  std::vector<std::size_t> active_blocks;
  for (std::size_t i = 0; i < block_count; ++i) {
    const int bx = static_cast<int>(i % blocks.x()),
              by = static_cast<int>((i / blocks.x()) % blocks.y()),
              bz = static_cast<int>(i / (static_cast<std::size_t>(blocks.x()) * blocks.y()));
    if (active[i]) {
      active_blocks.push_back(i);
    } else {
      // Far from the surface: a tile with the block's sign.
      tree.addTile(1, openvdb::Coord(bx * kBlock, by * kBlock, bz * kBlock),
                   block_sdf[i] < 0 ? -background : background, false);
    }
  }
  // Voxels of the active blocks, in batches of blocks to bound memory.
  constexpr std::size_t kBatch = 4096;
  constexpr int kVoxels = kBlock * kBlock * kBlock;
  for (std::size_t first = 0; first < active_blocks.size(); first += kBatch) {
    const std::size_t count = std::min(kBatch, active_blocks.size() - first);
    points.resize(3 * count * kVoxels);
    values.resize(count * kVoxels);
#pragma omp parallel for schedule(static)
    for (std::int64_t j = 0; j < static_cast<std::int64_t>(count); ++j) {
      const std::size_t i = active_blocks[first + j];
      const int bx = static_cast<int>(i % blocks.x()),
                by = static_cast<int>((i / blocks.x()) % blocks.y()),
                bz = static_cast<int>(i / (static_cast<std::size_t>(blocks.x()) * blocks.y()));
      for (int v = 0; v < kVoxels; ++v) {
        const Eigen::Vector3d p = voxel_point(bx * kBlock + (v & 7), by * kBlock + ((v >> 3) & 7),
                                              bz * kBlock + (v >> 6));
        for (int k = 0; k < 3; ++k) points[3 * (j * kVoxels + v) + k] = static_cast<float>(p[k]);
      }
    }
    sdf(points.data(), count * kVoxels, values.data());
    st.fine_points += static_cast<std::int64_t>(count * kVoxels);
    auto accessor = grid->getAccessor();
    for (std::size_t j = 0; j < count; ++j) {
      const std::size_t i = active_blocks[first + j];
      const int bx = static_cast<int>(i % blocks.x()),
                by = static_cast<int>((i / blocks.x()) % blocks.y()),
                bz = static_cast<int>(i / (static_cast<std::size_t>(blocks.x()) * blocks.y()));
      for (int v = 0; v < kVoxels; ++v)
        accessor.setValue(openvdb::Coord(bx * kBlock + (v & 7), by * kBlock + ((v >> 3) & 7),
                                         bz * kBlock + (v >> 6)),
                          values[j * kVoxels + v]);
    }
  }

  std::vector<openvdb::Vec3s> vdb_points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, vdb_points, triangles, quads, 0.0, 0.0);
  // Beyond the evaluated voxels the grid holds its positive background, so a surface that
  // reaches the edge of the grid (a substrate, a field still negative at the box's floor)
  // would be closed by a cap there that the field does not have: polygons with a vertex
  // outside the evaluated range are left out, and the mesh stays open at the grid's edge.
  const Eigen::Vector3f last = (blocks * kBlock - Eigen::Vector3i::Ones()).cast<float>();
  auto evaluated = [&](openvdb::Index i) {
    const openvdb::Vec3s& p = vdb_points[i];
    return p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && p.x() <= last.x() && p.y() <= last.y() &&
           p.z() <= last.z();
  };
  TriangleMesh mesh;
  std::vector<int> index(vdb_points.size(), -1);
  auto vertex = [&](openvdb::Index i) {
    if (index[i] < 0) {
      index[i] = static_cast<int>(mesh.vertices.size());
      const openvdb::Vec3s& p = vdb_points[i];
      mesh.vertices.push_back(fine.lo + h * Eigen::Vector3d(p.x(), p.y(), p.z()));
    }
    return index[i];
  };
  auto add = [&](openvdb::Index a, openvdb::Index b, openvdb::Index c) {
    if (evaluated(a) && evaluated(b) && evaluated(c))
      mesh.triangles.emplace_back(vertex(a), vertex(b), vertex(c));
  };
  // OpenVDB winds polygons counter-clockwise seen from the positive side (the test checks).
  for (const auto& t : triangles) add(t[0], t[1], t[2]);
  for (const auto& q : quads) {
    add(q[0], q[1], q[2]);
    add(q[0], q[2], q[3]);
  }
  return mesh;
}

}  // namespace semfield
