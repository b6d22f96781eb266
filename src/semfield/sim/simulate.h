#pragma once
// `semfield simulate` (SPEC §9): a dataset in the layout of SPEC §2 with ground truth.
//
// Output folder:
//   camera/NNN.npz, Q1..QK/NNN.png, SE/NNN.png, scene.yaml   (the dataset, SPEC §2)
//   truth/mesh.ply           specimen and substrate square, scene units (µm)
//   truth/visible_mesh.ply   the triangles some view sees (what a reconstruction can recover)
//   truth/coarse_mesh.ply    the coarse geometry the depth maps were rendered from
//   truth/bse_parameters.json  Φ̄, segment azimuths and the detector geometry
//   truth/simulation.json    every setting used, the seed and the resulting pixel size
//   truth/NNN.npz            depth_map (H×W z-depth), normal_map (H×W×3 world normals),
//                            shadow_map (K×H×W ψ̄; none for SE only), NaN where a pixel sees
//                            nothing
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/stage.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/manifest.h"
#include "semfield/physics/detector.h"
#include "semfield/physics/se_model.h"
#include "semfield/sim/simulated_coarse.h"

namespace semfield {

// One view of a user-given list: a stage tilt about one axis (kNone: untilted).
struct ViewTilt {
  TiltAxis axis = TiltAxis::kNone;
  double tilt_deg = 0;  // degrees
};

struct SimulationOptions {
  std::string name = "simulated";
  SpecimenClass specimen_class = SpecimenClass::kOther;
  int width = 1024;  // pixels
  int height = 768;  // pixels
  Projection projection = Projection::kOrthographic;
  // µm per pixel; 0 picks the size at which the specimen's bounding sphere spans
  // `fill_fraction` of the image's shorter side.
  double pixel_size_um = 0;
  double fill_fraction = 0.95;
  // Pinhole cameras: distance from the projection centre to the rotation centre, in image
  // widths (at the centre); long, as Metashape calibrates SEM series.
  double pinhole_distance_widths = 30;
  StagePlanOptions stage;       // tilt range and step; centre and distance are derived
  std::vector<ViewTilt> views;  // if not empty, these views replace the stage plan
  DetectorType detector_type = DetectorType::k4Q;
  DetectorGeometry detector;  // segment azimuths must match detector_type's count
  SimulatedBseOptions bse;
  int shadow_rays_per_segment = 64;
  bool shadow_early_out = false;          // see ViewRenderOptions::shadow_early_out
  double bse_noise_sigma = 0.9142 / 255;  // intensity units (SPEC §9)
  bool se_images = true;
  // False: an SE-only acquisition (no Q folders; the truth has no shadow maps).
  bool bse_images = true;
  SeOptions se;
  SimulatedCoarseOptions coarse;
  bool substrate = true;  // the specimen stands on the plane z = 0
  std::uint64_t seed = 1;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// The cameras Simulate uses for `specimen`: the stage poses about the centre of its bounds.
std::vector<Camera> SimulationCameras(const TriangleMesh& specimen,
                                      const SimulationOptions& options);
// Pixel size in µm (the option, or the automatic choice).
double SimulationPixelSize(const TriangleMesh& specimen, const SimulationOptions& options);

struct SimulationSummary {
  int views = 0;
  double pixel_size_um = 0;
  std::size_t triangles = 0;  // of the specimen
  std::size_t coarse_triangles = 0;
  double seconds_scene = 0, seconds_coarse = 0, seconds_views = 0, seconds_writing = 0;
};

// Called after each view is rendered: (views done, views in all).
using SimulationProgress = std::function<void(int, int)>;

// Renders every view of `specimen` (µm, on the substrate) and writes the dataset and its
// truth folder to `output`.
SimulationSummary Simulate(const TriangleMesh& specimen, const SimulationOptions& options,
                           const std::filesystem::path& output,
                           const SimulationProgress& progress = {});

}  // namespace semfield
