#pragma once
// Cameras calibrated by structure-from-motion programs, as they export them, by image name:
// world-to-camera [R|t] and K in SPEC §1's conventions (OpenCV axes, pixel centres at +0.5).
// Lens distortion is not modelled: it is flagged and dropped.
#include <filesystem>
#include <map>
#include <string>

#include <Eigen/Core>

namespace semfield {

struct CalibratedCamera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int width = 0, height = 0;
  std::string model;            // the program's name of the camera model
  bool has_distortion = false;  // non-zero distortion terms (dropped)
  double depth_scale = 1;       // world units per unit of the program's depth maps
};

// A COLMAP sparse model in text form (cameras.txt, images.txt; SIMPLE_PINHOLE, PINHOLE,
// SIMPLE_RADIAL, RADIAL, OPENCV), by image NAME (its file name). InputError naming the file
// and line for a malformed line, an unknown camera model or camera id.
std::map<std::string, CalibratedCamera> ReadColmapModel(const std::filesystem::path& folder);

// An Agisoft Metashape camera export (File > Export > Export Cameras, Agisoft XML), by camera
// label: per sensor its calibration (f, cx and cy from the image centre, b1 and b2 the
// affinity and skew), per camera its camera-to-chunk transform, and the chunk's transform
// (rotation, translation, scale) to world. Cameras without a transform (not aligned) are
// left out. Depth maps are in chunk units: depth_scale is the chunk's scale. InputError naming the
// file for malformed XML or values.
std::map<std::string, CalibratedCamera> ReadMetashapeCameras(const std::filesystem::path& path);

}  // namespace semfield
