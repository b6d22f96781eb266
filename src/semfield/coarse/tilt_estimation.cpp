#include "semfield/coarse/tilt_estimation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "semfield/core/error.h"
#include "semfield/core/statistics.h"

namespace semfield {
namespace {

constexpr double kDeg = 180 / std::numbers::pi;
// What a window's tracks need: their misfit to one term of the factorisation (the parallax of
// their relief) this many times their misfit to two (the noise).
constexpr double kMinRelief = 4;

// A track's image y in view k: v = cos φ_k·Y + sin φ_k·Z + c_k.
struct ImageRow {
  explicit ImageRow(double observed) : observed(observed) {}
  template <typename T>
  bool operator()(const T* angle, const T* offset, const T* point, T* residual) const {
    residual[0] = cos(angle[0]) * point[0] + sin(angle[0]) * point[1] + offset[0] - T(observed);
    return true;
  }
  double observed;
};

// Per track, its image y by view (NaN where unseen).
using Rows = std::vector<std::vector<double>>;

// The steps between the consecutive views first..first+count−1, their sum 1, from the tracks
// seen in all of them. To first order in the angles the rows of the measurement matrix's
// rank-2 factorisation lie on a line, at positions that are an affine image of the views'
// angles: the ratios of the steps are fixed, even where the angles themselves are not (the
// bas-relief ambiguity, broken only to second order). Ascending; empty when too few tracks, or
// (`flat` set) their relief is lost in the noise.
std::vector<double> WindowSteps(const Rows& rows, int first, int count, int min_tracks,
                                bool& flat) {
  std::vector<int> seen;
  for (std::size_t t = 0; t < rows.size(); ++t) {
    bool all = true;
    for (int k = first; k < first + count && all; ++k) all = std::isfinite(rows[t][k]);
    if (all) seen.push_back(static_cast<int>(t));
  }
  // Each track's misfit to the factorisation's first `rank` terms: its largest residual.
  const auto misfits = [&](const Eigen::MatrixXd& V, const Eigen::JacobiSVD<Eigen::MatrixXd>& svd,
                           int rank) {
    const Eigen::MatrixXd misfit = V - svd.matrixU().leftCols(rank) *
                                           svd.singularValues().head(rank).asDiagonal() *
                                           svd.matrixV().leftCols(rank).transpose();
    std::vector<double> errors(static_cast<std::size_t>(V.cols()));
    for (Eigen::Index i = 0; i < V.cols(); ++i) errors[i] = misfit.col(i).cwiseAbs().maxCoeff();
    return errors;
  };
  // Tracks that do not fit the rank-2 structure (a wrong match in one view) are dropped and
  // the factorisation repeated.
  Eigen::MatrixXd A;
  for (int round = 0;; ++round) {
    if (static_cast<int>(seen.size()) < min_tracks) return {};
    Eigen::MatrixXd V(count, seen.size());
    for (int k = 0; k < count; ++k)
      for (std::size_t i = 0; i < seen.size(); ++i) V(k, i) = rows[seen[i]][first + k];
    V.colwise() -= V.rowwise().mean();  // the offsets c_k
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(V, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const std::vector<double> errors = misfits(V, svd, 2);
    std::vector<int> kept;
    const double limit = std::max(3 * Median(errors), 0.5);
    for (std::size_t i = 0; i < seen.size(); ++i)
      if (errors[i] <= limit) kept.push_back(seen[i]);
    if (kept.size() < seen.size() && round < 4) {
      seen = std::move(kept);
      continue;
    }
    // No relief beyond the noise (a flat specimen: its images differ by the foreshortening
    // cos θ alone, a second-order effect): the parallax a second term explains is lost in
    // what it leaves.
    if (Median(misfits(V, svd, 1)) < kMinRelief * std::max(Median(errors), 0.05)) {
      flat = true;
      return {};
    }
    A = svd.matrixU().leftCols(2) * svd.singularValues().head(2).asDiagonal();
    break;
  }
  A.rowwise() -= A.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> line(A, Eigen::ComputeThinV);
  const Eigen::VectorXd position = A * line.matrixV().col(0);
  std::vector<double> steps(count - 1);
  double sum = 0;
  for (int k = 0; k + 1 < count; ++k) sum += steps[k] = position(k + 1) - position(k);
  if (!(std::abs(sum) > 0)) return {};
  for (double& step : steps) step /= sum;
  return steps;
}

// Points and offsets for these angles, robustly: iteratively reweighted least squares (Huber
// weights for a start, then Cauchy ones: a wrong match along the tilt's direction passes the
// epipolar test, a repetitive texture makes many, and they are far off), each pass the exact
// joint solve (the points eliminated, the offsets' system solved; a small ridge holds its
// gauge, the scene's shift). Returns the Cauchy cost of the rows; `fixed` says which tracks the
// views fix (two views of different angles).
double FitStructure(const Rows& rows, const std::vector<double>& angle, double scale_px, int passes,
                    std::vector<double>& offset, std::vector<std::array<double, 2>>& point,
                    std::vector<char>& fixed) {
  const int n = static_cast<int>(angle.size());
  const std::size_t m = rows.size();
  std::vector<Eigen::Vector2d> direction(n);
  for (int k = 0; k < n; ++k) direction[k] = {std::cos(angle[k]), std::sin(angle[k])};
  std::vector<std::vector<int>> seen(m);  // the views of each track
  for (std::size_t t = 0; t < m; ++t)
    for (int k = 0; k < n; ++k)
      if (std::isfinite(rows[t][k])) seen[t].push_back(k);
  offset.assign(n, 0.0);
  point.assign(m, {0.0, 0.0});
  fixed.assign(m, 0);
  std::vector<std::vector<double>> weight(m);
  for (std::size_t t = 0; t < m; ++t) weight[t].assign(seen[t].size(), 1.0);
  const auto error = [&](std::size_t t, int k) {
    return rows[t][k] - direction[k].x() * point[t][0] - direction[k].y() * point[t][1] - offset[k];
  };
  std::vector<Eigen::Matrix2d> inverse(m);
  for (int pass = 0; pass < passes; ++pass) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
    for (std::size_t t = 0; t < m; ++t) {
      const std::vector<int>& views = seen[t];
      const std::vector<double>& w = weight[t];
      Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
      Eigen::Vector2d b = Eigen::Vector2d::Zero();
      for (std::size_t i = 0; i < views.size(); ++i) {
        A += w[i] * direction[views[i]] * direction[views[i]].transpose();
        b += w[i] * direction[views[i]] * rows[t][views[i]];
      }
      // Whether the views fix the track is a matter of their angles, not of its weights:
      // decided once, so that every candidate range is scored on the same tracks.
      if (pass == 0) fixed[t] = A.determinant() > 1e-12;
      if (!fixed[t]) continue;
      inverse[t] = (A + 1e-12 * Eigen::Matrix2d::Identity()).inverse();
      // S = C − Σ Bᵀ A⁻¹ B, rhs = e − Σ Bᵀ A⁻¹ b, B's column k = w_k d_k.
      const Eigen::Vector2d Ab = inverse[t] * b;
      for (std::size_t i = 0; i < views.size(); ++i) {
        const int k = views[i];
        S(k, k) += w[i];
        rhs(k) += w[i] * (rows[t][k] - direction[k].dot(Ab));
        const Eigen::Vector2d Ak = inverse[t] * direction[k];
        for (std::size_t j = 0; j < views.size(); ++j)
          S(k, views[j]) -= w[i] * w[j] * direction[views[j]].dot(Ak);
      }
    }
    S.diagonal().array() += 1e-9 * std::max(S.trace(), 1.0);
    const Eigen::VectorXd c = S.ldlt().solve(rhs);
    for (int k = 0; k < n; ++k) offset[k] = c(k);
    for (std::size_t t = 0; t < m; ++t) {
      if (!fixed[t]) continue;
      const std::vector<int>& views = seen[t];
      Eigen::Vector2d b = Eigen::Vector2d::Zero();
      for (std::size_t i = 0; i < views.size(); ++i)
        b += weight[t][i] * direction[views[i]] * (rows[t][views[i]] - offset[views[i]]);
      const Eigen::Vector2d p = inverse[t] * b;
      point[t] = {p.x(), p.y()};
      for (std::size_t i = 0; i < views.size(); ++i) {
        const double e = std::abs(error(t, views[i])) / scale_px;
        weight[t][i] = pass < 2 ? (e <= 2 ? 1.0 : 2 / e) : 1 / (1 + e * e);
      }
    }
  }
  double cost = 0;
  for (std::size_t t = 0; t < m; ++t)
    for (const int k : seen[t]) {
      if (!fixed[t]) break;
      const double e = error(t, k) / scale_px;
      cost += 0.5 * scale_px * scale_px * std::log1p(e * e);
    }
  return cost;
}

// A track's image y predicted for view k, less the observed one.
double RowResidual(double angle, double offset, const std::array<double, 2>& point,
                   double observed) {
  return std::cos(angle) * point[0] + std::sin(angle) * point[1] + offset - observed;
}

// The views' angles up to their scale, from 0 to 1: the steps' ratios from the widest window
// with enough tracks at each start, chained by their overlaps (each window's scale from the
// steps it shares with those before it).
std::vector<double> StepShape(const Rows& rows, const Dataset& dataset,
                              const TiltEstimationOptions& options) {
  const int n = static_cast<int>(dataset.views.size());
  std::vector<std::vector<double>> steps(n - 1);
  std::vector<char> flat(n - 1, 0);  // a window over the step was found without relief
  const auto step = [&](int k) { return steps[k].empty() ? 0.0 : Median(steps[k]); };
  bool started = false;  // some step is known
  for (int first = 0; first + 3 <= n; ++first)
    for (int count = std::min(options.window, n - first); count >= 3; --count) {
      bool no_relief = false;
      const std::vector<double> window =
          WindowSteps(rows, first, count, options.min_window_tracks, no_relief);
      for (int k = 0; k + 1 < count && no_relief; ++k) flat[first + k] = 1;
      if (window.empty()) continue;
      double known = 0, same = 0;
      for (int k = 0; k + 1 < count; ++k)
        if (!steps[first + k].empty()) {
          known += step(first + k);
          same += window[k];
        }
      if (started && !(std::abs(same) > 0)) break;  // not linked to the steps so far
      const double scale = started ? known / same : 1.0;
      for (int k = 0; k + 1 < count; ++k) steps[first + k].push_back(scale * window[k]);
      started = true;
      break;
    }
  std::vector<double> shape(n, 0.0);
  for (int k = 0; k + 1 < n; ++k) {
    if (steps[k].empty())
      throw InputError(fmt::format(
          "cannot estimate the tilt between views {} and {}: {} (and check the files' order: a "
          "series in file-name order is assumed)",
          dataset.views[k].index, dataset.views[k + 1].index,
          flat[k]
              ? "the tracks of the views around them show no relief beyond their noise (a flat "
                "specimen's images differ by foreshortening alone); give the tilts"
              : fmt::format("no 3 views around them share {} tracks", options.min_window_tracks)));
    shape[k + 1] = shape[k] + step(k);
  }
  if (!(shape.back() > 0))
    throw InputError("the tracks fit no tilt series: are the views in file-name order?");
  for (double& s : shape) s /= shape.back();
  return shape;
}

// The angles (radians, from 0) of the range whose structure fits the tracks best: the scale,
// the one thing only the second order fixes, searched over 0.5°…150° (a geometric grid, then
// golden section).
std::vector<double> SearchRange(const Rows& rows, const std::vector<double>& shape,
                                double loss_px) {
  const int n = static_cast<int>(shape.size());
  std::vector<double> angle(n), offset;
  std::vector<std::array<double, 2>> point;
  std::vector<char> fixed;
  const auto cost = [&](double range_deg) {
    for (int k = 0; k < n; ++k) angle[k] = shape[k] * range_deg / kDeg;
    return FitStructure(rows, angle, loss_px, 8, offset, point, fixed);
  };
  constexpr int kGrid = 48;
  std::vector<double> grid(kGrid), costs(kGrid);
  for (int i = 0; i < kGrid; ++i) {
    grid[i] = 0.5 * std::pow(300.0, i / (kGrid - 1.0));
    costs[i] = cost(grid[i]);
  }
  const int best = static_cast<int>(std::min_element(costs.begin(), costs.end()) - costs.begin());
  if (best == 0 || best == kGrid - 1)
    throw InputError(fmt::format(
        "the tracks fit best a tilt range at the end of those searched ({}°; 0.5°…150°): no tilt "
        "series explains them (a flat or repetitive specimen?); give the tilts",
        grid[best]));
  double lo = grid[best - 1], hi = grid[best + 1];
  const double golden = (std::sqrt(5.0) - 1) / 2;
  double a = hi - golden * (hi - lo), b = lo + golden * (hi - lo);
  double fa = cost(a), fb = cost(b);
  for (int it = 0; it < 30; ++it) {
    if (fa < fb) {
      hi = b;
      b = a;
      fb = fa;
      a = hi - golden * (hi - lo);
      fa = cost(a);
    } else {
      lo = a;
      a = b;
      fa = fb;
      b = lo + golden * (hi - lo);
      fb = cost(b);
    }
  }
  for (int k = 0; k < n; ++k) angle[k] = shape[k] * 0.5 * (lo + hi) / kDeg;
  return angle;
}

// The bundle adjustment of angles, offsets and points over the `used` observations (Ceres,
// Cauchy loss), twice: observations off by more than outlier_px after the first are dropped.
void AdjustSeries(const Rows& rows, const TiltEstimationOptions& options,
                  std::vector<double>& angle, std::vector<double>& offset,
                  std::vector<std::array<double, 2>>& point, std::vector<std::vector<char>>& used,
                  TiltEstimate& out) {
  const int n = static_cast<int>(angle.size());
  const int reference = n / 2;
  for (int round = 0; round < 2; ++round) {
    ceres::Problem problem;
    std::vector<char> in_problem(n, 0);
    for (std::size_t t = 0; t < rows.size(); ++t)
      for (int k = 0; k < n; ++k) {
        if (!used[t][k]) continue;
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<ImageRow, 1, 1, 1, 2>(new ImageRow(rows[t][k])),
            new ceres::CauchyLoss(options.loss_px), &angle[k], &offset[k], point[t].data());
        in_problem[k] = 1;
      }
    // The gauge: the scene's rotation about the tilt axis (one angle held) and its shift in
    // (Y, Z) (two offsets held, of views at different angles).
    if (in_problem[reference]) problem.SetParameterBlockConstant(&angle[reference]);
    for (const int k : {0, n - 1})
      if (in_problem[k]) problem.SetParameterBlockConstant(&offset[k]);
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::SPARSE_SCHUR;
    solver.max_num_iterations = options.max_iterations;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    if (round == 1) break;
    for (std::size_t t = 0; t < rows.size(); ++t)
      for (int k = 0; k < n; ++k)
        if (used[t][k] &&
            std::abs(RowResidual(angle[k], offset[k], point[t], rows[t][k])) > options.outlier_px) {
          used[t][k] = 0;
          ++out.outliers;
        }
    // A track left with one observation fixes nothing.
    for (std::size_t t = 0; t < rows.size(); ++t)
      if (std::count(used[t].begin(), used[t].end(), 1) < 2) {
        out.outliers += static_cast<int>(std::count(used[t].begin(), used[t].end(), 1));
        std::fill(used[t].begin(), used[t].end(), 0);
      }
  }
}

// The residuals of the adjusted series into `out`: image y against the model; image x
// against each track's mean x after the views' drifts (alternating medians).
void MeasureResiduals(const Rows& rows, const Rows& columns, const std::vector<double>& angle,
                      const std::vector<double>& offset,
                      const std::vector<std::array<double, 2>>& point,
                      const std::vector<std::vector<char>>& used, TiltEstimate& out) {
  const int n = static_cast<int>(angle.size());
  std::vector<double> drift(n, 0.0), mean_x(rows.size(), 0.0);
  for (int pass = 0; pass < 5; ++pass) {
    for (std::size_t t = 0; t < rows.size(); ++t) {
      double sum = 0;
      int count = 0;
      for (int k = 0; k < n; ++k)
        if (used[t][k]) {
          sum += columns[t][k] - drift[k];
          ++count;
        }
      mean_x[t] = count ? sum / count : 0;
    }
    std::vector<std::vector<double>> shift(n);
    for (std::size_t t = 0; t < rows.size(); ++t)
      for (int k = 0; k < n; ++k)
        if (used[t][k]) shift[k].push_back(columns[t][k] - mean_x[t]);
    for (int k = 0; k < n; ++k)
      if (!shift[k].empty()) drift[k] = Median(shift[k]);
  }
  std::vector<double> row_errors, column_errors;
  for (std::size_t t = 0; t < rows.size(); ++t) {
    bool any = false;
    for (int k = 0; k < n; ++k) {
      if (!used[t][k]) continue;
      any = true;
      ++out.observations;
      row_errors.push_back(RowResidual(angle[k], offset[k], point[t], rows[t][k]));
      // Robust: a wrong match the image-y test let through is far off in x alone.
      column_errors.push_back(std::abs(columns[t][k] - drift[k] - mean_x[t]));
    }
    out.tracks += any;
  }
  out.rms_px = Rms(row_errors);
  out.axis_spread_px = 1.4826 * Median(column_errors);
}

}  // namespace

