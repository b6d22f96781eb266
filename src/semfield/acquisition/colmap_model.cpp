#include "semfield/acquisition/colmap_model.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "semfield/core/error.h"

namespace semfield {
namespace {
namespace fs = std::filesystem;
}  // namespace

std::map<std::string, ColmapImage> ReadColmapModel(const fs::path& folder) {
  const fs::path cameras_path = folder / "cameras.txt", images_path = folder / "images.txt";
  std::map<long, ColmapImage> cameras;
  {
    std::ifstream in(cameras_path);
    if (!in) ThrowFileError(cameras_path, "cannot open for reading (a COLMAP text model has it)");
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      long id = 0;
      ColmapImage c;
      std::vector<double> p;
      if (!(fields >> id >> c.model >> c.width >> c.height) || c.width <= 0 || c.height <= 0)
        ThrowFileError(cameras_path,
                       fmt::format("line {}: not 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS'", n));
      for (double v; fields >> v;) p.push_back(v);
      auto need = [&](std::size_t count) {
        if (p.size() != count)
          ThrowFileError(cameras_path, fmt::format("line {}: {} takes {} parameters, not {}", n,
                                                   c.model, count, p.size()));
      };
      double fx = 0, fy = 0, cx = 0, cy = 0;
      std::vector<double> distortion;
      if (c.model == "SIMPLE_PINHOLE") {
        need(3);
        fx = fy = p[0], cx = p[1], cy = p[2];
      } else if (c.model == "PINHOLE") {
        need(4);
        fx = p[0], fy = p[1], cx = p[2], cy = p[3];
      } else if (c.model == "SIMPLE_RADIAL") {
        need(4);
        fx = fy = p[0], cx = p[1], cy = p[2];
        distortion = {p[3]};
      } else if (c.model == "RADIAL") {
        need(5);
        fx = fy = p[0], cx = p[1], cy = p[2];
        distortion = {p[3], p[4]};
      } else if (c.model == "OPENCV") {
        need(8);
        fx = p[0], fy = p[1], cx = p[2], cy = p[3];
        distortion = {p[4], p[5], p[6], p[7]};
      } else {
        ThrowFileError(cameras_path, fmt::format("line {}: camera model {} is not supported "
                                                 "(SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, "
                                                 "RADIAL, OPENCV)",
                                                 n, c.model));
      }
      for (double d : distortion) c.has_distortion |= d != 0;
      c.K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
      if (!c.K.allFinite() || !(fx > 0) || !(fy > 0))
        ThrowFileError(cameras_path,
                       fmt::format("line {}: focal lengths must be finite and positive", n));
      cameras[id] = c;
    }
  }
  std::map<std::string, ColmapImage> images;
  std::ifstream in(images_path);
  if (!in) ThrowFileError(images_path, "cannot open for reading (a COLMAP text model has it)");
  std::string line;
  bool points_line = false;  // every image line is followed by its 2-D points' line
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!points_line && (line.empty() || line[0] == '#')) continue;
    if (points_line) {
      points_line = false;
      continue;
    }
    points_line = true;
    std::istringstream fields(line);
    long image_id = 0, camera_id = 0;
    double qw, qx, qy, qz, tx, ty, tz;
    std::string name;
    if (!(fields >> image_id >> qw >> qx >> qy >> qz >> tx >> ty >> tz >> camera_id >> name))
      ThrowFileError(images_path,
                     fmt::format("line {}: not 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME'", n));
    const auto camera = cameras.find(camera_id);
    if (camera == cameras.end())
      ThrowFileError(images_path,
                     fmt::format("line {}: camera {} is not in cameras.txt", n, camera_id));
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (!(std::abs(q.norm() - 1) < 1e-3))
      ThrowFileError(images_path, fmt::format("line {}: the quaternion is not of unit length", n));
    ColmapImage image = camera->second;
    image.R = q.normalized().toRotationMatrix();
    image.t = Eigen::Vector3d(tx, ty, tz);
    if (!image.t.allFinite())
      ThrowFileError(images_path, fmt::format("line {}: translation is not finite", n));
    name = fs::path(name).filename().string();
    if (images.count(name))
      ThrowFileError(images_path, fmt::format("line {}: image {} appears twice", n, name));
    images.emplace(name, image);
  }
  if (images.empty()) ThrowFileError(images_path, "registers no image");
  return images;
}

}  // namespace semfield
