#include "semfield/acquisition/calibrated_cameras.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <pugixml.hpp>

#include "semfield/core/error.h"

namespace semfield {
namespace {
namespace fs = std::filesystem;
}  // namespace

std::map<std::string, CalibratedCamera> ReadColmapModel(const fs::path& folder) {
  const fs::path cameras_path = folder / "cameras.txt", images_path = folder / "images.txt";
  std::map<long, CalibratedCamera> cameras;
  {
    std::ifstream in(cameras_path);
    if (!in) ThrowFileError(cameras_path, "cannot open for reading (a COLMAP text model has it)");
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      long id = 0;
      CalibratedCamera c;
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
  std::map<std::string, CalibratedCamera> images;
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
    CalibratedCamera image = camera->second;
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

namespace semfield {
namespace {

// The numbers of an element's text ("1 0 0 0 …"); InputError unless there are `count`.
std::vector<double> Numbers(const pugi::xml_node& node, std::size_t count, const fs::path& path,
                            const std::string& what) {
  std::istringstream in(node.child_value());
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  if (values.size() != count ||
      !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); }))
    ThrowFileError(
        path, fmt::format("{} holds {} finite numbers, expected {}", what, values.size(), count));
  return values;
}

double Number(const pugi::xml_node& parent, const char* name, double fallback, const fs::path& path,
              const std::string& what) {
  const pugi::xml_node node = parent.child(name);
  return node ? Numbers(node, 1, path, what + " <" + name + ">")[0] : fallback;
}

}  // namespace

std::map<std::string, CalibratedCamera> ReadMetashapeCameras(const fs::path& path) {
  if (!fs::exists(path)) ThrowFileError(path, "file does not exist");
  pugi::xml_document document;
  const pugi::xml_parse_result parsed = document.load_file(path.c_str());
  if (!parsed)
    ThrowFileError(path, fmt::format("not readable XML: {} (at byte {})", parsed.description(),
                                     parsed.offset));
  const pugi::xml_node chunk = document.child("document").child("chunk");
  if (!chunk) ThrowFileError(path, "has no <document><chunk>: not a Metashape camera export");

  // Chunk to world: X = s·R·x + t.
  Eigen::Matrix3d chunk_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d chunk_translation = Eigen::Vector3d::Zero();
  double chunk_scale = 1;
  if (const pugi::xml_node transform = chunk.child("transform")) {
    if (const pugi::xml_node r = transform.child("rotation")) {
      const std::vector<double> v = Numbers(r, 9, path, "the chunk's <rotation>");
      chunk_rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
    }
    if (const pugi::xml_node t = transform.child("translation")) {
      const std::vector<double> v = Numbers(t, 3, path, "the chunk's <translation>");
      chunk_translation = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    chunk_scale = Number(transform, "scale", 1, path, "the chunk's <transform>");
    if (!(chunk_scale > 0)) ThrowFileError(path, "the chunk's <scale> is not positive");
  }

  std::map<std::string, CalibratedCamera> sensors;
  for (const pugi::xml_node sensor : chunk.child("sensors").children("sensor")) {
    const std::string id = sensor.attribute("id").value();
    const std::string what = "sensor " + id;
    const pugi::xml_node calibration = sensor.child("calibration");
    if (!calibration)
      ThrowFileError(path, what + " has no <calibration> (align the cameras first)");
    pugi::xml_node resolution = calibration.child("resolution");
    if (!resolution) resolution = sensor.child("resolution");
    CalibratedCamera c;
    c.width = resolution.attribute("width").as_int();
    c.height = resolution.attribute("height").as_int();
    if (c.width <= 0 || c.height <= 0) ThrowFileError(path, what + " has no <resolution>");
    const double f = Number(calibration, "f", 0, path, what);
    if (!(f > 0)) ThrowFileError(path, what + ": <f> is missing or not positive");
    const double cx = Number(calibration, "cx", 0, path, what);
    const double cy = Number(calibration, "cy", 0, path, what);
    const double b1 = Number(calibration, "b1", 0, path, what);
    const double b2 = Number(calibration, "b2", 0, path, what);
    // Metashape's principal point is an offset from the image centre; b1, b2 its affinity
    // and skew.
    c.K << f + b1, b2, 0.5 * c.width + cx, 0, f, 0.5 * c.height + cy, 0, 0, 1;
    for (const char* term : {"k1", "k2", "k3", "k4", "p1", "p2", "p3", "p4"})
      c.has_distortion |= Number(calibration, term, 0, path, what) != 0;
    c.model = std::string("metashape ") + calibration.attribute("type").value();
    sensors[id] = c;
  }
  std::map<std::string, CalibratedCamera> cameras;
  for (const pugi::xpath_node found : chunk.select_nodes(".//cameras//camera")) {
    const pugi::xml_node camera = found.node();
    const std::string label = camera.attribute("label").value();
    const pugi::xml_node transform = camera.child("transform");
    if (!transform) continue;  // not aligned
    const auto sensor = sensors.find(camera.attribute("sensor_id").value());
    if (sensor == sensors.end())
      ThrowFileError(path, "camera '" + label + "' refers to an unknown sensor");
    const std::vector<double> v =
        Numbers(transform, 16, path, "camera '" + label + "' <transform>");
    const Eigen::Matrix4d M =
        Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(v.data());
    const Eigen::Matrix3d R_cam = M.topLeftCorner<3, 3>();
    if (!(R_cam.transpose() * R_cam).isApprox(Eigen::Matrix3d::Identity(), 1e-6))
      ThrowFileError(path,
                     "camera '" + label + "': its transform is not a rotation and a translation");
    // Camera to world: X = s·R_c·(R_cam·x + t_cam) + t_c. With camera coordinates scaled by s
    // (which a pinhole does not see): x' = R_camᵀR_cᵀ·X − R_camᵀR_cᵀ·t_c − s·R_camᵀ·t_cam.
    CalibratedCamera c = sensor->second;
    c.R = R_cam.transpose() * chunk_rotation.transpose();
    c.t = -c.R * chunk_translation - chunk_scale * R_cam.transpose() * M.topRightCorner<3, 1>();
    c.depth_scale = chunk_scale;
    if (cameras.count(label)) ThrowFileError(path, "camera label '" + label + "' appears twice");
    cameras.emplace(label, c);
  }
  if (cameras.empty()) ThrowFileError(path, "holds no aligned camera");
  return cameras;
}

}  // namespace semfield
