#include "semfield/measure/height_map.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "semfield/acquisition/tiff_file.h"
#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/io/atomic_file.h"

namespace semfield {

HeightMap HeightMapOfView(const TriangleMesh& mesh, const Camera& camera, double um_per_unit,
                          const std::string& title) {
  if (camera.projection() != Projection::kOrthographic)
    throw InputError(title +
                     ": a height map needs an orthographic view (a pinhole view has no "
                     "one pixel size)");
  if (mesh.Empty()) throw InputError(title + ": the mesh has no triangles");
  const Eigen::Vector3d axis = camera.ViewDirection();
  if (!(std::abs(axis.z()) > 1e-6))
    throw InputError(title + ": the view looks along the substrate; no height above it");
  // Orthographic rays start on the camera plane, so the distance along one is its depth;
  // the substrate plane's depth on the centre ray is the zero of the heights.
  const Ray centre = camera.PixelRay(0.5 * camera.width(), 0.5 * camera.height());
  const double zero_depth = -centre.origin.z() / centre.direction.z();
  HeightMap map;
  map.title = title;
  map.pixel_um = um_per_unit / camera.K()(0, 0);
  map.height.resize(camera.height(), camera.width());
  const RayCaster caster(mesh, false);
#pragma omp parallel for schedule(dynamic, 4)
  for (int row = 0; row < camera.height(); ++row) {
    for (int col = 0; col < camera.width(); ++col) {
      const RayHit hit = caster.Intersect(camera.PixelCentreRay(col, row));
      map.height(row, col) = hit.Hit() ? static_cast<float>((zero_depth - hit.t) * um_per_unit)
                                       : std::numeric_limits<float>::quiet_NaN();
    }
  }
  return map;
}

void WriteGsf(const std::filesystem::path& path, const HeightMap& map) {
  // SI metres, or a unit Gwyddion shows as it is written (px) without a scale.
  const bool metres = map.InUm();
  const double scale = metres ? 1e-6 : 1.0;
  const std::string unit = metres ? "m" : map.unit == "px" ? "px" : "";
  std::string header = fmt::format(
      "Gwyddion Simple Field 1.0\nXRes = {}\nYRes = {}\nXReal = {:.9g}\nYReal = {:.9g}\n"
      "XYUnits = {}\nZUnits = {}\nTitle = {}\n",
      map.Width(), map.Height(), map.Width() * map.pixel_um * scale,
      map.Height() * map.pixel_um * scale, unit, unit, map.title);
  header.append(4 - header.size() % 4, '\0');  // one to four NULs
  std::vector<std::byte> bytes(header.size() + 4 * map.height.size());
  std::memcpy(bytes.data(), header.data(), header.size());
  float* data = reinterpret_cast<float*>(bytes.data() + header.size());
  for (Eigen::Index i = 0; i < map.height.size(); ++i)
    data[i] = map.height.data()[i] * static_cast<float>(scale);  // little-endian host (x86-64)
  WriteFileAtomically(path, bytes);
}

void WriteHeightTiff(const std::filesystem::path& path, const HeightMap& map) {
  // The TIFF's resolution is metric: none for a map of unknown scale.
  WriteFloatTiff(path, map.height, map.MetricPixelUm(),
                 fmt::format("{}: height above the substrate in {}, pixel {:.9g} {}", map.title,
                             map.AsciiUnit(), map.pixel_um, map.AsciiUnit()));
}

}  // namespace semfield
