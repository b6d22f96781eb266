// `semfield report RESULT`: the figures and the HTML page of a reconstruction, drawn again
// from its folder (semfield reconstruct writes them at its end).
#include <fmt/format.h>

#include "commands.h"
#include "semfield/report/report.h"

namespace semfield::cli {
namespace {

struct ReportArgs {
  std::string result;
  std::vector<std::string> compare;
  ReportOptions options;
};

int RunReport(ReportArgs& args) {
  for (const std::string& c : args.compare) args.options.compare.emplace_back(c);
  const ReportSummary summary = WriteReport(ResultFolder::Open(args.result), args.options);
  fmt::print("report: {}\n", summary.page.string());
  return 0;
}

}  // namespace

Command AddReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "The figures and the HTML report of a reconstruction (RESULT/report/index.html)");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct")->required();
  cmd->add_option("--view", args->options.views,
                  "Views drawn one by one (default: the one looking most straight down)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--compare", args->compare,
                  "Other results of the dataset (e.g. semfield baseline tsdf's folder) whose "
                  "metrics.json the report shows beside this one's");
  cmd->add_option("--render-width", args->options.render_width, "Width of each rendering, px")
      ->capture_default_str();
  cmd->add_option("--viewer-triangles", args->options.viewer_triangles,
                  "Most triangles of the page's 3D viewer (the mesh is coarsened to fit)")
      ->capture_default_str();
  return {cmd, [args] { return RunReport(*args); }};
}

}  // namespace semfield::cli
