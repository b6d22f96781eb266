#include "semfield/workflow/extraction.h"

#include <fmt/format.h>

#include "semfield/core/error.h"
#include "semfield/io/dataset.h"
#include "semfield/io/output_folder.h"
#include "semfield/pipeline/reconstruct.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield {

namespace fs = std::filesystem;

void ExtractAgainOptions::Check() const {
  if (resolution != 0 && (resolution < 8 || resolution > 4096))
    ThrowSettingError("resolution", "must be in [8, 4096] (0: the run's)");
  if (region && (!region->lo.allFinite() || !region->hi.allFinite() ||
                 !(region->lo.array() < region->hi.array()).all()))
    ThrowSettingError("region", "needs finite (xmin, ymin, zmin) < (xmax, ymax, zmax)");
}

std::string ExtractAgainSummary::BriefReport() const {
  return fmt::format("mesh: {} triangles ({} of {} components kept) at {}³ from step {} → {}",
                     triangles, components_kept, components, resolution, step, output.string());
}

ExtractAgainSummary ExtractAgain(const fs::path& result_path, const ExtractAgainOptions& options) {
  options.Check();
  const ResultFolder result = ResultFolder::Open(result_path);
  std::vector<std::string> overrides;
  if (options.resolution > 0)
    overrides.push_back(fmt::format("extract.resolution={}", options.resolution));
  // The settings the run recorded, so that the field is rebuilt as it was trained.
  const ReconstructionOptions settings = result.ReadSettings(overrides);
  const Dataset& dataset = result.dataset();
  std::optional<SceneBox> region;
  if (options.region) {
    const double um = dataset.manifest.um_per_unit.value_or(1.0);
    region = SceneBox{options.region->lo / um, options.region->hi / um};
  }
  ExtractAgainSummary summary;
  summary.resolution = settings.extract.resolution;
  summary.output = options.output.empty() ? result.extraction(summary.resolution) : options.output;
  const std::vector<std::string> files =
      ResultFolder::MeshFiles(dataset.manifest.um_per_unit.has_value());
  CheckInputOutside(result.path(), summary.output, files, "the result it reads");
  CheckInputOutside(dataset.root, summary.output, files, "the result's dataset");
  CheckOutputOutside(summary.output, result.path(), ResultFolder::ReconstructionOutputs(),
                     "the result it reads");
  CheckOutputOutside(summary.output, dataset.root, DatasetEntries(), "the result's dataset");
  ReconstructionSummary extraction;
  const KeptSurface kept = ExtractFromCheckpoint(result, settings, region, &extraction);
  const TriangleMesh& mesh = kept.mesh;
  OutputFolder folder(summary.output, "extract");
  // The default folder is extract's by its name (an earlier version wrote it without a
  // manifest).
  const fs::path staging = folder.StartStaged(files, options.overwrite || options.output.empty());
  WriteMeshes(mesh, dataset.manifest.um_per_unit, staging, SupportProperties(kept));
  folder.Commit();
  summary.step = extraction.end_step;
  summary.triangles = mesh.triangles.size();
  summary.components_kept = extraction.components_kept;
  summary.components = extraction.components;
  return summary;
}

}  // namespace semfield
