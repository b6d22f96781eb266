#include "semfield/sim/simulated_coarse.h"
#include "semfield/core/gaussian.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <unordered_map>
#include <vector>

#include "semfield/core/error.h"

namespace semfield {

void SimulatedCoarseOptions::Check(std::string_view prefix) const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(voxel_um)) ThrowSettingError(prefix, "voxel_um", "must be > 0");
  if (!std::isfinite(blur_um) || blur_um < 0) ThrowSettingError(prefix, "blur_um", "must be >= 0");
  if (!std::isfinite(noise_amplitude_um) || noise_amplitude_um < 0)
    ThrowSettingError(prefix, "noise_amplitude_um", "must be >= 0");
  if (!positive(noise_wavelength_um))
    ThrowSettingError(prefix, "noise_wavelength_um", "must be > 0");
  if (holes < 0) ThrowSettingError(prefix, "holes", "must be >= 0");
  if (!positive(hole_radius_um)) ThrowSettingError(prefix, "hole_radius_um", "must be > 0");
  if (!(hole_fraction >= 0 && hole_fraction < 1))
    ThrowSettingError(prefix, "hole_fraction", "must be in [0, 1)");
}

namespace {

struct Grid {
  int nx, ny, nz;
  Eigen::Vector3d origin;
  double spacing;
  std::vector<float> values;
  size_t Index(int i, int j, int k) const { return (static_cast<size_t>(k) * ny + j) * nx + i; }
  Eigen::Vector3d Point(int i, int j, int k) const {
    return origin + spacing * Eigen::Vector3d(i, j, k);
  }
};

// Occupancy by downward rays along each grid column: the winding number (entering +1,
// leaving −1, from the triangle's outward normal) counts overlapping closed parts right, and
// parts that only touch too: the ray sees both of two coincident faces (RayCaster::AllHits),
// the lower part's top as well as the upper one's bottom.
void FillOccupancy(const RayCaster& truth, Grid& grid) {
  const double top = grid.origin.z() + grid.spacing * (grid.nz + 1);
  // Below the substrate everything is solid: the mesh counts down to it.
  const double substrate =
      truth.HasSubstrate() && top > 0 ? top : std::numeric_limits<double>::infinity();
  // Hits closer than this (far above Embree's single-precision resolution, far below any
  // feature) on triangles that share a vertex are one crossing of one surface, through an
  // edge or a vertex.
  const double same_crossing = 1e-3 * grid.spacing;
  auto share_vertex = [&](int a, int b) {
    const Eigen::Vector3i &p = truth.Triangle(a), &q = truth.Triangle(b);
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v)
        if (p[u] == q[v]) return true;
    return false;
  };
  struct Crossing {
    double z;
    int sign;      // +1 entering, −1 leaving (downwards)
    int triangle;  // RayHit::kSubstrate for the substrate
  };
#pragma omp parallel for schedule(dynamic, 1)
  for (int j = 0; j < grid.ny; ++j) {
    std::vector<Crossing> crossings;  // downwards
    for (int i = 0; i < grid.nx; ++i) {
      const Eigen::Vector3d p = grid.Point(i, j, 0);
      const Ray ray{{p.x(), p.y(), top}, -Eigen::Vector3d::UnitZ()};
      crossings.clear();
      for (const RayHit& hit : truth.AllHits(ray, 0, substrate)) {
        const Crossing crossing{ray.At(hit.t).z(),
                                truth.TriangleNormal(hit.triangle).z() > 0 ? 1 : -1, hit.triangle};
        const bool again = std::any_of(crossings.begin(), crossings.end(), [&](const Crossing& c) {
          return c.z - crossing.z < same_crossing && c.sign == crossing.sign &&
                 share_vertex(c.triangle, crossing.triangle);
        });
        if (!again) crossings.push_back(crossing);
      }
      if (std::isfinite(substrate)) crossings.push_back({0.0, 1, RayHit::kSubstrate});
      int winding = 0;
      size_t next = 0;
      for (int k = grid.nz - 1; k >= 0; --k) {
        const double z = grid.Point(i, j, k).z();
        while (next < crossings.size() && crossings[next].z > z) winding += crossings[next++].sign;
        grid.values[grid.Index(i, j, k)] = winding > 0 ? 1.0f : 0.0f;
      }
    }
  }
}

void BlurAxis(Grid& grid, int axis, double sigma) {
  const std::vector<float> kernel = GaussianKernel(sigma);
  const int radius = static_cast<int>(kernel.size() / 2);
  const int n[3] = {grid.nx, grid.ny, grid.nz};
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const std::vector<float> source = grid.values;
#pragma omp parallel for schedule(static)
  for (int v = 0; v < n[b]; ++v) {
    int idx[3];
    idx[b] = v;
    for (int u = 0; u < n[a]; ++u) {
      idx[a] = u;
      for (int w = 0; w < n[axis]; ++w) {
        float acc = 0;
        for (int k = -radius; k <= radius; ++k) {
          idx[axis] = std::clamp(w + k, 0, n[axis] - 1);  // the region's border replicates
          acc += kernel[k + radius] * source[grid.Index(idx[0], idx[1], idx[2])];
        }
        idx[axis] = w;
        grid.values[grid.Index(idx[0], idx[1], idx[2])] = acc;
      }
    }
  }
}

