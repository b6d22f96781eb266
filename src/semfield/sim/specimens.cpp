#include "semfield/sim/specimens.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <unordered_map>

#include "semfield/core/error.h"
#include "semfield/io/mesh_io.h"

namespace semfield {

namespace {

constexpr double kPi = std::numbers::pi;
// Parts start this far below the substrate plane, so no face coincides with it (µm).
constexpr double kEmbedding = 0.1;

// Flips every triangle if the closed surface encloses negative volume.
void OrientOutward(TriangleMesh& mesh) {
  double volume = 0;
  for (const Eigen::Vector3i& t : mesh.triangles)
    volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  if (volume < 0)
    for (Eigen::Vector3i& t : mesh.triangles) std::swap(t[1], t[2]);
}

// Closed surface of revolution about the z axis of a profile (r, z) that starts and ends
// on the axis (r = 0).
TriangleMesh Revolve(const std::vector<Eigen::Vector2d>& profile, int segments) {
  TriangleMesh mesh;
  std::vector<int> ring_start;
  for (const Eigen::Vector2d& p : profile) {
    ring_start.push_back(static_cast<int>(mesh.vertices.size()));
    if (p.x() <= 0) {
      mesh.vertices.emplace_back(0, 0, p.y());
      continue;
    }
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      mesh.vertices.emplace_back(p.x() * std::cos(a), p.x() * std::sin(a), p.y());
    }
  }
  for (size_t k = 0; k + 1 < profile.size(); ++k) {
    const bool axis0 = profile[k].x() <= 0, axis1 = profile[k + 1].x() <= 0;
    if (axis0 && axis1) continue;
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      const int a0 = ring_start[k] + (axis0 ? 0 : s), a1 = ring_start[k] + (axis0 ? 0 : s1);
      const int b0 = ring_start[k + 1] + (axis1 ? 0 : s), b1 = ring_start[k + 1] + (axis1 ? 0 : s1);
      if (!axis0) mesh.triangles.emplace_back(a0, a1, b0 == b1 ? b0 : b1);
      if (!axis1) mesh.triangles.emplace_back(a0, b1, b0);
    }
  }
  OrientOutward(mesh);
  return mesh;
}

TriangleMesh Icosphere(int subdivisions) {
  const double g = (1 + std::sqrt(5.0)) / 2;
  TriangleMesh mesh;
  for (const auto& v : {Eigen::Vector3d(-1, g, 0),
                        {1, g, 0},
                        {-1, -g, 0},
                        {1, -g, 0},
                        {0, -1, g},
                        {0, 1, g},
                        {0, -1, -g},
                        {0, 1, -g},
                        {g, 0, -1},
                        {g, 0, 1},
                        {-g, 0, -1},
                        {-g, 0, 1}})
    mesh.vertices.push_back(v.normalized());
  mesh.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    std::unordered_map<std::uint64_t, int> midpoint;
    auto middle = [&](int a, int b) {
      const std::uint64_t key = static_cast<std::uint64_t>(std::min(a, b)) << 32 | std::max(a, b);
      const auto [it, inserted] = midpoint.try_emplace(key, static_cast<int>(mesh.vertices.size()));
      if (inserted) mesh.vertices.push_back((mesh.vertices[a] + mesh.vertices[b]).normalized());
      return it->second;
    };
    std::vector<Eigen::Vector3i> finer;
    finer.reserve(mesh.triangles.size() * 4);
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const int ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      finer.emplace_back(t[0], ab, ca);
      finer.emplace_back(t[1], bc, ab);
      finer.emplace_back(t[2], ca, bc);
      finer.emplace_back(ab, bc, ca);
    }
    mesh.triangles = std::move(finer);
  }
  OrientOutward(mesh);
  return mesh;
}

std::vector<Eigen::Vector3d> FibonacciSphere(int count, double twist) {
  std::vector<Eigen::Vector3d> points;
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1 - (2 * i + 1.0) / count;
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double a = golden * i + twist;
    points.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  return points;
}

