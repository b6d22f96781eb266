#include "semfield/coarse/stereo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/LU>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/coarse/features.h"
#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The homography through four point correspondences (exact; DLT with h33 = 1).
Eigen::Matrix3d HomographyFrom(const Eigen::Vector2d (&from)[4], const Eigen::Vector2d (&to)[4]) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int k = 0; k < 4; ++k) {
    const double x = from[k].x(), y = from[k].y(), u = to[k].x(), v = to[k].y();
    A.row(2 * k) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * k + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b[2 * k] = u;
    b[2 * k + 1] = v;
  }
  const Eigen::Matrix<double, 8, 1> h = A.partialPivLu().solve(b);
  Eigen::Matrix3d H;
  H << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1;
  return H;
}

// Reference pixel index (at the working scale) → neighbour pixel index, for the plane of
// z-depth z in the reference: through continuous full-resolution coordinates.
Eigen::Matrix3d PlaneWarp(const Camera& reference, const Camera& neighbour, double z,
                          int downsample) {
  const double w = reference.width(), h = reference.height();
  const Eigen::Vector2d corners[4] = {{0, 0}, {w, 0}, {0, h}, {w, h}};
  Eigen::Vector2d mapped[4];
  for (int k = 0; k < 4; ++k)
    mapped[k] =
        neighbour.Project(reference.BackProject(corners[k].x(), corners[k].y(), z)).head<2>();
  const Eigen::Matrix3d H = HomographyFrom(corners, mapped);
  const double d = downsample;
  Eigen::Matrix3d to_full, to_index;  // index → full continuous; full continuous → index
  to_full << d, 0, 0.5 * d, 0, d, 0.5 * d, 0, 0, 1;
  to_index << 1 / d, 0, -0.5, 0, 1 / d, -0.5, 0, 0, 1;
  return to_index * H * to_full;
}

cv::Mat Box(const cv::Mat& image, int window) {
  cv::Mat out;
  cv::boxFilter(image, out, CV_32F, cv::Size(window, window), cv::Point(-1, -1), true,
                cv::BORDER_REFLECT);
  return out;
}

// Parallax, in full-resolution pixels per unit of z-depth, of the widest neighbour.
double ParallaxRate(const Camera& reference, const std::vector<const Camera*>& neighbours,
                    double z) {
  const double u = 0.5 * reference.width(), v = 0.5 * reference.height();
  const Eigen::Vector3d a = reference.BackProject(u, v, z), b = reference.BackProject(u, v, z + 1);
  double rate = 0;
  for (const Camera* n : neighbours)
    rate = std::max(rate, (n->Project(b).head<2>() - n->Project(a).head<2>()).norm());
  return rate;
}

struct SweepInput {
  const Camera* camera = nullptr;
  cv::Mat image;  // at the working scale, [0, 1]
};

