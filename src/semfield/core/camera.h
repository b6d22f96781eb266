#pragma once
// Cameras of SPEC §1: orthographic and pinhole, OpenCV convention (x right, y down,
// z forward), world-to-camera extrinsics [R|t].
//
// Pixel (col i, row j) covers [i, i+1) × [j, j+1) in the continuous pixel coordinates
// (u, v) that K maps to; its centre is (i + 0.5, j + 0.5).
//
// An orthographic camera keeps the same 3×3 intrinsic matrix as the dataset stores:
// K = [[1/s, 0, cx], [0, 1/s', cy], [0, 0, 1]] with s, s' the pixel size in scene units,
// so u = x_c / s + cx for a camera-frame point; rays start on the plane z_c = 0 and run
// along +z_c (the beam).
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "semfield/core/enum_names.h"

namespace semfield {

enum class Projection { kOrthographic, kPinhole };

template <>
struct EnumNames<Projection> {
  static constexpr std::string_view kWhat = "projection";
  static constexpr EnumName<Projection> kNames[] = {{Projection::kOrthographic, "orthographic"},
                                                    {Projection::kPinhole, "pinhole"}};
};

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit length
  Eigen::Vector3d At(double t) const { return origin + t * direction; }
};

class Camera {
 public:
  // Throws InputError if K or [R|t] are non-finite, K is not an upper-triangular
  // intrinsic matrix with positive focal lengths, R is not a rotation, or the size is
  // not positive.
  Camera(Projection projection, const Eigen::Matrix3d& K, const Eigen::Matrix3d& R,
         const Eigen::Vector3d& t, int width, int height);

  Projection projection() const { return projection_; }
  const Eigen::Matrix3d& K() const { return K_; }
  const Eigen::Matrix3d& R() const { return R_; }  // world-to-camera rotation
  const Eigen::Vector3d& t() const { return t_; }
  int width() const { return width_; }
  int height() const { return height_; }
  Eigen::Matrix<double, 3, 4> Extrinsic() const;

  // Ray through continuous pixel coordinates (u, v), in world coordinates.
  Ray PixelRay(double u, double v) const;
  Ray PixelCentreRay(int col, int row) const { return PixelRay(col + 0.5, row + 0.5); }

  Eigen::Vector3d WorldToCamera(const Eigen::Vector3d& world) const { return R_ * world + t_; }
  Eigen::Vector3d CameraToWorld(const Eigen::Vector3d& cam) const {
    return R_.transpose() * (cam - t_);
  }
  // (u, v, z): pixel coordinates and camera-frame z-depth of a world point.
  Eigen::Vector3d Project(const Eigen::Vector3d& world) const;
  // World point seen at pixel (u, v) with z-depth z.
  Eigen::Vector3d BackProject(double u, double v, double z) const;
  // Distance along PixelRay(u, v) per unit of z-depth: ‖K⁻¹[u v 1]ᵀ‖ for a pinhole camera
  // (SPEC §2 depth conversion), 1 for an orthographic one.
  double RayDistancePerDepth(double u, double v) const;
  // Side of a pixel's footprint at a world point's z-depth, scene units: the geometric mean
  // of the distances to the points one pixel over in u and in v (the pixel size for an
  // orthographic camera, z/f for a pinhole one).
  double PixelFootprint(const Eigen::Vector3d& world) const;
  // World direction of the optical axis (the beam for an orthographic camera).
  Eigen::Vector3d ViewDirection() const { return R_.row(2).transpose(); }
  // World position of the projection centre (pinhole only).
  Eigen::Vector3d Centre() const { return -R_.transpose() * t_; }

  // Pixel size in scene units along x and y (orthographic only; 1/fx, 1/fy).
  double PixelSizeX() const { return 1.0 / K_(0, 0); }
  double PixelSizeY() const { return 1.0 / K_(1, 1); }

 private:
  Projection projection_;
  Eigen::Matrix3d K_, K_inv_, R_;
  Eigen::Vector3d t_;
  int width_, height_;
};

// The intrinsic matrix of an orthographic camera with square pixels of `pixel_size` scene
// units whose principal point is the image centre.
Eigen::Matrix3d OrthographicIntrinsics(double pixel_size, int width, int height);

}  // namespace semfield
