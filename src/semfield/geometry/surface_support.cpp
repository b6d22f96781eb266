#include "semfield/geometry/surface_support.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"

namespace semfield {
namespace {

double MedianEdge(const TriangleMesh& mesh) {
  std::vector<double> edges;
  edges.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles)
    edges.push_back((mesh.vertices[t[1]] - mesh.vertices[t[0]]).norm());
  if (edges.empty()) return 0;
  std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
  return edges[edges.size() / 2];
}

void AddAreas(const TriangleMesh& mesh, SurfaceSupport& support) {
  const std::vector<std::uint8_t> triangles = SupportedTriangles(mesh, support);
  support.supported_area = support.unsupported_area = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    (triangles[t] ? support.supported_area : support.unsupported_area) +=
        TriangleArea(mesh, mesh.triangles[t]);
}

}  // namespace

void SupportOptions::Check(std::string_view prefix) const {
  if (!(max_incidence_deg > 0 && max_incidence_deg <= 90))
    ThrowSettingError(prefix, "max_incidence_deg", "must be in (0, 90] degrees");
  if (min_views < 1 || min_views > 100000)
    ThrowSettingError(prefix, "min_views", "must be in [1, 100000]");
}

std::size_t SurfaceSupport::SupportedVertices() const {
  return static_cast<std::size_t>(std::count(supported.begin(), supported.end(), 1));
}

SurfaceSupport ComputeSurfaceSupport(const TriangleMesh& mesh, const std::vector<Camera>& cameras,
                                     const SupportOptions& options) {
  options.Check();
  const std::size_t n = mesh.vertices.size();
  SurfaceSupport support;
  support.views.assign(n, 0);
  support.incidence_deg.assign(n, -1.0f);
  support.supported.assign(n, 0);
  support.best_view.assign(n, -1);
  if (mesh.Empty()) return support;
  const RayCaster caster(mesh, /*substrate=*/false);
  const std::vector<Eigen::Vector3d> normals = VertexNormals(mesh);
  // Rays start outside the mesh's bounds; an occluder counts only this far before the vertex
  // (its own triangles meet the ray at the vertex, within rounding at the start's distance).
  const double back_off = caster.MeshBounds().diagonal().norm() + 1;
  const double tolerance = std::max(0.5 * MedianEdge(mesh), 1e-5 * back_off);
  const double cos_range = std::cos(options.max_incidence_deg * std::numbers::pi / 180);
  constexpr int kPacket = RayCaster::kPacket;
  const auto count = static_cast<std::int64_t>(n);
  // Per vertex, the largest cos θ among the views that see it first.
  std::vector<double> best_cos(n, -2.0);
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t first = 0; first < count; first += kPacket) {
    const int size = static_cast<int>(std::min<std::int64_t>(kPacket, count - first));
    Eigen::Vector3d origins[kPacket];
    Eigen::Vector3f directions[kPacket];
    float t_max[kPacket];
    double cos_theta[kPacket];
    int vertex[kPacket];
    bool occluded[kPacket];
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const Camera& camera = cameras[c];
      int m = 0;
      for (int k = 0; k < size; ++k) {
        const std::int64_t i = first + k;
        const Eigen::Vector3d& p = mesh.vertices[i];
        const Eigen::Vector3d uvz = camera.Project(p);
        if (!(uvz.x() >= 0 && uvz.x() < camera.width() && uvz.y() >= 0 &&
              uvz.y() < camera.height()))
          continue;
        Eigen::Vector3d direction;
        double distance;
        if (camera.projection() == Projection::kPinhole) {
          if (!(uvz.z() > 0)) continue;
          distance = (p - camera.Centre()).norm();
          direction = (p - camera.Centre()) / distance;
        } else {
          direction = camera.ViewDirection();
          distance = back_off;
        }
        const double c = -normals[i].dot(direction);
        if (!(c > 0)) continue;  // faces away (θ ≥ 90°)
        origins[m] = p - distance * direction;
        directions[m] = direction.cast<float>();
        t_max[m] = static_cast<float>(distance - tolerance);
        cos_theta[m] = c;
        vertex[m] = static_cast<int>(i);
        ++m;
      }
      if (m == 0) continue;
      caster.OccludedPacket(origins, directions, t_max, m, occluded);
      for (int k = 0; k < m; ++k) {
        if (occluded[k]) continue;
        const int i = vertex[k];
        if (cos_theta[k] > best_cos[i]) {
          best_cos[i] = cos_theta[k];
          support.best_view[i] = static_cast<int>(c);
        }
        if (cos_theta[k] > cos_range) ++support.views[i];
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (best_cos[i] > -1)
      support.incidence_deg[i] =
          static_cast<float>(std::acos(std::min(1.0, best_cos[i])) * 180 / std::numbers::pi);
    support.supported[i] = support.views[i] >= options.min_views;
  }
  AddAreas(mesh, support);
  return support;
}

SurfaceSupport PickVertices(const SurfaceSupport& support, const std::vector<int>& vertex_map,
                            const TriangleMesh& mesh) {
  SurfaceSupport picked;
  for (int i : vertex_map) {
    picked.views.push_back(support.views.at(i));
    picked.incidence_deg.push_back(support.incidence_deg.at(i));
    picked.supported.push_back(support.supported.at(i));
    picked.best_view.push_back(support.best_view.at(i));
  }
  AddAreas(mesh, picked);
  return picked;
}

std::vector<std::uint8_t> SupportedTriangles(const TriangleMesh& mesh,
                                             const SurfaceSupport& support) {
  std::vector<std::uint8_t> supported(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& v = mesh.triangles[t];
    supported[t] = support.supported[v[0]] + support.supported[v[1]] + support.supported[v[2]] >= 2;
  }
  return supported;
}

}  // namespace semfield