TriangleMesh Terrace(const SpecimenOptions& o) {
  // A spherical cap of base radius R and height H printed in layers of height h. The
  // ellipsoidal voxel of two-photon lithography rounds each layer's edge, so the profile is
  // a smoothed staircase: height h·(q + S(f)) where the cap's height is h·(q + f) and
  // S(f) = f − a·sin(2πf)/(2π) leaves nearly flat terraces (slope (1 − a) of the cap's)
  // joined by steep risers (slope (1 + a)).
  const double R = 30 * o.scale, H = 15 * o.scale, h = o.layer_height_um;
  const double rho = (R * R + H * H) / (2 * H);  // sphere radius of the cap
  const double a = 0.85;
  const int samples_per_layer = 8;
  const int samples = std::max(2, static_cast<int>(std::ceil(H / h * samples_per_layer)));
  std::vector<Eigen::Vector2d> profile{{0, -kEmbedding}, {R, -kEmbedding}};
  for (int k = 0; k < samples; ++k) {
    const double u = H * k / samples;  // height on the cap
    const double r = std::sqrt(std::max(rho * rho - (u + rho - H) * (u + rho - H), 0.0));
    const double layers = u / h, q = std::floor(layers), f = layers - q;
    profile.emplace_back(r, h * (q + f - a * std::sin(2 * kPi * f) / (2 * kPi)));
  }
  profile.emplace_back(0, H);
  return Revolve(profile, o.azimuth_segments);
}

TriangleMesh Woodpile(const SpecimenOptions& o) {
  // Six layers of bars, alternately along x and y; layers two apart are offset by half a
  // pitch, as in a woodpile photonic crystal. Consecutive layers overlap by 0.2 µm (fused).
  const double s = o.scale;
  const double pitch = 5 * s, width = 2 * s, height = 1.6 * s, step = 1.4 * s, length = 40 * s;
  const int bars = 8, layers = 6;
  TriangleMesh mesh;
  for (int layer = 0; layer < layers; ++layer) {
    const double z0 = layer == 0 ? -kEmbedding : layer * step;
    const double offset = (layer / 2) % 2 ? pitch / 2 : 0;
    for (int b = 0; b < bars; ++b) {
      const double c = (b - (bars - 1) / 2.0) * pitch + offset - pitch / 4;
      Eigen::Vector3d lo(-length / 2, c - width / 2, z0),
          hi(length / 2, c + width / 2, layer * step + height);
      if (layer % 2) {
        std::swap(lo.x(), lo.y());
        std::swap(hi.x(), hi.y());
      }
      AppendBox(mesh, lo, hi);
    }
  }
  // A walled frame around the lattice, taller than it: deep shadows on the bars next to it.
  const double inner = length / 2 + 1.0 * s, wall = 3 * s;
  const double top = (layers - 1) * step + height + 2 * s;
  AppendBox(mesh, {-inner - wall, -inner - wall, -kEmbedding}, {inner + wall, -inner, top});
  AppendBox(mesh, {-inner - wall, inner, -kEmbedding}, {inner + wall, inner + wall, top});
  AppendBox(mesh, {-inner - wall, -inner, -kEmbedding}, {-inner, inner, top});
  AppendBox(mesh, {inner, -inner, -kEmbedding}, {inner + wall, inner, top});
  return mesh;
}

TriangleMesh Pollen(const SpecimenOptions& o) {
  const double R = 20 * o.scale;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  const std::vector<Eigen::Vector3d> spines = FibonacciSphere(180, 2 * kPi * uniform(rng));
  // Reticulate ridges: the borders of spherical Voronoi cells around jittered sites.
  std::vector<Eigen::Vector3d> cells = FibonacciSphere(700, 2 * kPi * uniform(rng));
  std::normal_distribution<double> jitter(0, 0.03);
  for (Eigen::Vector3d& c : cells)
    c = (c + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng))).normalized();
  const double spine_height = 3.0 * o.scale, spine_base = 0.055;    // µm, radians
  const double ridge_height = 0.45 * o.scale, ridge_width = 0.012;  // µm, radians
  TriangleMesh mesh = Icosphere(o.sphere_subdivisions);
  const double lift = 0.85 * R;  // the grain sits slightly sunk into the substrate's adhesive
#pragma omp parallel for schedule(static)
  for (int i = 0; i < static_cast<int>(mesh.vertices.size()); ++i) {
    const Eigen::Vector3d u = mesh.vertices[i];
    double nearest = 0;
    for (const Eigen::Vector3d& s : spines) nearest = std::max(nearest, u.dot(s));
    const double spine_angle = std::acos(std::min(nearest, 1.0));
    double first = -2, second = -2;
    for (const Eigen::Vector3d& c : cells) {
      const double d = u.dot(c);
      if (d > first) {
        second = first;
        first = d;
      } else if (d > second) {
        second = d;
      }
    }
    const double border = std::acos(std::min(second, 1.0)) - std::acos(std::min(first, 1.0));
    double r = R + ridge_height * std::max(0.0, 1 - border / ridge_width);
    if (spine_angle < spine_base) r += spine_height * std::pow(1 - spine_angle / spine_base, 1.6);
    mesh.vertices[i] = r * u + Eigen::Vector3d(0, 0, lift);
  }
  return mesh;
}

