#include "semfield/core/form_removal.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Dense>

#include "semfield/core/error.h"

namespace semfield {
namespace {

// The form's basis at a point: 1, x, y (and x², xy, y² for N = 6).
template <int N>
Eigen::Matrix<double, N, 1> Basis(double x, double y) {
  Eigen::Matrix<double, N, 1> b;
  b[0] = 1, b[1] = x, b[2] = y;
  if constexpr (N == 6) b[3] = x * x, b[4] = x * y, b[5] = y * y;
  return b;
}

template <int N>
void Remove(FloatImage& height, FormRemoval form, double pixel_x, double pixel_y) {
  const double cx = 0.5 * (height.cols() - 1), cy = 0.5 * (height.rows() - 1);
  // Coordinates centred and scaled to about [−1, 1], which keeps the normal equations
  // well conditioned; image rows run down, y up keeps the coefficients a height field's.
  const double scale = std::max({pixel_x * cx, pixel_y * cy, 1e-300});
  auto basis = [&](Eigen::Index r, Eigen::Index c) {
    return Basis<N>((c - cx) * pixel_x / scale, (cy - r) * pixel_y / scale);
  };
  Eigen::Matrix<double, N, N> normal = Eigen::Matrix<double, N, N>::Zero();
  Eigen::Matrix<double, N, 1> rhs = Eigen::Matrix<double, N, 1>::Zero();
  std::int64_t valid = 0;
  for (Eigen::Index r = 0; r < height.rows(); ++r)
    for (Eigen::Index c = 0; c < height.cols(); ++c) {
      const float h = height(r, c);
      if (!std::isfinite(h)) continue;
      const Eigen::Matrix<double, N, 1> b = basis(r, c);
      normal += b * b.transpose();
      rhs += h * b;
      ++valid;
    }
  const std::string what = std::string(ToString(form)) + " form removal";
  if (valid < N)
    throw InputError(what + ": " + std::to_string(valid) + " valid heights for " +
                     std::to_string(N) + " coefficients");
  // The pivoted LDLᵀ's smallest pivot against its largest says whether the normal equations
  // are singular.
  const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(normal);
  const auto pivots = ldlt.vectorD().cwiseAbs();
  if (!(pivots.minCoeff() > 1e-10 * pivots.maxCoeff()))
    throw InputError(what + ": the valid heights do not determine the form (they lie on a line)");
  const Eigen::Matrix<double, N, 1> coefficients = ldlt.solve(rhs);
  for (Eigen::Index r = 0; r < height.rows(); ++r)
    for (Eigen::Index c = 0; c < height.cols(); ++c)
      if (std::isfinite(height(r, c)))
        height(r, c) -= static_cast<float>(basis(r, c).dot(coefficients));
}

}  // namespace

void RemoveForm(FloatImage& height, FormRemoval form, double pixel_x, double pixel_y) {
  if (form == FormRemoval::kPlane) Remove<3>(height, form, pixel_x, pixel_y);
  if (form == FormRemoval::kQuadratic) Remove<6>(height, form, pixel_x, pixel_y);
}

}  // namespace semfield