StereoDepth SweepView(int r, const std::vector<SweepInput>& inputs, const DepthRange& range,
                      const std::vector<int>& neighbours, const StereoOptions& options) {
  StereoDepth out;
  out.neighbours = neighbours;
  const Camera& camera = *inputs[r].camera;
  const cv::Mat& I = inputs[r].image;
  const int rows = I.rows, cols = I.cols, window = options.window;
  std::vector<const Camera*> others;
  for (int n : neighbours) others.push_back(inputs[n].camera);
  if (others.empty() || !(range.far > range.near)) return out;
  const double rate = ParallaxRate(camera, others, 0.5 * (range.near + range.far));
  if (!(rate > 0)) return out;
  double step = options.plane_step_px * options.downsample / rate;
  const double near = range.near - 2 * step, far = range.far + 2 * step;
  int planes = static_cast<int>(std::ceil((far - near) / step)) + 1;
  if (planes > options.max_planes) {
    planes = options.max_planes;
    step = (far - near) / (planes - 1);
  }
  out.planes = planes;
  out.plane_step = step;

  const cv::Mat mI = Box(I, window);
  cv::Mat varI = Box(I.mul(I), window) - mI.mul(mI);
  const std::size_t count = static_cast<std::size_t>(rows) * cols;
  std::vector<float> best(count, -2.f), second(count, -2.f), before(count, -2.f),
      after(count, -2.f), previous(count, -2.f), pooled(count);
  std::vector<int> best_plane(count, -1);
  const int k = static_cast<int>(neighbours.size());
  std::vector<std::vector<float>> scores(k, std::vector<float>(count));
  const double margin = window / 2 + 1;
  for (int plane = 0; plane < planes; ++plane) {
    const double z = near + plane * step;
    for (int j = 0; j < k; ++j) {
      const Eigen::Matrix3d M =
          PlaneWarp(camera, *inputs[neighbours[j]].camera, z, options.downsample);
      const cv::Mat& J = inputs[neighbours[j]].image;
      cv::Mat map(3, 3, CV_64F);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) map.at<double>(a, b) = M(a, b);
      cv::Mat Jw;
      cv::warpPerspective(J, Jw, map, I.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                          cv::BORDER_CONSTANT, 0);
      const cv::Mat mJ = Box(Jw, window), mJJ = Box(Jw.mul(Jw), window),
                    mIJ = Box(I.mul(Jw), window);
      std::vector<float>& s = scores[j];
      const double jw = J.cols - margin, jh = J.rows - margin;
      for (int y = 0; y < rows; ++y) {
        const float* pI = mI.ptr<float>(y);
        const float* pV = varI.ptr<float>(y);
        const float* pJ = mJ.ptr<float>(y);
        const float* pJJ = mJJ.ptr<float>(y);
        const float* pIJ = mIJ.ptr<float>(y);
        for (int x = 0; x < cols; ++x) {
          const double w = M(2, 0) * x + M(2, 1) * y + M(2, 2);
          const double u = (M(0, 0) * x + M(0, 1) * y + M(0, 2)) / w;
          const double v = (M(1, 0) * x + M(1, 1) * y + M(1, 2)) / w;
          const float varJ = pJJ[x] - pJ[x] * pJ[x];
          float zncc = kNaN;
          if (u >= margin && v >= margin && u < jw && v < jh && pV[x] > 1e-6f && varJ > 1e-6f)
            zncc = (pIJ[x] - pI[x] * pJ[x]) / std::sqrt(pV[x] * varJ);
          s[static_cast<std::size_t>(y) * cols + x] = zncc;
        }
      }
    }
    // Pool the neighbours, leaving out the worst of three or more; track the best plane.
    for (std::size_t i = 0; i < count; ++i) {
      float sum = 0, worst = 2;
      int valid = 0;
      for (int j = 0; j < k; ++j) {
        const float v = scores[j][i];
        if (v == v) {
          sum += v;
          worst = std::min(worst, v);
          ++valid;
        }
      }
      const float s = valid == 0 ? -1.f : valid >= 3 ? (sum - worst) / (valid - 1) : sum / valid;
      if (best_plane[i] == plane - 1) after[i] = s;
      if (s > best[i]) {
        if (best_plane[i] >= 0 && plane - best_plane[i] >= 3)
          second[i] = std::max(second[i], best[i]);
        best[i] = s;
        best_plane[i] = plane;
        before[i] = previous[i];
        after[i] = -2.f;
      } else if (plane - best_plane[i] >= 3) {
        second[i] = std::max(second[i], s);
      }
      previous[i] = s;
    }
  }
  out.depth = FloatImage::Constant(rows, cols, kNaN);
  out.confidence = FloatImage::Zero(rows, cols);
  for (std::size_t i = 0; i < count; ++i) {
    const int p = best_plane[i];
    if (p <= 0 || p >= planes - 1 || best[i] < options.min_score) continue;
    const double ratio = (1.0 - second[i]) / std::max(1.0 - best[i], 1e-3);
    if (ratio < options.min_peak_ratio) continue;
    const double a = before[i], b = best[i], c = after[i];
    const double curvature = a - 2 * b + c;
    const double offset = curvature < 0 ? std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5) : 0.0;
    out.depth.data()[i] = static_cast<float>(near + (p + offset) * step);
    out.confidence.data()[i] = static_cast<float>(std::clamp<double>(best[i], 0, 1) *
                                                  std::clamp((ratio - 1) / 0.5, 0.0, 1.0));
  }
  return out;
}

}  // namespace