// Marching tetrahedra (six tetrahedra per cube around the diagonal 0–7, consistent between
// neighbouring cubes) at the level 1/2, vertices shared along grid edges.
TriangleMesh ExtractLevelSet(const Grid& grid) {
  static const int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                  {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  TriangleMesh mesh;
  std::unordered_map<std::uint64_t, int> edge_vertex;
  auto level = [&](size_t index) {
    const float f = grid.values[index] - 0.5f;
    return f == 0 ? 1e-7f : f;  // no vertex exactly on the level set
  };
  auto vertex = [&](size_t ga, size_t gb, const Eigen::Vector3d& pa, const Eigen::Vector3d& pb,
                    float fa, float fb) {
    const std::uint64_t key = std::min(ga, gb) * 0x100000000ULL + std::max(ga, gb);
    const auto [it, inserted] =
        edge_vertex.try_emplace(key, static_cast<int>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(pa + (fa / (fa - fb)) * (pb - pa));
    return it->second;
  };
  for (int k = 0; k + 1 < grid.nz; ++k)
    for (int j = 0; j + 1 < grid.ny; ++j)
      for (int i = 0; i + 1 < grid.nx; ++i) {
        size_t g[8];
        float f[8];
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          g[c] = grid.Index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          f[c] = level(g[c]);
          inside += f[c] > 0;
        }
        if (inside == 0 || inside == 8) continue;
        for (const auto& tet : kTets) {
          int in[4], out[4], n_in = 0, n_out = 0;
          for (int q = 0; q < 4; ++q) (f[tet[q]] > 0 ? in[n_in++] : out[n_out++]) = tet[q];
          if (n_in == 0 || n_out == 0) continue;
          auto corner = [&](int c) {
            return grid.Point(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          };
          auto cut = [&](int a, int b) {
            return vertex(g[a], g[b], corner(a), corner(b), f[a], f[b]);
          };
          Eigen::Vector3d centre_in = Eigen::Vector3d::Zero(), centre_out = Eigen::Vector3d::Zero();
          for (int q = 0; q < n_in; ++q) centre_in += corner(in[q]) / n_in;
          for (int q = 0; q < n_out; ++q) centre_out += corner(out[q]) / n_out;
          const Eigen::Vector3d outward = centre_out - centre_in;
          auto emit = [&](int a, int b, int c) {
            const Eigen::Vector3d n =
                (mesh.vertices[b] - mesh.vertices[a]).cross(mesh.vertices[c] - mesh.vertices[a]);
            if (n.dot(outward) >= 0)
              mesh.triangles.emplace_back(a, b, c);
            else
              mesh.triangles.emplace_back(a, c, b);
          };
          if (n_in == 1 || n_out == 1) {
            const int lone = n_in == 1 ? in[0] : out[0];
            const int* others = n_in == 1 ? out : in;
            emit(cut(lone, others[0]), cut(lone, others[1]), cut(lone, others[2]));
          } else {
            const int a = in[0], b = in[1], c = out[0], d = out[1];
            const int ac = cut(a, c), ad = cut(a, d), bd = cut(b, d), bc = cut(b, c);
            emit(ac, ad, bd);
            emit(ac, bd, bc);
          }
        }
      }
  return mesh;
}

// A smooth random vector field: per axis a sum of plane waves with wavelengths near λ
// and random directions, scaled to the requested RMS.
class DisplacementField {
 public:
  DisplacementField(double amplitude, double wavelength, std::uint64_t seed)
      : amplitude_(amplitude) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal(0, 1);
    std::uniform_real_distribution<double> uniform(0, 1);
    for (auto& axis : waves_)
      for (Wave& w : axis) {
        const Eigen::Vector3d direction =
            Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        w.k = direction * (2 * std::numbers::pi / (wavelength * (0.7 + 0.6 * uniform(rng))));
        w.phase = 2 * std::numbers::pi * uniform(rng);
      }
  }
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const {
    Eigen::Vector3d d;
    for (int a = 0; a < 3; ++a) {
      double sum = 0;
      for (const Wave& w : waves_[a]) sum += std::cos(w.k.dot(x) + w.phase);
      d[a] = amplitude_ * std::sqrt(2.0 / kWaves) * sum;
    }
    return d;
  }

 private:
  static constexpr int kWaves = 12;
  struct Wave {
    Eigen::Vector3d k;
    double phase;
  };
  double amplitude_;
  Wave waves_[3][kWaves];
};

}  // namespace

