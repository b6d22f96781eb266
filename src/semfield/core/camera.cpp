#include "semfield/core/camera.h"

#include <cmath>
#include <sstream>

#include <Eigen/Dense>

#include "semfield/core/error.h"

namespace semfield {

namespace {

// Metashape and numpy round-trips leave rotations orthonormal to ~1e-7; anything worse
// than this is not a rotation matrix but a wrong file.
constexpr double kRotationTolerance = 1e-5;

}  // namespace

Camera::Camera(Projection projection, const Eigen::Matrix3d& K, const Eigen::Matrix3d& R,
               const Eigen::Vector3d& t, int width, int height)
    : projection_(projection), K_(K), R_(R), t_(t), width_(width), height_(height) {
  if (!K.allFinite()) throw InputError("intrinsic matrix has non-finite entries");
  if (!R.allFinite() || !t.allFinite()) throw InputError("extrinsic matrix has non-finite entries");
  if (width <= 0 || height <= 0) {
    throw InputError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " is not positive");
  }
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0) || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 ||
      K(2, 2) != 1) {
    std::ostringstream os;
    os << "intrinsic matrix is not of the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with "
          "fx, fy > 0: ["
       << K.row(0) << "; " << K.row(1) << "; " << K.row(2) << "]";
    throw InputError(os.str());
  }
  const double orthonormality = (R * R.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality > kRotationTolerance || R.determinant() < 0) {
    std::ostringstream os;
    os << "extrinsic rotation is not a rotation (|R Rᵀ − I| = " << orthonormality
       << ", det = " << R.determinant() << ")";
    throw InputError(os.str());
  }
  K_inv_ = K.inverse();
}

Eigen::Matrix<double, 3, 4> Camera::Extrinsic() const {
  Eigen::Matrix<double, 3, 4> Rt;
  Rt << R_, t_;
  return Rt;
}

Ray Camera::PixelRay(double u, double v) const {
  const Eigen::Vector3d p = K_inv_ * Eigen::Vector3d(u, v, 1.0);
  if (projection_ == Projection::kPinhole) {
    return {Centre(), (R_.transpose() * p).normalized()};
  }
  return {CameraToWorld(Eigen::Vector3d(p.x(), p.y(), 0.0)), ViewDirection()};
}

Eigen::Vector3d Camera::Project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = WorldToCamera(world);
  if (projection_ == Projection::kPinhole) {
    const Eigen::Vector3d uvw = K_ * c;
    return {uvw.x() / uvw.z(), uvw.y() / uvw.z(), c.z()};
  }
  const Eigen::Vector3d uv = K_ * Eigen::Vector3d(c.x(), c.y(), 1.0);
  return {uv.x(), uv.y(), c.z()};
}

Eigen::Vector3d Camera::BackProject(double u, double v, double z) const {
  const Eigen::Vector3d p = K_inv_ * Eigen::Vector3d(u, v, 1.0);
  if (projection_ == Projection::kPinhole) return CameraToWorld(p * z);
  return CameraToWorld(Eigen::Vector3d(p.x(), p.y(), z));
}

double Camera::RayDistancePerDepth(double u, double v) const {
  if (projection_ == Projection::kOrthographic) return 1.0;
  return (K_inv_ * Eigen::Vector3d(u, v, 1.0)).norm();
}

double Camera::PixelFootprint(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d uvz = Project(world);
  const double along_u = (BackProject(uvz.x() + 1, uvz.y(), uvz.z()) - world).norm();
  const double along_v = (BackProject(uvz.x(), uvz.y() + 1, uvz.z()) - world).norm();
  return std::sqrt(along_u * along_v);
}

Eigen::Matrix3d OrthographicIntrinsics(double pixel_size, int width, int height) {
  if (!(pixel_size > 0) || !std::isfinite(pixel_size))
    throw InputError("pixel size must be positive and finite");
  Eigen::Matrix3d K;
  K << 1.0 / pixel_size, 0, 0.5 * width, 0, 1.0 / pixel_size, 0.5 * height, 0, 0, 1;
  return K;
}

}  // namespace semfield
