// `semfield eval RESULT --truth DATASET`: the metrics of SPEC §10 for a reconstruction of a
// simulated dataset (EvaluateResult), written as RESULT/metrics.json.
#include <fmt/format.h>

#include "commands.h"
#include "semfield/core/error.h"
#include "semfield/pipeline/evaluation.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield::cli {
namespace {

struct EvalArgs {
  std::string result, truth, output;
  std::vector<double> roi_um;  // xmin ymin zmin xmax ymax zmax, or empty: the default
  EvaluationOptions options;
};

int RunEval(const EvalArgs& args) {
  EvaluationOptions options = args.options;
  if (!args.roi_um.empty()) options.region_um = RegionFromMicrometres(args.roi_um, 1.0);
  const EvaluationSummary summary = EvaluateResult(args.result, args.truth, options);
  WriteMetrics(summary, args.output.empty() ? ResultFolder(args.result).metrics()
                                            : std::filesystem::path(args.output));
  fmt::print("{}\n", summary.BriefReport());
  return 0;
}

}  // namespace

SceneBox RegionFromMicrometres(const std::vector<double>& roi_um, double um) {
  const Eigen::Vector3d lo(roi_um.at(0), roi_um.at(1), roi_um.at(2));
  const Eigen::Vector3d hi(roi_um.at(3), roi_um.at(4), roi_um.at(5));
  if (!(lo.array() < hi.array()).all())
    ThrowSettingError("--roi", "needs XMIN YMIN ZMIN XMAX YMAX ZMAX with each min < max");
  return {lo / um, hi / um};
}

Command AddEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score a reconstruction against a simulated dataset's truth (SPEC §10)");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct or baseline")
      ->required();
  cmd->add_option("--truth", args->truth, "The simulated dataset (with truth/)")->required();
  cmd->add_option("--mesh", args->options.mesh, "Mesh file inside RESULT")->capture_default_str();
  cmd->add_option("--samples", args->options.surface.samples, "Area-uniform samples per surface")
      ->capture_default_str();
  cmd->add_option("--fscore-threshold", args->options.surface.fscore_threshold,
                  "F-score distance, µm")
      ->capture_default_str();
  cmd->add_flag("--align", args->options.align,
                "Register the result rigidly to the truth first (a result made in its own frame, "
                "e.g. from the microscope's files by semfield run)");
  cmd->add_option("--roi", args->roi_um,
                  "Region of interest XMIN YMIN ZMIN XMAX YMAX ZMAX, µm (default: the specimen's "
                  "bounds above the substrate + 10 %)")
      ->expected(6);
  cmd->add_option("-o,--output", args->output, "Metrics JSON (default RESULT/metrics.json)");
  return {cmd, [args] { return RunEval(*args); }};
}

}  // namespace semfield::cli
