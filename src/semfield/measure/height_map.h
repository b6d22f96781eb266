#pragma once
// A view's height map, the 2.5-D picture SPM and SEM-metrology tools (Gwyddion,
// MountainsSEM, ImageJ/Fiji) measure on: per pixel of an orthographic view, the height of
// the surface the pixel's ray meets first, along the view's axis, above the substrate.
// Written as Gwyddion Simple Field (GSF) and as a 32-bit float TIFF.
#include <filesystem>
#include <string>

#include "semfield/core/camera.h"
#include "semfield/core/image.h"
#include "semfield/core/triangle_mesh.h"

namespace semfield {

struct HeightMap {
  FloatImage height;    // µm; NaN where the pixel's ray meets no surface
  double pixel_um = 0;  // square pixels, µm
  std::string title;
  // What "µm" above is: "µm", or the unit of a scene of unknown scale ("px": pixels of the
  // images; "scene units") that the heights and the pixel are in instead.
  std::string unit = "µm";

  bool InUm() const { return unit == "µm"; }
  std::string AsciiUnit() const { return InUm() ? "um" : unit; }  // for TIFF and PNG text
  // µm per pixel where the scale is known (scale bars, metric resolutions); 0 otherwise.
  double MetricPixelUm() const { return InUm() ? pixel_um : 0.0; }

  int Width() const { return static_cast<int>(height.cols()); }
  int Height() const { return static_cast<int>(height.rows()); }
};

// `mesh` and `camera` in scene units of `um_per_unit` µm. The height is measured from where
// the substrate plane z = 0 crosses the view's centre ray, toward the detector, so that the
// top view's map is the surface's z. InputError for a pinhole view (no metric pixel), a view
// parallel to the substrate, or an empty mesh.
HeightMap HeightMapOfView(const TriangleMesh& mesh, const Camera& camera, double um_per_unit,
                          const std::string& title);

// Gwyddion Simple Field 1.0: a text header (XRes, YRes, XReal, YReal in metres, XYUnits and
// ZUnits "m", Title) padded with NULs to a multiple of 4, then little-endian float32 heights
// in metres, row by row. GSF has no mask: Gwyddion fills the NaNs on loading. Atomic.
void WriteGsf(const std::filesystem::path& path, const HeightMap& map);

// 32-bit float TIFF of the heights in µm, the pixel size in XResolution/YResolution (pixels
// per centimetre) and, for ImageJ/Fiji, "unit=micron" in ImageDescription. Atomic.
void WriteHeightTiff(const std::filesystem::path& path, const HeightMap& map);

}  // namespace semfield