TriangleMesh SiliconCarbide(const SpecimenOptions& o) {
  const double R = 22 * o.scale;
  std::mt19937_64 rng(o.seed + 17);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::normal_distribution<double> normal(0, 1);
  struct Facet {
    Eigen::Vector3d n;
    double d;
    // Fracture steps: recessed terraces of height `step` every `spacing` along t, bent
    // (conchoidal) by `bend` along b.
    Eigen::Vector3d t = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
    double step = 0, spacing = 1, bend = 0;
  };
  std::vector<Facet> facets;
  // A flat bottom facet to rest on, then random cleavage and fracture planes.
  Facet bottom;
  bottom.n = -Eigen::Vector3d::UnitZ();
  bottom.d = 0.5 * R;
  facets.push_back(bottom);
  for (int k = 0; k < 22; ++k) {
    Eigen::Vector3d n(normal(rng), normal(rng), normal(rng));
    n.normalize();
    Facet f;
    f.n = n;
    f.d = R * (0.72 + 0.28 * uniform(rng));
    f.t = n.unitOrthogonal();
    f.b = n.cross(f.t);
    if (k % 4 == 1 && n.z() > -0.2) {
      f.step = (0.3 + 0.5 * uniform(rng)) * o.scale;
      f.spacing = (1.5 + 2.5 * uniform(rng)) * o.scale;
      f.bend = 0.04 * (uniform(rng) - 0.5) / o.scale;
    }
    facets.push_back(f);
  }
  TriangleMesh mesh = Icosphere(o.sphere_subdivisions);
  const double lift = 0.5 * R - kEmbedding;
  for (Eigen::Vector3d& v : mesh.vertices) {
    const Eigen::Vector3d u = v;
    double r = 1.6 * R;  // bound where no facet faces this direction
    for (const Facet& f : facets) {
      const double along = u.dot(f.n);
      if (along <= 1e-6) continue;
      double distance = f.d / along;
      if (f.step > 0) {
        const Eigen::Vector3d x = distance * u;
        const double coordinate = x.dot(f.t) + f.bend * x.dot(f.b) * x.dot(f.b);
        const double terraces = std::clamp(std::floor(coordinate / f.spacing), 0.0, 4.0);
        distance = (f.d - f.step * terraces) / along;
      }
      r = std::min(r, distance);
    }
    v = std::max(r, 0.2 * R) * u + Eigen::Vector3d(0, 0, lift);
  }
  return mesh;
}

// The pad: a square frustum (20° sides) whose top holds a Vickers pyramid pit (faces 22° from
// the surface, edges of the square along x and y). Closed, a few large planar faces.
TriangleMesh Indent(const SpecimenOptions& o) {
  const double outer = 40 * o.scale, top = 18 * o.scale, pit = 14 * o.scale;
  const double height = (outer - top) * std::tan(20 * kPi / 180);
  const double depth = pit * std::tan(22 * kPi / 180);
  TriangleMesh mesh;
  const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};  // counter-clockwise
  auto ring = [&](double half, double z) {
    const int base = static_cast<int>(mesh.vertices.size());
    for (const auto& c : corner) mesh.vertices.emplace_back(c[0] * half, c[1] * half, z);
    return base;
  };
  const int bottom = ring(outer, -kEmbedding), rim = ring(top, height), edge = ring(pit, height);
  const int apex = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0, 0, height - depth);
  auto quad = [&](int a, int b, int c, int d) {
    mesh.triangles.emplace_back(a, b, c);
    mesh.triangles.emplace_back(a, c, d);
  };
  quad(bottom, bottom + 3, bottom + 2, bottom + 1);  // seen from below
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    quad(bottom + k, bottom + n, rim + n, rim + k);  // sides
    quad(rim + k, rim + n, edge + n, edge + k);      // the pad's top around the pit
    mesh.triangles.emplace_back(edge + k, edge + n, apex);
  }
  OrientOutward(mesh);
  return mesh;
}

