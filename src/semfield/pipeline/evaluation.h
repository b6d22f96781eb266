#pragma once
// The metrics of SPEC §10 for a result folder (a reconstruction's or a baseline's) of a
// simulated dataset: what `semfield eval` prints and writes as metrics.json, and what the
// Python package's semfield.evaluate returns.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "semfield/core/scene_box.h"
#include "semfield/eval/rigid_alignment.h"
#include "semfield/eval/surface_metrics.h"
#include "semfield/eval/view_metrics.h"
#include "semfield/geometry/surface_support.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield {

struct EvaluationOptions {
  std::string mesh = ResultFolder::kMesh;  // inside the result, scene units
  // Where the truth counts, in µm (scene units without um_per_unit); none: the specimen's
  // bounds above the substrate + 10 % (RegionOfInterest).
  std::optional<SceneBox> region_um;
  // First register the result rigidly to the truth (a result made in its own frame, e.g.
  // from the simulated TIFFs): by the two datasets' cameras of the same views, then ICP.
  bool align = false;
  SurfaceMetricOptions surface;  // fscore_threshold in µm

  void Check() const;  // InputError naming the setting (mesh, region, samples, ...)
};

// What the evaluation found, in µm; ToJson() is metrics.json.
struct EvaluationSummary {
  SurfaceMetrics reconstruction;   // Chamfer, accuracy, completeness in µm
  std::optional<double> e_bse;     // without a learned detector model: none
  std::optional<double> s_shadow;  // without full-size view maps: none
  struct AlignmentReport {
    RigidTransform from_cameras;  // translation in µm
    RigidTransform transform;     // translation in µm
    double rms_before_um = 0, rms_after_um = 0;
    int iterations = 0;
  };
  std::optional<AlignmentReport> alignment;
  // A single view's result (photometric stereo): its surface in that view against the
  // truth's, heights and relief in µm.
  struct ViewReport {
    int view = 0;
    ViewSurfaceMetrics metrics;
  };
  std::optional<ViewReport> view_surface;
  // The result's surface split by its support from the views of the dataset it was made
  // from (ComputeSurfaceSupport): the supported triangles scored against the truth as a mesh
  // of their own (what `extract.keep=supported` writes), the rest by its accuracy; areas
  // inside the region of interest.
  struct SupportReport {
    std::optional<SurfaceMetrics> supported;        // none if no triangle is supported
    std::optional<double> unsupported_accuracy_um;  // none if every triangle is
    double supported_area_um2 = 0, unsupported_area_um2 = 0;
    SupportOptions options;
  };
  SupportReport support;
  // What was measured how: the truth mesh, its samples, the threshold and region.
  std::filesystem::path truth_mesh;
  int truth_views = 0;
  int samples_per_surface = 0;
  double fscore_threshold_um = 0;
  SceneBox region;  // scene units

  std::string BriefReport() const;  // one line: Chamfer, normal error, F-score, E_BSE, S_shadow
  nlohmann::json ToJson() const;    // "reconstruction", "E_BSE", "S_shadow", "alignment",
                                    // "support", "definitions", "summary"
};

// metrics.json (EvaluationSummary::ToJson), written atomically.
void WriteMetrics(const EvaluationSummary& summary, const std::filesystem::path& path);

// InputError naming the file: a result ResultFolder::Open refuses (one whose dataset is gone
// is scored if the truth's dataset is the data its dataset.json recorded), a truth dataset
// that is not simulated, a result made from another dataset (unless aligned), missing or
// corrupt files.
EvaluationSummary EvaluateResult(const std::filesystem::path& result,
                                 const std::filesystem::path& truth_dataset,
                                 const EvaluationOptions& options = {});

}  // namespace semfield
