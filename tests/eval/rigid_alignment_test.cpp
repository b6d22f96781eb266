#include "semfield/eval/rigid_alignment.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "semfield/acquisition/import.h"
#include "semfield/sim/specimens.h"

namespace semfield {
namespace {

RigidTransform Moved() {
  RigidTransform T;
  T.rotation =
      Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation = Eigen::Vector3d(1.5, -1.0, 0.5);
  return T;
}

// The same views' cameras in two frames give the transform between the frames exactly, for
// orthographic views (whose depth rows are left out) and pinhole ones.
TEST(RigidAlignment, TransformBetweenCamerasIsExact) {
  const RigidTransform T = Moved();
  for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    std::vector<Camera> from, to;
    for (const double rotation : {0.0, 90.0})
      for (const double tilt : {-20.0, 0.0, 20.0}) {
        const Camera a = StageCamera(projection, tilt, rotation, 0.1, 64, 48, 50);
        from.push_back(a);
        // x = R_a·X_a + t_a with X_a = Qᵀ(X_b − w): R_b = R_a·Qᵀ, t_b = t_a − R_b·w.
        const Eigen::Matrix3d R = a.R() * T.rotation.transpose();
        to.emplace_back(projection, a.K(), R, a.t() - R * T.translation, 64, 48);
      }
    const RigidTransform found = TransformBetweenCameras(from, to);
    EXPECT_LT((found.rotation - T.rotation).norm(), 1e-12) << ToString(projection);
    EXPECT_LT((found.translation - T.translation).norm(), 1e-9) << ToString(projection);
  }
}

// A specimen moved by 2° and a few µm is brought back by point-to-plane ICP.
TEST(RigidAlignment, IcpUndoesASmallRigidMotion) {
  const TriangleMesh truth = MakeSpecimen(ProceduralSpecimen::kSiC, SpecimenOptions{});
  TriangleMesh moved = truth;
  const RigidTransform T = Moved();
  for (Eigen::Vector3d& v : moved.vertices) v = T(v);
  SceneBox box{Eigen::Vector3d::Constant(1e9), Eigen::Vector3d::Constant(-1e9)};
  for (const Eigen::Vector3d& v : truth.vertices) {
    box.lo = box.lo.cwiseMin(v);
    box.hi = box.hi.cwiseMax(v);
  }
  const Alignment a = AlignSurfaces(moved, truth, box, RigidTransform{});
  // Together with T, the found transform is the identity.
  const Eigen::Matrix3d R = a.transform.rotation * T.rotation;
  const Eigen::Vector3d t = a.transform.rotation * T.translation + a.transform.translation;
  EXPECT_LT(Eigen::AngleAxisd(R).angle() * 180 / M_PI, 0.05);
  EXPECT_LT(t.norm(), 2e-3 * (box.hi - box.lo).norm());
  EXPECT_LT(a.rms_after, 0.1 * a.rms_before);
}

}  // namespace
}  // namespace semfield