// A trefoil knot of a tube (radius 3.5 µm) lying on the substrate, ~50 µm across: its
// strands cross over each other with 2.7 µm of air between them, so every crossing hides an
// underside and a gap that only some views see into.
TriangleMesh Knot(const SpecimenOptions& o) {
  const double s = o.scale, a = 8 * s, h = 8 * s, radius = 3.5 * s;
  const int along = 960, around = 48;
  auto centre = [&](double t) {
    return Eigen::Vector3d(a * (std::sin(t) + 2 * std::sin(2 * t)),
                           a * (std::cos(t) - 2 * std::cos(2 * t)), -h * std::sin(3 * t));
  };
  TriangleMesh mesh;
  for (int i = 0; i < along; ++i) {
    const double t = 2 * kPi * i / along, dt = 1e-4;
    const Eigen::Vector3d c = centre(t);
    const Eigen::Vector3d tangent = (centre(t + dt) - centre(t - dt)).normalized();
    // The tangent stays within 45° of the horizontal, so this frame is smooth and closes.
    const Eigen::Vector3d normal = tangent.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d binormal = tangent.cross(normal);
    for (int j = 0; j < around; ++j) {
      const double phi = 2 * kPi * j / around;
      mesh.vertices.push_back(c + radius * (std::cos(phi) * normal + std::sin(phi) * binormal));
    }
  }
  for (int i = 0; i < along; ++i)
    for (int j = 0; j < around; ++j) {
      const int i1 = (i + 1) % along, j1 = (j + 1) % around;
      mesh.triangles.emplace_back(i * around + j, i1 * around + j, i1 * around + j1);
      mesh.triangles.emplace_back(i * around + j, i1 * around + j1, i * around + j1);
    }
  OrientOutward(mesh);
  const double lift = h + radius - kEmbedding;  // the lowest strands rest on the substrate
  for (Eigen::Vector3d& v : mesh.vertices) v.z() += lift;
  return mesh;
}

// A mushroom: a stem (radius 4 µm, 10 µm tall) under a domed cap 28 µm across with a flat
// underside, an overhang that no view from above sees.
TriangleMesh Mushroom(const SpecimenOptions& o) {
  const double s = o.scale, stem = 4 * s, neck = 10 * s, cap = 14 * s, rim = 1 * s;
  const double dome = 6 * s;
  std::vector<Eigen::Vector2d> profile{
      {0, -kEmbedding}, {stem, -kEmbedding}, {stem, neck}, {cap, neck}};
  const int samples = 48;
  for (int k = 0; k < samples; ++k) {
    const double a = 0.5 * kPi * k / samples;
    profile.emplace_back(cap * std::cos(a), neck + rim + dome * std::sin(a));
  }
  profile.emplace_back(0, neck + rim + dome);
  return Revolve(profile, o.azimuth_segments);
}

// A bridge: a deck (38 × 10 × 3 µm) on two piers 12 µm tall, with 22 µm of open span under
// it.
TriangleMesh Bridge(const SpecimenOptions& o) {
  const double s = o.scale;
  TriangleMesh mesh;
  for (double side : {-1.0, 1.0})
    AppendBox(mesh, {side * 15 * s - 4 * s, -5 * s, -kEmbedding},
              {side * 15 * s + 4 * s, 5 * s, 12.2 * s});
  AppendBox(mesh, {-19 * s, -5 * s, 12 * s}, {19 * s, 5 * s, 15 * s});
  return mesh;
}

// A thin wall: two 1.2 µm walls, 14 µm tall, meeting in an L (36 and 24 µm long).
TriangleMesh Wall(const SpecimenOptions& o) {
  const double s = o.scale, half = 0.6 * s, height = 14 * s;
  TriangleMesh mesh;
  AppendBox(mesh, {-18 * s, -half, -kEmbedding}, {18 * s, half, height});
  AppendBox(mesh, {-18 * s, -half + 0.2 * s, -kEmbedding}, {-18 * s + 2 * half, 24 * s, height});
  return mesh;
}