TriangleMesh SimulateCoarseGeometry(const RayCaster& truth, const Eigen::AlignedBox3d& region,
                                    const Eigen::AlignedBox3d& specimen,
                                    const SimulatedCoarseOptions& options, std::uint64_t seed) {
  options.Check("coarse.");
  if (region.isEmpty()) throw std::logic_error("empty coarse-geometry region");
  Grid grid;
  grid.spacing = options.voxel_um;
  // An irrational sub-voxel offset keeps the columns off the vertices and edges of
  // axis-aligned meshes.
  grid.origin = region.min() + Eigen::Vector3d(0.3183, 0.2718, 0.1414) * grid.spacing;
  const Eigen::Vector3d size = region.sizes();
  grid.nx = static_cast<int>(std::ceil(size.x() / grid.spacing)) + 1;
  grid.ny = static_cast<int>(std::ceil(size.y() / grid.spacing)) + 1;
  grid.nz = static_cast<int>(std::ceil(size.z() / grid.spacing)) + 1;
  if (static_cast<double>(grid.nx) * grid.ny * grid.nz > 4e8)
    ThrowSettingError("coarse.voxel_um", "too fine for the region (over 4e8 voxels)");
  grid.values.assign(static_cast<size_t>(grid.nx) * grid.ny * grid.nz, 0.0f);
  FillOccupancy(truth, grid);
  const double sigma = options.blur_um / grid.spacing;
  if (sigma > 0)
    for (int axis = 0; axis < 3; ++axis) BlurAxis(grid, axis, sigma);
  TriangleMesh mesh = ExtractLevelSet(grid);

  const DisplacementField displacement(options.noise_amplitude_um, options.noise_wavelength_um,
                                       seed);
  for (Eigen::Vector3d& v : mesh.vertices) v += displacement(v);

  if ((options.holes > 0 || options.hole_fraction > 0) && !mesh.vertices.empty()) {
    // The specimen's part: above the substrate and within the specimen's bounds.
    auto on_specimen = [&](const Eigen::Vector3d& p) {
      return specimen.exteriorDistance(p) == 0 && p.z() > 0.5;
    };
    std::vector<int> candidates;
    for (int v = 0; v < static_cast<int>(mesh.vertices.size()); ++v)
      if (on_specimen(mesh.vertices[v])) candidates.push_back(v);
    const std::size_t T = mesh.triangles.size();
    std::vector<Eigen::Vector3d> centroid(T);
    std::vector<double> part_area(T, 0.0);  // 0 outside the specimen's part
    double total_part_area = 0;
    for (std::size_t t = 0; t < T; ++t) {
      const Eigen::Vector3i& f = mesh.triangles[t];
      const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                            &c = mesh.vertices[f[2]];
      centroid[t] = (a + b + c) / 3;
      if (on_specimen(centroid[t])) part_area[t] = 0.5 * (b - a).cross(c - a).norm();
      total_part_area += part_area[t];
    }
    std::vector<char> cut(T, 0);
    double cut_area = 0;
    std::mt19937_64 rng(seed + 1);
    auto cut_hole = [&] {
      const Eigen::Vector3d centre = mesh.vertices[candidates[rng() % candidates.size()]];
      for (std::size_t t = 0; t < T; ++t)
        if (!cut[t] && (centroid[t] - centre).norm() < options.hole_radius_um) {
          cut[t] = 1;
          cut_area += part_area[t];
        }
    };
    for (int h = 0; h < options.holes && !candidates.empty(); ++h) cut_hole();
    // Bounded: a fraction near 1 would otherwise need holes on every last sliver.
    for (int extra = 0; extra < 100000 && !candidates.empty() &&
                        cut_area < options.hole_fraction * total_part_area;
         ++extra)
      cut_hole();
    std::vector<Eigen::Vector3i> kept;
    for (std::size_t t = 0; t < T; ++t)
      if (!cut[t]) kept.push_back(mesh.triangles[t]);
    mesh.triangles = std::move(kept);
  }
  return mesh;
}

CoarseDepth RenderCoarseDepth(const RayCaster& coarse, const Camera& camera) {
  const int width = camera.width(), height = camera.height();
  CoarseDepth out{FloatImage::Constant(height, width, std::numeric_limits<float>::quiet_NaN()),
                  FloatImage::Zero(height, width)};
#pragma omp parallel for schedule(dynamic, 8)
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) {
      const Ray ray = camera.PixelCentreRay(col, row);
      const RayHit hit = coarse.Intersect(ray);
      if (!hit.Hit()) continue;
      out.depth(row, col) = static_cast<float>(camera.WorldToCamera(ray.At(hit.t)).z());
      out.confidence(row, col) =
          static_cast<float>(std::clamp(-hit.normal.dot(ray.direction), 0.0, 1.0));
    }
  return out;
}

}  // namespace semfield
