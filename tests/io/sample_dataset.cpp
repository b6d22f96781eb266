#include "sample_dataset.h"

#include <cmath>

#include "semfield/core/stage.h"

namespace semfield::testing {

Dataset MakeSampleDataset(const SampleOptions& o) {
  StagePlanOptions stage;
  stage.tilt_min_deg = -10;
  stage.tilt_max_deg = 10;
  stage.distance = 20;
  const std::vector<StagePose> poses = PlanStagePoses(stage);
  Dataset dataset;
  dataset.manifest.projection = o.projection;
  dataset.manifest.detector = o.detector;
  dataset.manifest.segment_azimuths_deg = DefaultSegmentAzimuthsDeg(o.detector);
  dataset.manifest.um_per_unit = 10.0;
  dataset.manifest.specimen = SpecimenClass::kTPL;
  const double pixel = 4.0 / o.width;
  for (int v = 0; v < o.views; ++v) {
    const StagePose& pose = poses[v];
    Eigen::Matrix3d K = OrthographicIntrinsics(pixel, o.width, o.height);
    if (o.projection == Projection::kPinhole) K(0, 0) = K(1, 1) = 20.0 / pixel;
    Camera camera(o.projection, K, pose.R, pose.t, o.width, o.height);
    FloatImage depth(o.height, o.width), conf(o.height, o.width);
    std::vector<ByteImage> segments(SegmentCount(o.detector), ByteImage(o.height, o.width));
    ByteImage se(o.height, o.width);
    for (int r = 0; r < o.height; ++r) {
      for (int c = 0; c < o.width; ++c) {
        const Ray ray = camera.PixelCentreRay(c, r);
        // Unit hemisphere on the plane z = 0.
        const double b = ray.origin.dot(ray.direction);
        const double disc = b * b - (ray.origin.squaredNorm() - 1.0);
        double t = -ray.origin.z() / ray.direction.z();
        Eigen::Vector3d normal(0, 0, 1);
        if (disc > 0 && ray.At(-b - std::sqrt(disc)).z() > 0) {
          t = -b - std::sqrt(disc);
          normal = ray.At(t).normalized();
        }
        const Eigen::Vector3d p = ray.At(t);
        depth(r, c) =
            (std::abs(p.x()) > 1.8) ? NAN : static_cast<float>(camera.WorldToCamera(p).z());
        conf(r, c) = std::isnan(depth(r, c)) ? 0.0f : 0.5f + 0.5f * static_cast<float>(normal.z());
        for (size_t q = 0; q < segments.size(); ++q) {
          const double phi = 2 * M_PI * q / segments.size();
          segments[q](r, c) = static_cast<std::uint8_t>(
              std::lround(120 + 80 * (normal.x() * std::cos(phi) + normal.y() * std::sin(phi))));
        }
        se(r, c) = static_cast<std::uint8_t>(std::lround(60 + 120 * (1 - normal.z())));
      }
    }
    dataset.views.push_back(View{v + 1, std::move(camera), std::move(depth), std::move(conf),
                                 std::move(segments),
                                 o.se ? std::optional<ByteImage>(se) : std::nullopt});
  }
  return dataset;
}

}  // namespace semfield::testing
