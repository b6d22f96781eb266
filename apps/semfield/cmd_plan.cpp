// `semfield plan`: the stage tilts and camera poses of the 37-view series (SPEC §1).
#include <cstdio>
#include <iostream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "semfield/core/stage.h"

namespace semfield::cli {
namespace {

struct PlanArgs {
  StagePlanOptions stage;
  std::vector<double> centre{0, 0, 0};
  std::string format = "csv";
};

int RunPlan(const PlanArgs& args) {
  StagePlanOptions stage = args.stage;
  stage.rotation_centre = Eigen::Vector3d(args.centre[0], args.centre[1], args.centre[2]);
  const std::vector<StagePose> poses = PlanStagePoses(stage);
  if (args.format == "json") {
    nlohmann::json out = nlohmann::json::array();
    for (const StagePose& p : poses) {
      nlohmann::json R = nlohmann::json::array();
      for (int r = 0; r < 3; ++r) R.push_back({p.R(r, 0), p.R(r, 1), p.R(r, 2)});
      const Eigen::Vector3d beam = p.R.row(2).transpose();
      out.push_back({{"view", p.view},
                     {"axis", ToString(p.axis)},
                     {"tilt_deg", p.tilt_deg},
                     {"R", R},
                     {"t", {p.t.x(), p.t.y(), p.t.z()}},
                     {"beam", {beam.x(), beam.y(), beam.z()}}});
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("view,axis,tilt_deg,r00,r01,r02,r10,r11,r12,r20,r21,r22,t0,t1,t2\n");
  for (const StagePose& p : poses) {
    std::printf("%d,%s,%.6g", p.view, ToString(p.axis).data(), p.tilt_deg);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) std::printf(",%.17g", p.R(r, c));
    std::printf(",%.17g,%.17g,%.17g\n", p.t.x(), p.t.y(), p.t.z());
  }
  return 0;
}

}  // namespace

Command AddPlanCommand(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "Print the stage tilts and camera poses (SPEC §1)");
  cmd->add_option("--tilt-min", args->stage.tilt_min_deg, "Lowest tilt, degrees")
      ->capture_default_str();
  cmd->add_option("--tilt-max", args->stage.tilt_max_deg, "Highest tilt, degrees")
      ->capture_default_str();
  cmd->add_option("--tilt-step", args->stage.tilt_step_deg, "Tilt step, degrees")
      ->capture_default_str();
  cmd->add_option("--centre", args->centre, "Rotation centre x y z (scene units)")->expected(3);
  cmd->add_option("--distance", args->stage.distance,
                  "Camera distance from the rotation centre (scene units)")
      ->capture_default_str();
  cmd->add_option("--format", args->format, "Output format")
      ->check(CLI::IsMember({"csv", "json"}))
      ->capture_default_str();
  return {cmd, [args] { return RunPlan(*args); }};
}

}  // namespace semfield::cli