void StereoOptions::Check(std::string_view prefix) const {
  const std::string p(prefix);
  if (neighbours < 1 || neighbours > 12) ThrowSettingError(p + "neighbours", "must be 1..12");
  if (!(max_neighbour_angle_deg > 0 && max_neighbour_angle_deg < 90))
    ThrowSettingError(p + "max_neighbour_angle_deg", "must be in (0, 90)");
  if (window < 3 || window > 31 || window % 2 == 0)
    ThrowSettingError(p + "window", "must be odd, 3..31");
  if (!(plane_step_px > 0.05 && plane_step_px <= 5))
    ThrowSettingError(p + "plane_step_px", "must be in (0.05, 5]");
  if (max_planes < 8) ThrowSettingError(p + "max_planes", "must be >= 8");
  if (!(min_score >= -1 && min_score < 1)) ThrowSettingError(p + "min_score", "must be in [-1, 1)");
  if (!(min_peak_ratio >= 1)) ThrowSettingError(p + "min_peak_ratio", "must be >= 1");
  if (min_consistent < 0) ThrowSettingError(p + "min_consistent", "must be >= 0");
  if (!(consistency_steps > 0)) ThrowSettingError(p + "consistency_steps", "must be > 0");
  if (downsample != 0 && downsample != 1 && downsample != 2 && downsample != 4)
    ThrowSettingError(p + "downsample", "must be 1, 2 or 4 (0: automatic)");
}

int StereoOptions::DownsampleFor(int width) const {
  if (downsample > 0) return downsample;
  int factor = 1;
  while (factor < 4 && width / (2 * factor) >= kAutomaticWidth) factor *= 2;
  return factor;
}

std::vector<int> StereoNeighbours(const Dataset& dataset, int reference, int count,
                                  double max_angle_deg) {
  std::vector<std::pair<double, int>> near;
  std::pair<double, int> nearest{std::numeric_limits<double>::infinity(), -1};
  for (int v = 0; v < static_cast<int>(dataset.views.size()); ++v) {
    if (v == reference || !dataset.views[v].HasImages()) continue;
    const double angle = AxisAngleDeg(dataset.views[reference].camera, dataset.views[v].camera);
    // (Nearly) the same direction gives no parallax.
    if (angle <= 0.5) continue;
    if (angle <= max_angle_deg) near.emplace_back(angle, v);
    nearest = std::min(nearest, std::pair{angle, v});
  }
  if (near.empty() && nearest.first <= 2 * max_angle_deg) return {nearest.second};
  // Depth precision grows with the angle and the overlap shrinks: prefer views about two
  // thirds of the largest angle away.
  const double preferred = 2.0 / 3.0 * max_angle_deg;
  std::sort(near.begin(), near.end(), [&](const auto& a, const auto& b) {
    return std::abs(a.first - preferred) < std::abs(b.first - preferred);
  });
  std::vector<int> out;
  for (std::size_t i = 0; i < near.size() && static_cast<int>(i) < count; ++i)
    out.push_back(near[i].second);
  return out;
}

DepthRange SweepRange(const Camera& camera, const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> inside, all;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d q = camera.Project(p);
    if (!q.allFinite()) continue;
    all.push_back(q.z());
    if (q.x() >= 0 && q.y() >= 0 && q.x() < camera.width() && q.y() < camera.height())
      inside.push_back(q.z());
  }
  std::vector<double>& z = inside.size() >= 20 ? inside : all;
  if (z.empty()) return {};
  std::sort(z.begin(), z.end());
  const double lo = z[static_cast<std::size_t>(0.02 * (z.size() - 1))];
  const double hi = z[static_cast<std::size_t>(0.98 * (z.size() - 1))];
  // At least a few pixels' footprint either way: a flat scene still needs planes to compare.
  const double footprint =
      (camera.projection() == Projection::kPinhole ? std::abs(hi) : 1.0) / camera.K()(0, 0);
  const double widen = std::max(0.1 * (hi - lo), 8 * footprint);
  return {lo - widen, hi + widen};
}

