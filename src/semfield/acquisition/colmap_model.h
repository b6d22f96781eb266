#pragma once
// A COLMAP sparse model in its text form (cameras.txt, images.txt): the calibrated cameras
// of the images it registered, by image name, as world-to-camera [R|t] and K in COLMAP's
// (and SPEC §1's) conventions: OpenCV axes, pixel centres at +0.5.
#include <filesystem>
#include <map>
#include <string>

#include <Eigen/Core>

namespace semfield {

struct ColmapImage {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // from the quaternion (qw, qx, qy, qz)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int width = 0, height = 0;
  std::string model;            // SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV
  bool has_distortion = false;  // non-zero distortion terms (not modelled: they are dropped)
};

// By the image's NAME (its file name, as COLMAP stores it). InputError naming the file and
// line for a malformed line, an unknown camera model or camera id.
std::map<std::string, ColmapImage> ReadColmapModel(const std::filesystem::path& folder);

}  // namespace semfield
