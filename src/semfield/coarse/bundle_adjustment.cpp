#include "semfield/coarse/bundle_adjustment.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <omp.h>
#include <Eigen/Geometry>

#include "semfield/core/error.h"
#include "semfield/core/statistics.h"

namespace semfield {
namespace {

constexpr double kRad = std::numbers::pi / 180;

// Reprojection of a point through a corrected camera: x_c = exp(ω)·R₀·X + t₀ + (δ, 0).
struct Reprojection {
  Reprojection(const Camera& camera, const Eigen::Vector2d& observed)
      : R0(camera.R()),
        t0(camera.t()),
        K(camera.K()),
        observed(observed),
        pinhole(camera.projection() == Projection::kPinhole) {}

  template <typename T>
  bool operator()(const T* rotation, const T* drift, const T* point, T* residual) const {
    T r0x[3];
    for (int i = 0; i < 3; ++i)
      r0x[i] = T(R0(i, 0)) * point[0] + T(R0(i, 1)) * point[1] + T(R0(i, 2)) * point[2];
    T x[3];
    ceres::AngleAxisRotatePoint(rotation, r0x, x);
    x[0] += T(t0.x()) + drift[0];
    x[1] += T(t0.y()) + drift[1];
    x[2] += T(t0.z());
    if (pinhole) {
      x[0] /= x[2];
      x[1] /= x[2];
    }
    residual[0] = T(K(0, 0)) * x[0] + T(K(0, 1)) * x[1] + T(K(0, 2)) - T(observed.x());
    residual[1] = T(K(1, 1)) * x[1] + T(K(1, 2)) - T(observed.y());
    return true;
  }

  Eigen::Matrix3d R0;
  Eigen::Vector3d t0;
  Eigen::Matrix3d K;
  Eigen::Vector2d observed;
  bool pinhole;
};

// ω/σ per axis: the stage's prior on the correction.
struct RotationPrior {
  Eigen::Vector3d inverse_sigma;
  template <typename T>
  bool operator()(const T* rotation, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = rotation[i] * T(inverse_sigma[i]);
    return true;
  }
};

struct DriftPrior {
  double inverse_sigma;
  template <typename T>
  bool operator()(const T* drift, T* residual) const {
    residual[0] = drift[0] * T(inverse_sigma);
    residual[1] = drift[1] * T(inverse_sigma);
    return true;
  }
};

// The reprojection errors of the used observations in `view` (every view for −1), pixels.
std::vector<double> ReprojectionErrors(const Dataset& dataset, const std::vector<Track>& tracks,
                                       int view, const std::vector<std::vector<char>>& used) {
  std::vector<double> errors;
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (std::size_t o = 0; o < tracks[t].observations.size(); ++o) {
      const Observation& obs = tracks[t].observations[o];
      if ((view >= 0 && obs.view != view) || !used[t][o]) continue;
      errors.push_back(
          (dataset.views[obs.view].camera.Project(tracks[t].point).head<2>() - obs.pixel).norm());
    }
  return errors;
}

std::vector<int> UsedPerView(int view_count, const std::vector<Track>& tracks,
                             const std::vector<std::vector<char>>& used) {
  std::vector<int> count(view_count, 0);
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (std::size_t o = 0; o < tracks[t].observations.size(); ++o)
      count[tracks[t].observations[o].view] += used[t][o];
  return count;
}

// Which views the used observations link to `reference`, two views being linked when they
// share at least `min_shared` tracks.
std::vector<char> LinkedTo(int reference, int view_count, const std::vector<Track>& tracks,
                           const std::vector<std::vector<char>>& used, int min_shared) {
  std::vector<std::vector<int>> shared(view_count, std::vector<int>(view_count, 0));
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    std::vector<int> views;
    for (std::size_t o = 0; o < tracks[t].observations.size(); ++o)
      if (used[t][o]) views.push_back(tracks[t].observations[o].view);
    for (std::size_t i = 0; i < views.size(); ++i)
      for (std::size_t j = 0; j < views.size(); ++j)
        if (views[i] != views[j]) ++shared[views[i]][views[j]];
  }
  std::vector<char> linked(view_count, 0);
  std::vector<int> queue = {reference};
  linked[reference] = 1;
  while (!queue.empty()) {
    const int v = queue.back();
    queue.pop_back();
    for (int w = 0; w < view_count; ++w)
      if (!linked[w] && shared[v][w] >= min_shared) {
        linked[w] = 1;
        queue.push_back(w);
      }
  }
  return linked;
}

}  // namespace