// A plate (44 × 44 × 2 µm) on four legs 9 µm above the substrate, with a 14 µm square hole
// through its middle: the substrate seen through the hole, the plate's underside seen by none.
TriangleMesh Plate(const SpecimenOptions& o) {
  const double s = o.scale, outer = 22 * s, hole = 7 * s, overlap = 0.2 * s;
  const double z0 = 9 * s, z1 = 11 * s;
  TriangleMesh mesh;
  for (double x : {-1.0, 1.0})
    for (double y : {-1.0, 1.0})
      AppendBox(mesh, {x * 17 * s - 2.5 * s, y * 17 * s - 2.5 * s, -kEmbedding},
                {x * 17 * s + 2.5 * s, y * 17 * s + 2.5 * s, z0 + overlap});
  AppendBox(mesh, {-outer, -outer, z0}, {-hole, outer, z1});
  AppendBox(mesh, {hole, -outer, z0}, {outer, outer, z1});
  AppendBox(mesh, {-hole - overlap, -outer, z0}, {hole + overlap, -hole, z1});
  AppendBox(mesh, {-hole - overlap, hole, z0}, {hole + overlap, outer, z1});
  return mesh;
}

}  // namespace

SpecimenClass ClassOf(ProceduralSpecimen specimen) {
  switch (specimen) {
    case ProceduralSpecimen::kTerrace:
    case ProceduralSpecimen::kWoodpile:
    case ProceduralSpecimen::kKnot:
    case ProceduralSpecimen::kMushroom:
    case ProceduralSpecimen::kBridge:
    case ProceduralSpecimen::kWall:
    case ProceduralSpecimen::kPlate:
      return SpecimenClass::kTPL;
    case ProceduralSpecimen::kPollen:
      return SpecimenClass::kPollen;
    case ProceduralSpecimen::kSiC:
      return SpecimenClass::kSiC;
    case ProceduralSpecimen::kIndent:
      return SpecimenClass::kOther;
  }
  throw std::logic_error("unknown ProceduralSpecimen");
}

void SpecimenOptions::Check(std::string_view prefix) const {
  if (!(scale > 0) || !std::isfinite(scale)) ThrowSettingError(prefix, "scale", "must be > 0");
  if (!(layer_height_um > 0) || !std::isfinite(layer_height_um))
    ThrowSettingError(prefix, "layer_height_um", "must be > 0");
  if (sphere_subdivisions < 1 || sphere_subdivisions > 9)
    ThrowSettingError(prefix, "sphere_subdivisions", "must lie in 1..9");
  if (azimuth_segments < 8) ThrowSettingError(prefix, "azimuth_segments", "must be >= 8");
}

TriangleMesh MakeSpecimen(ProceduralSpecimen specimen, const SpecimenOptions& options) {
  options.Check("specimen.");
  switch (specimen) {
    case ProceduralSpecimen::kTerrace:
      return Terrace(options);
    case ProceduralSpecimen::kWoodpile:
      return Woodpile(options);
    case ProceduralSpecimen::kPollen:
      return Pollen(options);
    case ProceduralSpecimen::kSiC:
      return SiliconCarbide(options);
    case ProceduralSpecimen::kIndent:
      return Indent(options);
    case ProceduralSpecimen::kKnot:
      return Knot(options);
    case ProceduralSpecimen::kMushroom:
      return Mushroom(options);
    case ProceduralSpecimen::kBridge:
      return Bridge(options);
    case ProceduralSpecimen::kWall:
      return Wall(options);
    case ProceduralSpecimen::kPlate:
      return Plate(options);
  }
  throw std::logic_error("unknown ProceduralSpecimen");
}

TriangleMesh PlaceOnSubstrate(TriangleMesh mesh, double um_per_mesh_unit, const std::string& what) {
  if (!(um_per_mesh_unit > 0) || !std::isfinite(um_per_mesh_unit))
    ThrowSettingError("mesh_unit", "µm per mesh unit must be positive");
  CheckMesh(mesh, what);
  RequireManifoldEdges(mesh, what);
  Eigen::AlignedBox3d box;
  for (Eigen::Vector3d& v : mesh.vertices) box.extend(v *= um_per_mesh_unit);
  const double size = box.sizes().maxCoeff();
  if (!(size >= 0.05 && size <= 5000)) {
    throw InputError(what + ": specimen is " + std::to_string(size) +
                     " µm across after unit conversion (expected 0.05 µm … 5 mm); is the mesh "
                     "unit right?");
  }
  const Eigen::Vector3d shift(-box.center().x(), -box.center().y(), -box.min().z() - 1e-3 * size);
  for (Eigen::Vector3d& v : mesh.vertices) v += shift;
  return mesh;
}

Eigen::AlignedBox3d SpecimenBounds(const TriangleMesh& specimen) {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : specimen.vertices) box.extend(v);
  box.min().z() = std::max(box.min().z(), 0.0);
  return box;
}

}  // namespace semfield
