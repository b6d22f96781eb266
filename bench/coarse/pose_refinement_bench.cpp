// pose_refinement_bench DATASET [SEED [SIGMA_TILT_DEG [SIGMA_ROTATION_DEG]]]: the dataset's cameras
// (the truth) perturbed as a stage errs — up to ±1° of tilt, ±0.5° of rotation about the other
// axes, ±20 px of drift, all views but the reference — then SIFT tracks and bundle adjustment (what
// `semfield coarse` does first); prints how far the refined cameras are from the truth: rotation in
// degrees, drift in pixels once the gauge (a shift along the reference's axis) is taken out.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "semfield/coarse/bundle_adjustment.h"
#include "semfield/coarse/features.h"
#include "semfield/io/dataset.h"

using namespace semfield;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: pose_refinement_bench DATASET [SEED [SIGMA_TILT [SIGMA_ROTATION]]]\n");
    return 2;
  }
  const Dataset truth = ReadDataset(argv[1]);
  Dataset dataset = truth;
  std::mt19937 random(argc > 2 ? std::stoi(argv[2]) : 1);
  std::uniform_real_distribution<double> u(-1, 1);
  const double rad = std::numbers::pi / 180;
  // The reference RefinePoses will hold: the view nearest the mean axis.
  Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
  for (const View& v : truth.views) mean_axis += v.camera.ViewDirection();
  int reference = 0;
  for (int v = 0; v < static_cast<int>(truth.views.size()); ++v)
    if (truth.views[v].camera.ViewDirection().dot(mean_axis) >
        truth.views[reference].camera.ViewDirection().dot(mean_axis))
      reference = v;
  const double scale =
      std::getenv("SEMFIELD_BENCH_SCALE") ? std::stod(std::getenv("SEMFIELD_BENCH_SCALE")) : 1.0;
  for (int v = 0; v < static_cast<int>(dataset.views.size()); ++v) {
    if (v == reference) continue;
    Camera& c = dataset.views[v].camera;
    const double tilt = 1.0 * u(random), other = 0.5 * u(random), in_plane = 0.5 * u(random);
    const double out_of_plane = std::getenv("SEMFIELD_BENCH_IN_PLANE_ONLY") ? 0.0 : 1.0;
    c = CorrectedCamera(
        c, scale * Eigen::Vector3d(out_of_plane * tilt, out_of_plane * other, in_plane) * rad,
        scale * 20 * PixelFootprint(c) * Eigen::Vector2d(u(random), u(random)));
  }
  const auto start = std::chrono::steady_clock::now();
  FeatureOptions feature_options;
  if (const char* angle = std::getenv("SEMFIELD_BENCH_PAIR_ANGLE"))
    feature_options.max_pair_angle_deg = std::stod(angle);
  FeatureTracks features = MatchFeatureTracks(dataset, feature_options);
  const double seconds_features =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  PoseRefinementOptions options;
  options.out_of_plane = std::getenv("SEMFIELD_BENCH_OUT_OF_PLANE") != nullptr;
  if (argc > 3) options.sigma_tilt_deg = std::stod(argv[3]);
  if (argc > 4) options.sigma_rotation_deg = std::stod(argv[4]);
  const PoseRefinement result = RefinePoses(dataset, features.tracks, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Eigen::Vector3d a = truth.views[reference].camera.ViewDirection();
  double num = 0, den = 0;
  for (std::size_t v = 0; v < truth.views.size(); ++v) {
    const Eigen::Vector2d e = (dataset.views[v].camera.t() - truth.views[v].camera.t()).head<2>();
    const Eigen::Vector2d d = (truth.views[v].camera.R() * a).head<2>();
    num -= e.dot(d);
    den += d.squaredNorm();
  }
  const double s = den > 0 ? num / den : 0;
  std::vector<double> rotation, drift;
  for (std::size_t v = 0; v < truth.views.size(); ++v) {
    const Camera& est = dataset.views[v].camera;
    const Camera& t = truth.views[v].camera;
    rotation.push_back(Eigen::AngleAxisd(est.R() * t.R().transpose()).angle() / rad);
    if (std::getenv("SEMFIELD_BENCH_VERBOSE")) {
      const Eigen::AngleAxisd w(t.R().transpose() * est.R());  // world frame
      const Eigen::Vector3d r = w.axis() * w.angle() / rad;
      std::printf("view %2zu tilt axis %5.1f %5.1f %5.1f  world error %+.3f %+.3f %+.3f deg\n",
                  v + 1, t.ViewDirection().x(), t.ViewDirection().y(), t.ViewDirection().z(), r.x(),
                  r.y(), r.z());
    }
    drift.push_back(((est.t() - t.t()).head<2>() + s * (t.R() * a).head<2>()).norm() /
                    PixelFootprint(t));
  }
  auto median = [](std::vector<double> x) {
    std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
    return x[x.size() / 2];
  };
  std::printf(
      "%zu views, %zu tracks, %d observations (%d outliers); reprojection %.3f -> %.3f px\n"
      "rotation error: median %.4f deg, max %.4f deg; drift error: median %.3f px, max %.3f px\n"
      "%.1f s (features %.1f s, bundle adjustment %.1f s)\n",
      truth.views.size(), features.tracks.size(), result.observations, result.outliers,
      result.rms_before_px, result.rms_after_px, median(rotation),
      *std::max_element(rotation.begin(), rotation.end()), median(drift),
      *std::max_element(drift.begin(), drift.end()), seconds, seconds_features,
      seconds - seconds_features);
  return 0;
}
