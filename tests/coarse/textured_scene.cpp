#include "textured_scene.h"

#include <cmath>
#include <random>

#include "semfield/acquisition/import.h"

namespace semfield::testing {

std::optional<double> IntersectScene(const Ray& ray, double radius) {
  std::optional<double> best;
  // Sphere about the origin, upper half only.
  const double b = ray.origin.dot(ray.direction);
  const double c = ray.origin.squaredNorm() - radius * radius;
  const double disc = b * b - c;
  if (disc >= 0) {
    const double t = -b - std::sqrt(disc);
    if (t > 0 && ray.At(t).z() >= 0) best = t;
  }
  if (std::abs(ray.direction.z()) > 1e-12) {
    const double t = -ray.origin.z() / ray.direction.z();
    if (t > 0 && ray.At(t).head<2>().norm() >= radius && (!best || t < *best)) best = t;
  }
  return best;
}

namespace {

// Band-limited random texture: a sum of plane waves of periods 4–10 scene units.
struct Texture {
  std::vector<Eigen::Vector3d> k;
  std::vector<double> phase;
  Texture() {
    std::mt19937 random(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 24; ++i) {
      Eigen::Vector3d d(u(random) - 0.5, u(random) - 0.5, u(random) - 0.5);
      k.push_back(d.normalized() * 2 * M_PI / (4 + 6 * u(random)));
      phase.push_back(2 * M_PI * u(random));
    }
  }
  double operator()(const Eigen::Vector3d& x) const {
    double s = 0;
    for (std::size_t i = 0; i < k.size(); ++i) s += std::sin(k[i].dot(x) + phase[i]);
    return std::clamp(0.5 + 0.6 * s / std::sqrt(k.size()), 0.0, 1.0);
  }
};

}  // namespace

TexturedScene MakeTexturedScene(Projection projection, int width, int height,
                                const std::vector<double>& tilts_deg, double radius) {
  TexturedScene scene;
  scene.radius = radius;
  const Texture texture;
  Dataset& d = scene.dataset;
  d.manifest.projection = projection;
  d.manifest.um_per_unit = 1;
  d.manifest.detector = DetectorType::k4Q;
  int index = 0;
  for (const double rotation : {0.0, 90.0})
    for (const double tilt : tilts_deg) {
      if (rotation != 0 && tilt == 0) continue;  // the untilted view is shared
      View view{++index, StageCamera(projection, tilt, rotation, 1.0, width, height, 40.0 * width),
                {},      {},
                {},      std::nullopt};
      ByteImage image(height, width);
      FloatImage depth(height, width);
      for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
          const Ray ray = view.camera.PixelCentreRay(c, r);
          const std::optional<double> t = IntersectScene(ray, radius);
          depth(r, c) = t ? static_cast<float>(view.camera.WorldToCamera(ray.At(*t)).z()) : NAN;
          image(r, c) = static_cast<std::uint8_t>(std::lround(255 * (t ? texture(ray.At(*t)) : 0)));
        }
      view.segments.assign(4, image);
      d.views.push_back(std::move(view));
      scene.depth.push_back(std::move(depth));
    }
  return scene;
}

std::vector<Eigen::Vector3d> ScenePoints(double radius, double half_width) {
  std::vector<Eigen::Vector3d> points;
  for (double x = -half_width; x <= half_width; x += half_width / 10)
    for (double y = -half_width; y <= half_width; y += half_width / 10) {
      const double r2 = x * x + y * y;
      points.emplace_back(x, y, r2 < radius * radius ? std::sqrt(radius * radius - r2) : 0.0);
    }
  return points;
}

}  // namespace semfield::testing
