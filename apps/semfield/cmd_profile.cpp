// `semfield profile RESULT --from X0 Y0 --to X1 Y1`: the height profile along a line across
// a reconstruction (µm), the steps along it with their heights, as CSV and a PNG plot; with
// --truth, the simulated truth's profile along the same line beside it.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/manifest.h"
#include "semfield/io/mesh_io.h"
#include "semfield/measure/height_profile.h"
#include "semfield/plot/line_chart.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;

struct ProfileArgs {
  std::string result, mesh = "mesh_um.ply", truth, name = "profile";
  std::vector<double> from, to;  // x y, µm
  int samples = 0;               // 0: one every smoothing / 20
  StepOptions steps;
};

TriangleMesh TruthMeshUm(const fs::path& dataset) {
  const std::optional<fs::path> manifest_path = FindManifest(dataset);
  if (!manifest_path) ThrowFileError(dataset, "has no scene.yaml (not a dataset)");
  const Manifest manifest = ReadManifest(*manifest_path);
  if (!manifest.truth)
    ThrowFileError(*manifest_path, "names no truth folder (not a simulated dataset)");
  TriangleMesh mesh = ReadMesh(dataset / *manifest.truth / "mesh.ply");
  for (Eigen::Vector3d& v : mesh.vertices) v *= manifest.um_per_unit.value_or(1.0);
  return mesh;
}

std::string StepsCsv(const std::vector<Step>& steps, const std::string& source) {
  std::string csv;
  for (const Step& s : steps)
    csv += fmt::format("{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", source, s.s, s.from, s.to,
                       s.level_height, s.height_across);
  return csv;
}

void LogSteps(const std::vector<Step>& steps, const std::string& what) {
  spdlog::info("{}: {} step{}", what, steps.size(), steps.size() == 1 ? "" : "s");
  for (const Step& s : steps)
    spdlog::info("  at {:8.3f} µm: {:+.4f} µm tread to tread, {:+.4f} µm across the treads", s.s,
                 s.level_height, s.height_across);
}

int RunProfile(const ProfileArgs& args) {
  if (args.name.empty() || fs::path(args.name).filename() != args.name)
    ThrowSettingError("--name", "'" + args.name + "' must be a plain file name");
  const fs::path result = args.result;
  const fs::path mesh_path = result / args.mesh;
  if (!fs::exists(mesh_path)) {
    ThrowFileError(mesh_path,
                   "not found (mesh_um.ply is written when the dataset gives um_per_unit; "
                   "name a mesh in µm with --mesh)");
  }
  const Eigen::Vector2d from(args.from[0], args.from[1]), to(args.to[0], args.to[1]);
  const double length = (to - from).norm();
  const int samples =
      args.samples > 0 ? args.samples
                       : static_cast<int>(std::clamp(
                             std::ceil(length / (args.steps.smoothing / 20)) + 1, 101.0, 200001.0));
  const HeightProfile profile =
      SampleHeightProfile(ReadMesh(mesh_path), from, to, samples, mesh_path.string());
  if (std::none_of(profile.z.begin(), profile.z.end(), [](double z) { return std::isfinite(z); }))
    ThrowSettingError("--from/--to", fmt::format("the line ({}, {}) → ({}, {}) µm misses the mesh",
                                                 from.x(), from.y(), to.x(), to.y()));
  const std::vector<Step> steps = FindSteps(profile, args.steps);
  std::optional<HeightProfile> truth;
  std::vector<Step> truth_steps;
  if (!args.truth.empty()) {
    truth = SampleHeightProfile(TruthMeshUm(args.truth), from, to, samples,
                                (fs::path(args.truth) / "truth").string());
    truth_steps = FindSteps(*truth, args.steps);
  }

  const fs::path folder = result / "profiles";
  std::string csv = truth ? "s_um,x_um,y_um,z_um,truth_z_um\n" : "s_um,x_um,y_um,z_um\n";
  for (std::size_t i = 0; i < profile.s.size(); ++i) {
    const Eigen::Vector2d xy = from + profile.s[i] / length * (to - from);
    csv += fmt::format("{:.6f},{:.6f},{:.6f},{:.6f}", profile.s[i], xy.x(), xy.y(), profile.z[i]);
    csv += truth ? fmt::format(",{:.6f}\n", truth->z[i]) : "\n";
  }
  WriteTextAtomically(folder / (args.name + ".csv"), csv);
  WriteTextAtomically(folder / (args.name + "_steps.csv"),
                      "source,s_um,from_um,to_um,level_height_um,height_across_um\n" +
                          StepsCsv(steps, "reconstruction") + StepsCsv(truth_steps, "truth"));

  LineChart chart;
  chart.title = fmt::format("height profile ({:.2f}, {:.2f}) -> ({:.2f}, {:.2f}) um", from.x(),
                            from.y(), to.x(), to.y());
  chart.x_label = "distance along the line (µm)";
  chart.y_label = "height above the substrate (µm)";
  if (truth) chart.series.push_back({"truth", truth->s, truth->z, {150, 150, 150}, 2});
  chart.series.push_back({"reconstruction", profile.s, profile.z, {31, 119, 180}, 2});
  for (const Step& s : steps)
    chart.marks.push_back({s.s, fmt::format("{:+.3f}", s.level_height), {214, 39, 40}});
  WriteLineChart(folder / (args.name + ".png"), chart);

  LogSteps(steps, "reconstruction");
  if (truth) {
    LogSteps(truth_steps, "truth");
    double sum = 0;
    int both = 0;
    for (std::size_t i = 0; i < profile.z.size(); ++i) {
      if (std::isfinite(profile.z[i]) && std::isfinite(truth->z[i])) {
        sum += (profile.z[i] - truth->z[i]) * (profile.z[i] - truth->z[i]);
        ++both;
      }
    }
    if (both > 0)
      spdlog::info("rms height difference from the truth: {:.4f} µm over {} samples",
                   std::sqrt(sum / both), both);
  }
  spdlog::info("wrote {}", (folder / (args.name + ".{csv,_steps.csv,png}")).string());
  return 0;
}

}  // namespace

Command AddProfileCommand(CLI::App& app) {
  auto args = std::make_shared<ProfileArgs>();
  CLI::App* cmd = app.add_subcommand(
      "profile", "Height profile along a line across a reconstruction, with its steps (µm)");
  cmd->add_option("result", args->result, "Output folder of semfield reconstruct or baseline")
      ->required();
  cmd->add_option("--from", args->from, "Start of the line: X Y in µm")->expected(2)->required();
  cmd->add_option("--to", args->to, "End of the line: X Y in µm")->expected(2)->required();
  cmd->add_option("--mesh", args->mesh, "Mesh in µm inside RESULT")->capture_default_str();
  cmd->add_option("--truth", args->truth, "A simulated dataset: its truth's profile beside it");
  cmd->add_option("--samples", args->samples,
                  "Points along the line (default: one every "
                  "smoothing / 20)")
      ->check(CLI::Range(2, 10000000));
  cmd->add_option("--smoothing", args->steps.smoothing,
                  "Length over which the slope is fitted to find treads, µm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--contrast", args->steps.contrast,
                  "A riser is this many times steeper than the treads beside it")
      ->check(CLI::Range(1.0, 1e9))
      ->capture_default_str();
  cmd->add_option("--min-height", args->steps.min_height, "Smallest step reported, µm")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--name", args->name, "File names: RESULT/profiles/NAME.csv, .png, _steps.csv")
      ->capture_default_str();
  return {cmd, [args] { return RunProfile(*args); }};
}

}  // namespace semfield::cli
