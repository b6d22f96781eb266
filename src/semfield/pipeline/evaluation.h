#pragma once
// The metrics of SPEC §10 for a result folder (a reconstruction's or a baseline's) of a
// simulated dataset: what `semfield eval` prints and writes as metrics.json, and what the
// Python package's semfield.evaluate returns.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "semfield/core/scene_box.h"
#include "semfield/eval/surface_metrics.h"

namespace semfield {

struct EvaluationOptions {
  std::string mesh = "mesh.ply";  // inside the result, scene units
  // Where the truth counts, in µm (scene units without um_per_unit); none: the specimen's
  // bounds above the substrate + 10 % (RegionOfInterest).
  std::optional<SceneBox> region_um;
  // First register the result rigidly to the truth (a result made in its own frame, e.g.
  // from the simulated TIFFs): by the two datasets' cameras of the same views, then ICP.
  bool align = false;
  SurfaceMetricOptions surface;  // fscore_threshold in µm
};

// The metrics document: "reconstruction" (Chamfer, accuracy, completeness in µm, precision,
// recall, F-score, normal errors), "E_BSE" and "S_shadow" (null without a detector model or
// full-size view maps), "alignment", "definitions" and a one-line "summary". InputError
// naming the file: a truth dataset that is not simulated, a result made from another
// dataset (unless aligned), missing or corrupt files.
nlohmann::json EvaluateResult(const std::filesystem::path& result,
                              const std::filesystem::path& truth_dataset,
                              const EvaluationOptions& options = {});

}  // namespace semfield