void PoseRefinementOptions::Check(std::string_view prefix) const {
  const std::string p(prefix);
  if (!(sigma_tilt_deg > 0)) ThrowSettingError(p + "sigma_tilt_deg", "must be > 0");
  if (!(sigma_rotation_deg > 0)) ThrowSettingError(p + "sigma_rotation_deg", "must be > 0");
  if (!(huber_px > 0)) ThrowSettingError(p + "huber_px", "must be > 0");
  if (!(outlier_px > 0)) ThrowSettingError(p + "outlier_px", "must be > 0");
  if (max_iterations < 1) ThrowSettingError(p + "max_iterations", "must be >= 1");
  if (min_view_observations < 1) ThrowSettingError(p + "min_view_observations", "must be >= 1");
  if (min_shared_tracks < 1) ThrowSettingError(p + "min_shared_tracks", "must be >= 1");
  if (!(drift_sigma_px > 0)) ThrowSettingError(p + "drift_sigma_px", "must be > 0");
  if (!(settled_px >= 0)) ThrowSettingError(p + "settled_px", "must be >= 0");
}

double PixelFootprint(const Camera& camera) {
  return (camera.projection() == Projection::kPinhole ? std::abs(camera.t().z()) : 1.0) /
         camera.K()(0, 0);
}

Camera CorrectedCamera(const Camera& nominal, const Eigen::Vector3d& rotation,
                       const Eigen::Vector2d& drift) {
  const double angle = rotation.norm();
  const Eigen::Matrix3d Q = angle > 0
                                ? Eigen::AngleAxisd(angle, rotation / angle).toRotationMatrix()
                                : Eigen::Matrix3d::Identity();
  return Camera(nominal.projection(), nominal.K(), Q * nominal.R(),
                nominal.t() + Eigen::Vector3d(drift.x(), drift.y(), 0), nominal.width(),
                nominal.height());
}