void TiltEstimationOptions::Check(std::string_view prefix) const {
  features.Check(std::string(prefix) + "features.");
  const auto name = [&](const char* field) { return std::string(prefix) + field; };
  if (neighbours < 1) ThrowSettingError(name("neighbours"), "must be at least 1");
  if (window < 3)
    ThrowSettingError(name("window"), "must be at least 3 (two views do not fix their angle)");
  if (min_window_tracks < 3) ThrowSettingError(name("min_window_tracks"), "must be at least 3");
  if (!(loss_px > 0)) ThrowSettingError(name("loss_px"), "must be positive");
  if (!(outlier_px > 0)) ThrowSettingError(name("outlier_px"), "must be positive");
  if (max_iterations < 1) ThrowSettingError(name("max_iterations"), "must be at least 1");
}

TiltEstimate EstimateTilts(const Dataset& dataset, const TiltEstimationOptions& options) {
  options.Check("tilt_estimation.");
  const int n = static_cast<int>(dataset.views.size());
  if (n < 3)
    throw InputError(fmt::format(
        "estimating tilts needs three views or more, not {}: two orthographic views do not fix "
        "the angle between them (it trades against the relief's depth)",
        n));
  for (const View& view : dataset.views) {
    if (view.camera.projection() != Projection::kOrthographic)
      throw InputError(
          fmt::format("view {}: estimating tilts needs orthographic views", view.index));
    if (!view.HasImages())
      throw InputError(fmt::format("view {} has no image to estimate its tilt from", view.index));
  }
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b <= std::min(n - 1, a + options.neighbours); ++b) pairs.emplace_back(a, b);
  const FeatureTracks matched = MatchTracks(dataset, options.features, pairs);
  // A track seen twice fits any angles exactly (two rows, two unknowns besides the offsets):
  // only tracks of three views or more say anything of the tilts.
  const double unseen = std::numeric_limits<double>::quiet_NaN();
  Rows rows, columns;
  for (const Track& track : matched.tracks) {
    if (track.observations.size() < 3) continue;
    rows.emplace_back(n, unseen);
    columns.emplace_back(n, unseen);
    for (const Observation& o : track.observations) {
      rows.back()[o.view] = o.pixel.y();
      columns.back()[o.view] = o.pixel.x();
    }
  }

  const std::vector<double> shape = StepShape(rows, dataset, options);
  std::vector<double> angle = SearchRange(rows, shape, options.loss_px), offset;
  std::vector<std::array<double, 2>> point;
  std::vector<char> fixed;
  FitStructure(rows, angle, options.loss_px, 30, offset, point, fixed);

  TiltEstimate out;
  std::vector<std::vector<char>> used(rows.size());
  for (std::size_t t = 0; t < rows.size(); ++t) {
    used[t].assign(n, 0);
    if (!fixed[t]) continue;
    for (int k = 0; k < n; ++k) used[t][k] = std::isfinite(rows[t][k]);
  }
  AdjustSeries(rows, options, angle, offset, point, used, out);

  for (int k = 0; k < n; ++k) {
    int observations = 0;
    for (std::size_t t = 0; t < rows.size(); ++t) observations += used[t][k];
    if (observations < options.min_window_tracks)
      throw InputError(fmt::format(
          "view {}: {} of its tracks fit the tilt series (of {} needed): give the tilts",
          dataset.views[k].index, observations, options.min_window_tracks));
  }

  // The adjustment must keep the series the windows saw: ascending, each step within a factor
  // of three of theirs, within 180° in all. A wrong match pattern the robust loss could not
  // outvote (a repetitive, nearly flat specimen) fails this rather than give wrong tilts.
  const double range = angle.back() - angle.front();
  for (int k = 0; k + 1 < n; ++k) {
    const double expected = (shape[k + 1] - shape[k]) * range;
    const double found = angle[k + 1] - angle[k];
    if (!(range > 0 && range < std::numbers::pi && found > expected / 3 && found < 3 * expected))
      throw InputError(fmt::format(
          "the tracks fit no consistent tilt series: between views {} and {} the adjustment "
          "finds {:.2f}°, the factorisation {:.2f}° (a repetitive or flat specimen?); give the "
          "tilts",
          dataset.views[k].index, dataset.views[k + 1].index, found * kDeg, expected * kDeg));
  }
  MeasureResiduals(rows, columns, angle, offset, point, used, out);

  // The gauge of the estimate: mean zero (the check above made it ascending).
  const double mean = std::accumulate(angle.begin(), angle.end(), 0.0) / n;
  for (int k = 0; k < n; ++k) out.tilts_deg.push_back((angle[k] - mean) * kDeg);
  return out;
}

}  // namespace semfield
