#include "semfield/baseline/surface_integration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "semfield/core/error.h"
#include "semfield/core/statistics.h"

namespace semfield {
namespace {

struct Equation {
  int a = 0, b = 0;   // unknowns: h_b − h_a = target
  double target = 0;  // mean slope of the two pixels along the pair
  bool slope = true;  // false: a pair with a kFill pixel (target 0, never re-weighted)
};

// Connected regions of the equations' graph; returns each unknown's region.
std::vector<int> Regions(int unknowns, const std::vector<Equation>& equations, int* count) {
  std::vector<int> parent(unknowns);
  for (int i = 0; i < unknowns; ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const Equation& e : equations) parent[find(e.a)] = find(e.b);
  std::vector<int> region(unknowns, -1), label(unknowns, -1);
  *count = 0;
  for (int i = 0; i < unknowns; ++i) {
    const int root = find(i);
    if (label[root] < 0) label[root] = (*count)++;
    region[i] = label[root];
  }
  return region;
}

}  // namespace

void SlopeIntegrationOptions::Check(std::string_view prefix) const {
  if (robust_iterations < 0 || robust_iterations > 100)
    ThrowSettingError(prefix, "robust_iterations", "must be in [0, 100]");
  if (!std::isfinite(huber_sigmas) || huber_sigmas <= 0)
    ThrowSettingError(prefix, "huber_sigmas", "must be positive");
}

IntegratedHeight IntegrateSlopes(const FloatImage& dh_dcol, const FloatImage& dh_drow,
                                 const ByteImage& kinds, const SlopeIntegrationOptions& options) {
  options.Check("integration.");
  const Eigen::Index H = kinds.rows(), W = kinds.cols();
  if (dh_dcol.rows() != H || dh_dcol.cols() != W || dh_drow.rows() != H || dh_drow.cols() != W)
    throw std::invalid_argument("IntegrateSlopes: slope and kind images differ in size");
  auto sloped = [&](Eigen::Index r, Eigen::Index c) {
    return kinds(r, c) == kSlope && std::isfinite(dh_dcol(r, c)) && std::isfinite(dh_drow(r, c));
  };
  auto usable = [&](Eigen::Index r, Eigen::Index c) {
    return sloped(r, c) || kinds(r, c) == kFill;
  };
  // Unknowns: pixels with at least one usable neighbour.
  std::vector<int> unknown(static_cast<std::size_t>(H * W), -1);
  std::vector<Equation> equations;
  auto index = [&](Eigen::Index r, Eigen::Index c) -> int& {
    return unknown[static_cast<std::size_t>(r * W + c)];
  };
  int unknowns = 0;
  auto number = [&](Eigen::Index r, Eigen::Index c) {
    int& i = index(r, c);
    if (i < 0) i = unknowns++;
    return i;
  };
  for (Eigen::Index r = 0; r < H; ++r)
    for (Eigen::Index c = 0; c < W; ++c) {
      if (!usable(r, c)) continue;
      if (c + 1 < W && usable(r, c + 1)) {
        const int a = number(r, c), b = number(r, c + 1);
        if (sloped(r, c) && sloped(r, c + 1))
          equations.push_back({a, b, 0.5 * (dh_dcol(r, c) + dh_dcol(r, c + 1))});
        else
          equations.push_back({a, b, 0, false});
      }
      if (r + 1 < H && usable(r + 1, c)) {
        const int a = number(r, c), b = number(r + 1, c);
        if (sloped(r, c) && sloped(r + 1, c))
          equations.push_back({a, b, 0.5 * (dh_drow(r, c) + dh_drow(r + 1, c))});
        else
          equations.push_back({a, b, 0, false});
      }
    }
  IntegratedHeight out;
  out.height = FloatImage::Constant(H, W, std::numeric_limits<float>::quiet_NaN());
  out.pixels = unknowns;
  out.equations = static_cast<std::int64_t>(equations.size());
  if (unknowns == 0) return out;
  int regions = 0;
  const std::vector<int> region = Regions(unknowns, equations, &regions);

  // Normal equations of Σ w (h_b − h_a − t)², screened by a tiny ε·Σh² that fixes each region's
  // free offset without bending it (the offsets are set exactly afterwards).
  std::vector<double> weight(equations.size(), 1.0);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(unknowns);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  std::vector<double> misfit(equations.size());
  for (int iteration = 0; iteration <= options.robust_iterations; ++iteration) {
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(4 * equations.size() + unknowns);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
    for (std::size_t k = 0; k < equations.size(); ++k) {
      const Equation& e = equations[k];
      const double w = weight[k];
      entries.emplace_back(e.a, e.a, w);
      entries.emplace_back(e.b, e.b, w);
      entries.emplace_back(e.a, e.b, -w);
      entries.emplace_back(e.b, e.a, -w);
      rhs[e.b] += w * e.target;
      rhs[e.a] -= w * e.target;
    }
    for (int i = 0; i < unknowns; ++i) entries.emplace_back(i, i, 1e-9);
    Eigen::SparseMatrix<double> normal(unknowns, unknowns);
    normal.setFromTriplets(entries.begin(), entries.end());
    if (iteration == 0) solver.analyzePattern(normal);
    solver.factorize(normal);
    if (solver.info() != Eigen::Success)
      throw std::runtime_error("IntegrateSlopes: the normal equations could not be factorised");
    h = solver.solve(rhs);
    for (std::size_t k = 0; k < equations.size(); ++k)
      misfit[k] = h[equations[k].b] - h[equations[k].a] - equations[k].target;
    if (iteration == options.robust_iterations) break;
    std::vector<double> magnitude;
    for (std::size_t k = 0; k < misfit.size(); ++k)
      if (equations[k].slope) magnitude.push_back(std::abs(misfit[k]));
    if (magnitude.empty()) break;
    const double threshold = options.huber_sigmas * 1.4826 * Median(std::move(magnitude));
    if (!(threshold > 0)) break;  // an integrable field: nothing to down-weight
    for (std::size_t k = 0; k < misfit.size(); ++k) {
      const double m = std::abs(misfit[k]);
      if (equations[k].slope) weight[k] = m <= threshold ? 1.0 : threshold / m;
    }
  }
  double sum = 0;
  std::int64_t slope_equations = 0;
  for (std::size_t k = 0; k < misfit.size(); ++k)
    if (equations[k].slope) sum += misfit[k] * misfit[k], ++slope_equations;
  out.rms_misfit = slope_equations == 0 ? 0 : std::sqrt(sum / slope_equations);

  std::vector<double> region_sum(regions, 0);
  std::vector<int> region_size(regions, 0);
  std::vector<bool> sloped_region(regions, false);
  for (int i = 0; i < unknowns; ++i) region_sum[region[i]] += h[i], ++region_size[region[i]];
  for (const Equation& e : equations)
    if (e.slope) sloped_region[region[e.a]] = true;
  // Regions renumbered without those of fill pixels alone.
  std::vector<int> label(regions, -1);
  out.regions = 0;
  for (int k = 0; k < regions; ++k)
    if (sloped_region[k]) label[k] = static_cast<int>(out.regions++);
  out.region.assign(static_cast<std::size_t>(H * W), -1);
  for (Eigen::Index r = 0; r < H; ++r)
    for (Eigen::Index c = 0; c < W; ++c) {
      const int i = index(r, c);
      if (i < 0 || !sloped_region[region[i]]) continue;
      out.height(r, c) = static_cast<float>(h[i] - region_sum[region[i]] / region_size[region[i]]);
      out.region[static_cast<std::size_t>(r * W + c)] = label[region[i]];
      out.filled += kinds(r, c) == kFill;
    }
  return out;
}

}  // namespace semfield