PoseRefinement RefinePoses(Dataset& dataset, std::vector<Track>& tracks,
                           const PoseRefinementOptions& options) {
  options.Check("poses.");
  const int n = static_cast<int>(dataset.views.size());
  PoseRefinement out;
  out.views.resize(n);
  std::vector<int> per_view(n, 0);
  for (const Track& t : tracks)
    for (const Observation& o : t.observations) ++per_view[o.view];
  int with_tracks = 0;
  for (int c : per_view) with_tracks += c > 0;
  if (with_tracks < 2) throw InputError("pose refinement: fewer than two views have tracks");

  // The reference: the view with tracks whose axis is nearest the mean axis.
  Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
  for (const View& v : dataset.views) mean_axis += v.camera.ViewDirection();
  double best = -2;
  for (int v = 0; v < n; ++v) {
    const double c = dataset.views[v].camera.ViewDirection().dot(mean_axis.normalized());
    if (per_view[v] > 0 && c > best) {
      best = c;
      out.reference = v;
    }
  }

  std::vector<Camera> nominal = dataset.Cameras();
  std::vector<std::array<double, 3>> rotation(n, {0, 0, 0});
  std::vector<std::array<double, 2>> drift(n, {0, 0});
  std::vector<std::array<double, 3>> points(tracks.size());
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (int i = 0; i < 3; ++i) points[t][i] = tracks[t].point[i];
  std::vector<std::vector<char>> used(tracks.size());
  for (std::size_t t = 0; t < tracks.size(); ++t)
    used[t].assign(tracks[t].observations.size(), tracks[t].point.allFinite());
  out.rms_before_px = Rms(ReprojectionErrors(dataset, tracks, -1, used));
  std::vector<double> median_before(n);
  for (int v = 0; v < n; ++v) {
    const std::vector<double> errors = ReprojectionErrors(dataset, tracks, v, used);
    out.views[v].rms_before_px = Rms(errors);
    median_before[v] = Median(errors);
    out.views[v].median_before_px = median_before[v];
  }

  for (int round = 0; round < 2; ++round) {
    ceres::Problem problem;
    for (std::size_t t = 0; t < tracks.size(); ++t) {
      int observations = 0;
      for (std::size_t o = 0; o < tracks[t].observations.size(); ++o) observations += used[t][o];
      if (observations < 2) continue;
      for (std::size_t o = 0; o < tracks[t].observations.size(); ++o) {
        if (!used[t][o]) continue;
        const Observation& obs = tracks[t].observations[o];
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Reprojection, 2, 3, 2, 3>(
                                     new Reprojection(nominal[obs.view], obs.pixel)),
                                 new ceres::HuberLoss(options.huber_px), rotation[obs.view].data(),
                                 drift[obs.view].data(), points[t].data());
      }
    }
    const std::vector<int> support = UsedPerView(n, tracks, used);
    const std::vector<char> linked =
        LinkedTo(out.reference, n, tracks, used, options.min_shared_tracks);
    for (int v = 0; v < n; ++v) {
      ViewCorrection& view = out.views[v];
      view.linked = linked[v];
      if (!problem.HasParameterBlock(rotation[v].data())) {
        view.source = PoseSource::kNoTracks;
        continue;
      }
      view.source = v == out.reference                           ? PoseSource::kReference
                    : !linked[v]                                 ? PoseSource::kNotLinked
                    : support[v] < options.min_view_observations ? PoseSource::kFewObservations
                    : median_before[v] < options.settled_px      ? PoseSource::kSettled
                                                                 : PoseSource::kRefined;
      if (!view.refined()) {
        rotation[v] = {0, 0, 0};
        drift[v] = {0, 0};
        problem.SetParameterBlockConstant(rotation[v].data());
        problem.SetParameterBlockConstant(drift[v].data());
        continue;
      }
      if (!options.out_of_plane)
        problem.SetManifold(rotation[v].data(), new ceres::SubsetManifold(3, {0, 1}));
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RotationPrior, 3, 3>(new RotationPrior{Eigen::Vector3d(
              1 / (options.sigma_tilt_deg * kRad), 1 / (options.sigma_rotation_deg * kRad),
              1 / (options.sigma_rotation_deg * kRad))}),
          nullptr, rotation[v].data());
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DriftPrior, 2, 2>(new DriftPrior{
                                   1 / (options.drift_sigma_px * PixelFootprint(nominal[v]))}),
                               nullptr, drift[v].data());
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_SCHUR;
    solver.max_num_iterations = options.max_iterations;
    solver.num_threads = omp_get_max_threads();
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    for (int v = 0; v < n; ++v)
      dataset.views[v].camera = CorrectedCamera(
          nominal[v], Eigen::Vector3d(rotation[v][0], rotation[v][1], rotation[v][2]),
          Eigen::Vector2d(drift[v][0], drift[v][1]));
    for (std::size_t t = 0; t < tracks.size(); ++t)
      tracks[t].point = Eigen::Vector3d(points[t][0], points[t][1], points[t][2]);
    if (round == 1) break;
    // Drop the observations the first solve leaves far off, then solve again.
    for (std::size_t t = 0; t < tracks.size(); ++t)
      for (std::size_t o = 0; o < tracks[t].observations.size(); ++o) {
        const Observation& obs = tracks[t].observations[o];
        if (used[t][o] &&
            (dataset.views[obs.view].camera.Project(tracks[t].point).head<2>() - obs.pixel).norm() >
                options.outlier_px) {
          used[t][o] = 0;
          ++out.outliers;
        }
      }
  }
  const std::vector<int> observations = UsedPerView(n, tracks, used);
  for (int count : observations) out.observations += count;
  out.rms_after_px = Rms(ReprojectionErrors(dataset, tracks, -1, used));
  for (int v = 0; v < n; ++v) {
    ViewCorrection& c = out.views[v];
    c.rotation = Eigen::Vector3d(rotation[v][0], rotation[v][1], rotation[v][2]);
    c.drift = Eigen::Vector2d(drift[v][0], drift[v][1]);
    c.rms_after_px = Rms(ReprojectionErrors(dataset, tracks, v, used));
    c.observations = observations[v];
  }
  return out;
}

}  // namespace semfield