std::vector<StereoDepth> SweepDepth(const Dataset& dataset, const std::vector<DepthRange>& ranges,
                                    const StereoOptions& given) {
  given.Check("stereo.");
  StereoOptions options = given;
  options.downsample = given.DownsampleFor(dataset.Width());
  const int n = static_cast<int>(dataset.views.size());
  if (static_cast<int>(ranges.size()) != n)
    throw std::logic_error("SweepDepth: one depth range per view");
  std::vector<SweepInput> inputs(n);
  for (int v = 0; v < n; ++v) {
    inputs[v].camera = &dataset.views[v].camera;
    if (!dataset.views[v].HasImages()) continue;
    const cv::Mat full = MatchingImage(dataset.views[v]);
    if (options.downsample == 1) {
      inputs[v].image = full;
    } else {
      cv::resize(full, inputs[v].image,
                 cv::Size(full.cols / options.downsample, full.rows / options.downsample), 0, 0,
                 cv::INTER_AREA);
    }
  }
  std::vector<StereoDepth> out(n);
  const int cv_threads = cv::getNumThreads();
  cv::setNumThreads(1);  // parallel over views instead
#pragma omp parallel for schedule(dynamic, 1)
  for (int v = 0; v < n; ++v) {
    if (inputs[v].image.empty()) continue;
    const std::vector<int> neighbours =
        StereoNeighbours(dataset, v, options.neighbours, options.max_neighbour_angle_deg);
    out[v] = SweepView(v, inputs, ranges[v], neighbours, options);
    if (options.downsample > 1 && out[v].depth.size() > 0) {
      // Nearest sample back to full resolution.
      const Camera& c = dataset.views[v].camera;
      FloatImage depth(c.height(), c.width()), confidence(c.height(), c.width());
      const int d = options.downsample;
      for (int r = 0; r < c.height(); ++r)
        for (int col = 0; col < c.width(); ++col) {
          const int rl = std::min<int>(r / d, out[v].depth.rows() - 1);
          const int cl = std::min<int>(col / d, out[v].depth.cols() - 1);
          depth(r, col) = out[v].depth(rl, cl);
          confidence(r, col) = out[v].confidence(rl, cl);
        }
      out[v].depth = std::move(depth);
      out[v].confidence = std::move(confidence);
    }
  }
  cv::setNumThreads(cv_threads);

  // Geometric consistency: a depth stands if enough neighbours' depth maps see the same point.
  std::vector<FloatImage> raw(n);
  for (int v = 0; v < n; ++v) raw[v] = out[v].depth;
#pragma omp parallel for schedule(dynamic, 1)
  for (int v = 0; v < n; ++v) {
    StereoDepth& s = out[v];
    if (s.depth.size() == 0) continue;
    const Camera& camera = dataset.views[v].camera;
    const int needed = std::min<int>(options.min_consistent, static_cast<int>(s.neighbours.size()));
    for (int r = 0; r < s.depth.rows(); ++r)
      for (int c = 0; c < s.depth.cols(); ++c) {
        const float z = raw[v](r, c);
        if (!(z == z)) continue;
        const Eigen::Vector3d X = camera.BackProject(c + 0.5, r + 0.5, z);
        int agree = 0;
        for (int m : s.neighbours) {
          if (raw[m].size() == 0) continue;
          const Eigen::Vector3d p = dataset.views[m].camera.Project(X);
          const int pc = static_cast<int>(std::floor(p.x())),
                    pr = static_cast<int>(std::floor(p.y()));
          if (pc < 0 || pr < 0 || pc >= raw[m].cols() || pr >= raw[m].rows()) continue;
          const float zm = raw[m](pr, pc);
          const double tolerance =
              options.consistency_steps * std::max(s.plane_step, out[m].plane_step);
          agree += zm == zm && std::abs(zm - p.z()) < tolerance;
        }
        if (agree < needed) {
          s.depth(r, c) = kNaN;
          s.confidence(r, c) = 0;
        } else if (!s.neighbours.empty()) {
          s.confidence(r, c) *= static_cast<float>(agree) / s.neighbours.size();
        }
      }
  }
  return out;
}

}  // namespace semfield
