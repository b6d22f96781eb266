#include "semfield/train/training_views.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "semfield/core/error.h"
#include "semfield/core/parallel.h"
#include "semfield/io/image_file.h"

namespace semfield {

Ray TrainingScene::PixelRay(int view, int col, int row) const {
  const Ray r = views[view].camera->PixelCentreRay(col, row);
  return {frame.ToTraining(r.origin), r.direction};
}

Eigen::Vector3d SingleViewCameraNormal(const float q[4], const std::vector<double>& azimuths_deg) {
  auto unit = [&](int i) {
    const double a = azimuths_deg[i] * std::numbers::pi / 180.0;
    return Eigen::Vector2d(std::cos(a), std::sin(a));
  };
  // Ratio towards Q4 (against Q2) along Q4's axis and towards Q3 (against Q1) along Q3's:
  // for the default angles this is SPEC §6's (−g_x, −g_y) rotated by the 25° offset.
  const double sum_24 = q[1] + q[3], sum_13 = q[0] + q[2];
  if (!(sum_24 > 0) || !(sum_13 > 0)) return Eigen::Vector3d::Constant(NAN);
  const Eigen::Vector2d xy = (q[3] - q[1]) / sum_24 * unit(3) + (q[2] - q[0]) / sum_13 * unit(2);
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

double PixelFootprint(const Dataset& dataset, const SceneBox& scene_box) {
  const Eigen::Vector3d centre = 0.5 * (scene_box.lo + scene_box.hi);
  std::vector<double> footprints;
  for (const View& view : dataset.views) {
    if (!(view.camera.Project(centre).z() > 0)) continue;
    const double f = view.camera.PixelFootprint(centre);
    if (std::isfinite(f) && f > 0) footprints.push_back(f);
  }
  if (footprints.empty()) return NAN;
  const auto middle = footprints.begin() + footprints.size() / 2;
  std::nth_element(footprints.begin(), middle, footprints.end());
  return *middle;
}

double MarchStep(const TrainingOptions& options, const Dataset& dataset,
                 const SceneBox& scene_box) {
  const double step = options.march.step;
  if (options.step_pixels == 0) return step;
  const double footprint = PixelFootprint(dataset, scene_box) *
                           TrainingFrame::For(scene_box, options.training_half_extent).scale;
  return std::isfinite(footprint) ? std::min(step, options.step_pixels * footprint) : step;
}

double MarchStep(const TrainingOptions& options, const Dataset& dataset) {
  if (options.step_pixels == 0) return options.march.step;
  return MarchStep(options, dataset, DatasetSceneBox(dataset, options.scene_box));
}

TrainingScene PrepareTrainingScene(const Dataset& dataset, const SceneBox& scene_box,
                                   double half_extent, bool with_normal_targets) {
  if (with_normal_targets && dataset.manifest.detector != DetectorType::k4Q)
    ThrowSettingError("train.gradient_mode",
                      "single-view needs a 4Q-BSE dataset (it pairs opposite quadrants)");
  if (!dataset.HasCoarseDepth())
    throw InputError(dataset.root.string() +
                     ": no view has coarse depth (cameras only, as imported): reconstruct needs "
                     "coarse geometry, depth_map and conf_map in camera/NNN.npz");
  TrainingScene scene;
  scene.scene_box = scene_box;
  scene.frame = TrainingFrame::For(scene_box, half_extent);
  scene.training_box = scene.frame.ToTraining(scene_box);
  scene.width = dataset.Width();
  scene.height = dataset.Height();
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (const View& view : dataset.views)
    if (view.camera.width() != scene.width || view.camera.height() != scene.height)
      throw InputError("view " + ViewFileStem(view.index) + ": image size differs from view 001's");
  // Views are prepared on threads of their own; their counts are summed in view order.
  scene.views.resize(dataset.views.size());
  std::vector<std::int64_t> targets(dataset.views.size()), outside(dataset.views.size());
  ParallelForEach(static_cast<std::int64_t>(dataset.views.size()), [&](std::int64_t v) {
    const View& view = dataset.views[v];
    TrainingView& tv = scene.views[v];
    tv.index = view.index;
    tv.camera = &view.camera;
    tv.depth = view.HasDepth() ? FloatImage(RayDistanceDepth(view.camera, view.depth) *
                                            static_cast<float>(scene.frame.scale))
                               : FloatImage::Constant(scene.height, scene.width, NAN);
    // A target the renderer cannot reach (its point outside the box: an outlier, a value
    // such as −1e30 meant as "none", or a box set apart from the data) is no target.
    for (int r = 0; r < scene.height; ++r) {
      for (int c = 0; c < scene.width; ++c) {
        float& d = tv.depth(r, c);
        if (std::isnan(d)) continue;
        ++targets[v];
        const Ray ray = view.camera.PixelCentreRay(c, r);
        const Eigen::Vector3d p = scene.frame.ToTraining(ray.origin) + double{d} * ray.direction;
        if (!scene.training_box.Contains(p)) {
          d = NAN;
          ++outside[v];
        }
      }
    }
    tv.confidence = view.HasDepth() ? view.confidence : FloatImage::Zero(scene.height, scene.width);
    for (const ByteImage& segment : view.segments) tv.segments.push_back(PrepareBseImage(segment));
    if (with_normal_targets && tv.HasBse()) {
      const Eigen::Matrix3d to_world = view.camera.R().transpose() * flip;
      tv.normal_target.resize(3 * static_cast<size_t>(scene.width) * scene.height);
      for (int r = 0; r < scene.height; ++r) {
        for (int c = 0; c < scene.width; ++c) {
          const float q[4] = {tv.segments[0](r, c), tv.segments[1](r, c), tv.segments[2](r, c),
                              tv.segments[3](r, c)};
          const Eigen::Vector3d n =
              to_world * SingleViewCameraNormal(q, dataset.manifest.segment_azimuths_deg);
          const size_t i = 3 * (static_cast<size_t>(r) * scene.width + c);
          for (int k = 0; k < 3; ++k) tv.normal_target[i + k] = static_cast<float>(n[k]);
        }
      }
    }
  });
  for (std::size_t v = 0; v < dataset.views.size(); ++v) {
    scene.depth_targets += targets[v];
    scene.depth_outside_box += outside[v];
  }
  // Under 1 % inside: the box is not where the data is.
  if (scene.depth_targets > 0 && scene.depth_outside_box > 0.99 * scene.depth_targets) {
    const auto& b = scene_box;
    throw InputError(fmt::format(
        "the scene box [{:.4g} {:.4g} {:.4g}]–[{:.4g} {:.4g} {:.4g}] holds {} of the {} coarse "
        "depth points of the views: it is not where the data is (check scene_box in "
        "scene.yaml, or leave it out to have it computed)",
        b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(), b.hi.y(), b.hi.z(),
        scene.depth_targets - scene.depth_outside_box, scene.depth_targets));
  }
  return scene;
}

std::vector<int> TrianglesSeen(const TrainingScene& scene, const RayCaster& surface, int stride) {
  const int H = (scene.height + stride - 1) / stride, W = (scene.width + stride - 1) / stride;
  std::vector<std::vector<int>> hits(scene.views.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t v = 0; v < static_cast<std::int64_t>(scene.views.size()); ++v)
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const RayHit hit =
            surface.Intersect(scene.PixelRay(static_cast<int>(v), c * stride, r * stride));
        if (hit.triangle >= 0) hits[v].push_back(hit.triangle);
      }
  std::vector<int> seen;
  for (const auto& h : hits) seen.insert(seen.end(), h.begin(), h.end());
  return seen;
}

}  // namespace semfield
