#include "semfield/eval/rigid_alignment.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "semfield/core/error.h"
#include "semfield/eval/point_tree.h"
#include "semfield/eval/surface_metrics.h"

namespace semfield {
namespace {

SceneBox Bounds(const TriangleMesh& mesh) {
  SceneBox box{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (const Eigen::Vector3d& v : mesh.vertices) {
    box.lo = box.lo.cwiseMin(v);
    box.hi = box.hi.cwiseMax(v);
  }
  return box;
}

}  // namespace

double RigidTransform::AngleDeg() const {
  return Eigen::AngleAxisd(rotation).angle() * 180 / std::numbers::pi;
}

void AlignmentOptions::Check(std::string_view prefix) const {
  const std::string p(prefix);
  if (samples < 100) ThrowSettingError(p + "samples", "must be >= 100");
  if (iterations < 1) ThrowSettingError(p + "iterations", "must be >= 1");
  if (!(trim > 1)) ThrowSettingError(p + "trim", "must be > 1");
}

RigidTransform TransformBetweenCameras(const std::vector<Camera>& from,
                                       const std::vector<Camera>& to) {
  if (from.size() != to.size() || from.empty())
    throw InputError("alignment: the datasets have " + std::to_string(from.size()) + " and " +
                     std::to_string(to.size()) + " views; the cameras cannot be paired");
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t v = 0; v < from.size(); ++v) sum += to[v].R().transpose() * from[v].R();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  RigidTransform out;
  out.rotation = svd.matrixU() * D * svd.matrixV().transpose();
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t v = 0; v < from.size(); ++v) {
    const int rows = to[v].projection() == Projection::kPinhole ? 3 : 2;
    const Eigen::MatrixXd R = to[v].R().topRows(rows);
    A += R.transpose() * R;
    b += R.transpose() * (from[v].t() - to[v].t()).head(rows);
  }
  out.translation = A.ldlt().solve(b);
  return out;
}

Alignment AlignSurfaces(const TriangleMesh& moving, const TriangleMesh& fixed,
                        const SceneBox& region, const RigidTransform& initial,
                        const AlignmentOptions& options) {
  options.Check("align.");
  const SurfaceSamples target = SampleSurface(fixed, region, options.samples, options.seed);
  const SurfaceSamples source =
      SampleSurface(moving, Bounds(moving), options.samples, options.seed + 1);
  if (target.points.empty() || source.points.empty())
    throw InputError("alignment: a surface has no samples in the region of interest");
  PointCloud cloud{&target.points};
  PointTree tree(3, cloud);
  tree.buildIndex();
  Alignment out;
  out.transform = initial;
  const int n = static_cast<int>(source.points.size());
  std::vector<std::uint32_t> nearest(n);
  std::vector<double> distance(n);
  const double extent = (region.hi - region.lo).norm();
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    std::vector<Eigen::Vector3d> moved(n);
    std::vector<char> in_region(n);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i) {
      moved[i] = out.transform(source.points[i]);
      in_region[i] = region.Contains(moved[i]);
      double d2 = 0;
      tree.knnSearch(moved[i].data(), 1, &nearest[i], &d2);
      distance[i] = std::sqrt(d2);
    }
    // Pairs inside the region, not far beyond the median distance.
    std::vector<double> inside;
    for (int i = 0; i < n; ++i)
      if (in_region[i]) inside.push_back(distance[i]);
    if (inside.size() < 6) throw InputError("alignment: the surfaces do not overlap");
    std::nth_element(inside.begin(), inside.begin() + inside.size() / 2, inside.end());
    const double limit = options.trim * std::max(inside[inside.size() / 2], 1e-12);
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    double sum = 0;
    int used = 0;
    for (int i = 0; i < n; ++i) {
      if (!in_region[i] || distance[i] > limit) continue;
      const Eigen::Vector3d& q = target.points[nearest[i]];
      const Eigen::Vector3d& normal = target.normals[nearest[i]];
      const double r = normal.dot(moved[i] - q);
      Eigen::Matrix<double, 6, 1> J;
      J << moved[i].cross(normal), normal;
      H += J * J.transpose();
      g += J * r;
      sum += r * r;
      ++used;
    }
    // A weak pull towards the first guess holds what the surfaces leave free (a rotation
    // about the axis of a round specimen, a slide along a flat one); it is a ten-thousandth of
    // the pairs' weight, at a rotation of one radian across the region or a shift of one unit.
    const double weight = 1e-4 * used;
    const Eigen::AngleAxisd turned(out.transform.rotation * initial.rotation.transpose());
    Eigen::Matrix<double, 6, 1> offset;
    offset << turned.angle() * turned.axis(), out.transform.translation - initial.translation;
    Eigen::Matrix<double, 6, 1> scale;
    scale << Eigen::Vector3d::Constant(extent * extent), Eigen::Vector3d::Ones();
    H.diagonal() += weight * scale;
    g += weight * scale.cwiseProduct(offset);
    const double rms = std::sqrt(sum / std::max(used, 1));
    if (iteration == 0) out.rms_before = rms;
    out.rms_after = rms;
    out.iterations = iteration + 1;
    const Eigen::Matrix<double, 6, 1> step = H.ldlt().solve(-g);
    const double angle = step.head<3>().norm();
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, step.head<3>() / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
    out.transform.rotation = dR * out.transform.rotation;
    out.transform.translation = dR * out.transform.translation + step.tail<3>();
    if (angle < 1e-9 && step.tail<3>().norm() < 1e-9 * extent) break;
  }
  return out;
}

}  // namespace semfield
