#pragma once
// A textured analytic scene for the stereo and feature tests: a hemisphere of radius R on the
// plane z = 0, painted with a band-limited random texture, seen by a single-axis stage's
// cameras (tilts about x at rotations 0° and 90°), orthographic or pinhole, 1 scene unit per
// pixel at the eucentric point.
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "semfield/io/dataset.h"

namespace semfield::testing {

struct TexturedScene {
  Dataset dataset;
  std::vector<FloatImage> depth;  // true z-depth per view
  double radius = 0;
};

// Hit of a ray with the scene (hemisphere ∪ plane), as a distance along it; nullopt if none.
std::optional<double> IntersectScene(const Ray& ray, double radius);

TexturedScene MakeTexturedScene(Projection projection, int width, int height,
                                const std::vector<double>& tilts_deg, double radius);

// Points on the scene's surface, for depth ranges.
std::vector<Eigen::Vector3d> ScenePoints(double radius, double half_width);

}  // namespace semfield::testing
