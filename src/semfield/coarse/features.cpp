#include "semfield/coarse/features.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"

namespace semfield {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Join(int a, int b) { parent[Find(a)] = Find(b); }
};

struct ViewFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

// Verified matches of one pair: RANSAC on the epipolar geometry of the pair's projection.
std::vector<cv::DMatch> VerifyMatches(const std::vector<cv::DMatch>& putative,
                                      const ViewFeatures& a, const ViewFeatures& b,
                                      Projection projection, const FeatureOptions& options,
                                      std::uint64_t seed) {
  const int n = static_cast<int>(putative.size());
  if (n < std::max(options.min_inliers, 8)) return {};
  std::vector<Eigen::Vector2d> pa(n), pb(n);
  for (int i = 0; i < n; ++i) {
    const cv::Point2f& x = a.keypoints[putative[i].queryIdx].pt;
    const cv::Point2f& y = b.keypoints[putative[i].trainIdx].pt;
    // OpenCV's keypoints are at pixel-index coordinates; ours put centres at +0.5.
    pa[i] = Eigen::Vector2d(x.x + 0.5, x.y + 0.5);
    pb[i] = Eigen::Vector2d(y.x + 0.5, y.y + 0.5);
  }
  std::vector<char> inlier(n, 0);
  if (projection == Projection::kPinhole) {
    std::vector<cv::Point2f> xa(n), xb(n);
    for (int i = 0; i < n; ++i) {
      xa[i] = cv::Point2f(static_cast<float>(pa[i].x()), static_cast<float>(pa[i].y()));
      xb[i] = cv::Point2f(static_cast<float>(pb[i].x()), static_cast<float>(pb[i].y()));
    }
    cv::Mat mask;
    cv::setRNGSeed(static_cast<int>(seed));
    const cv::Mat F = cv::findFundamentalMat(xa, xb, cv::FM_RANSAC, options.ransac_threshold_px,
                                             0.999, options.ransac_iterations, mask);
    if (F.empty()) return {};
    for (int i = 0; i < n; ++i) inlier[i] = mask.at<std::uint8_t>(i) != 0;
  } else {
    std::mt19937_64 random(seed);
    std::uniform_int_distribution<int> pick(0, n - 1);
    int best = 0;
    Eigen::Matrix<double, 5, 1> best_f;
    std::vector<Eigen::Vector2d> sa(4), sb(4);
    for (int it = 0; it < options.ransac_iterations; ++it) {
      for (int k = 0; k < 4; ++k) {
        const int i = pick(random);
        sa[k] = pa[i];
        sb[k] = pb[i];
      }
      const Eigen::Matrix<double, 5, 1> f = FitAffineFundamental(sa, sb);
      int count = 0;
      for (int i = 0; i < n; ++i)
        count += AffineEpipolarDistance(f, pa[i], pb[i]) < options.ransac_threshold_px;
      if (count > best) {
        best = count;
        best_f = f;
      }
    }
    if (best < 4) return {};
    // Refit on the inliers, then take the inliers of the refit.
    std::vector<Eigen::Vector2d> ia, ib;
    for (int i = 0; i < n; ++i)
      if (AffineEpipolarDistance(best_f, pa[i], pb[i]) < options.ransac_threshold_px) {
        ia.push_back(pa[i]);
        ib.push_back(pb[i]);
      }
    const Eigen::Matrix<double, 5, 1> f = FitAffineFundamental(ia, ib);
    for (int i = 0; i < n; ++i)
      inlier[i] = AffineEpipolarDistance(f, pa[i], pb[i]) < options.ransac_threshold_px;
  }
  std::vector<cv::DMatch> verified;
  for (int i = 0; i < n; ++i)
    if (inlier[i]) verified.push_back(putative[i]);
  if (static_cast<int>(verified.size()) < options.min_inliers) return {};
  return verified;
}

}  // namespace

double AxisAngleDeg(const Camera& a, const Camera& b) {
  return std::acos(std::clamp(a.ViewDirection().normalized().dot(b.ViewDirection().normalized()),
                              -1.0, 1.0)) *
         180 / std::numbers::pi;
}

void FeatureOptions::Check(std::string_view prefix) const {
  const std::string p(prefix);
  if (max_features < 50) ThrowSettingError(p + "max_features", "must be >= 50");
  if (!(contrast_threshold > 0 && contrast_threshold < 1))
    ThrowSettingError(p + "contrast_threshold", "must be in (0, 1)");
  if (!(ratio > 0 && ratio < 1)) ThrowSettingError(p + "ratio", "must be in (0, 1)");
  if (!(max_pair_angle_deg >= 0 && max_pair_angle_deg < 90))
    ThrowSettingError(p + "max_pair_angle_deg", "must be in [0, 90)");
  if (!(ransac_threshold_px > 0)) ThrowSettingError(p + "ransac_threshold_px", "must be > 0");
  if (min_inliers < 8) ThrowSettingError(p + "min_inliers", "must be >= 8");
  if (ransac_iterations < 10) ThrowSettingError(p + "ransac_iterations", "must be >= 10");
}

cv::Mat MatchingImage(const View& view) {
  cv::Mat out;
  if (view.se) {
    cv::Mat(static_cast<int>(view.se->rows()), static_cast<int>(view.se->cols()), CV_8U,
            const_cast<std::uint8_t*>(view.se->data()))
        .convertTo(out, CV_32F, 1.0 / 255);
    return out;
  }
  if (view.segments.empty()) return out;
  out = cv::Mat::zeros(static_cast<int>(view.segments[0].rows()),
                       static_cast<int>(view.segments[0].cols()), CV_32F);
  for (const ByteImage& s : view.segments) {
    cv::Mat f;
    cv::Mat(static_cast<int>(s.rows()), static_cast<int>(s.cols()), CV_8U,
            const_cast<std::uint8_t*>(s.data()))
        .convertTo(f, CV_32F, 1.0 / (255.0 * view.segments.size()));
    out += f;
  }
  return out;
}

std::vector<std::pair<int, int>> NeighbourPairs(const Dataset& dataset, double max_angle_deg) {
  const int n = static_cast<int>(dataset.views.size());
  if (max_angle_deg <= 0) {
    std::vector<double> nearest;
    for (int a = 0; a < n; ++a) {
      double best = 180;
      for (int b = 0; b < n; ++b)
        if (b != a)
          best = std::min(best, AxisAngleDeg(dataset.views[a].camera, dataset.views[b].camera));
      nearest.push_back(best);
    }
    if (nearest.empty()) return {};
    std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
    max_angle_deg = 2.1 * std::max(nearest[nearest.size() / 2], 0.5);
  }
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      if (AxisAngleDeg(dataset.views[a].camera, dataset.views[b].camera) <= max_angle_deg)
        pairs.emplace_back(a, b);
  return pairs;
}

Eigen::Matrix<double, 5, 1> FitAffineFundamental(const std::vector<Eigen::Vector2d>& first,
                                                 const std::vector<Eigen::Vector2d>& second) {
  const int n = static_cast<int>(first.size());
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  for (int i = 0; i < n; ++i)
    mean += Eigen::Vector4d(second[i].x(), second[i].y(), first[i].x(), first[i].y());
  mean /= n;
  Eigen::MatrixXd A(n, 4);
  for (int i = 0; i < n; ++i)
    A.row(i) =
        Eigen::Vector4d(second[i].x(), second[i].y(), first[i].x(), first[i].y()).transpose() -
        mean.transpose();
  // The normal of the hyperplane through the centroid: the smallest right singular vector.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d normal = svd.matrixV().col(3);
  Eigen::Matrix<double, 5, 1> f;
  f << normal, -normal.dot(mean);
  return f / f.head<4>().norm();
}

double AffineEpipolarDistance(const Eigen::Matrix<double, 5, 1>& f, const Eigen::Vector2d& first,
                              const Eigen::Vector2d& second) {
  const double r =
      std::abs(f[0] * second.x() + f[1] * second.y() + f[2] * first.x() + f[3] * first.y() + f[4]);
  const double in_second = std::hypot(f[0], f[1]), in_first = std::hypot(f[2], f[3]);
  return r / std::max(std::min(in_second, in_first), 1e-12);
}

Eigen::Vector3d TriangulateTrack(const Dataset& dataset, const Track& track) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Observation& o : track.observations) {
    const Ray ray = dataset.views[o.view].camera.PixelRay(o.pixel.x(), o.pixel.y());
    const Eigen::Matrix3d P =
        Eigen::Matrix3d::Identity() - ray.direction * ray.direction.transpose();
    A += P;
    b += P * ray.origin;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(A);
  if (!(eigen.eigenvalues()[0] > 1e-8 * eigen.eigenvalues()[2]))
    return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return A.ldlt().solve(b);
}

double TrackReprojectionError(const Dataset& dataset, const Track& track) {
  double sum = 0;
  for (const Observation& o : track.observations) {
    const Eigen::Vector3d p = dataset.views[o.view].camera.Project(track.point);
    sum += (p.head<2>() - o.pixel).squaredNorm();
  }
  return std::sqrt(sum / track.observations.size());
}

FeatureTracks MatchFeatureTracks(const Dataset& dataset, const FeatureOptions& options) {
  FeatureTracks out =
      MatchTracks(dataset, options, NeighbourPairs(dataset, options.max_pair_angle_deg));
  for (Track& track : out.tracks) track.point = TriangulateTrack(dataset, track);
  std::erase_if(out.tracks, [](const Track& track) { return !track.point.allFinite(); });
  return out;
}

FeatureTracks MatchTracks(const Dataset& dataset, const FeatureOptions& options,
                          const std::vector<std::pair<int, int>>& pairs) {
  options.Check("features.");
  const int n = static_cast<int>(dataset.views.size());
  std::vector<ViewFeatures> features(n);
  FeatureTracks out;
  out.keypoints.assign(n, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int v = 0; v < n; ++v) {
    const cv::Mat image = MatchingImage(dataset.views[v]);
    if (image.empty()) continue;
    cv::Mat bytes;
    image.convertTo(bytes, CV_8U, 255);
    cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options.max_features, 3, options.contrast_threshold);
    sift->detectAndCompute(bytes, cv::noArray(), features[v].keypoints, features[v].descriptors);
    out.keypoints[v] = static_cast<int>(features[v].keypoints.size());
  }
  std::vector<std::vector<cv::DMatch>> verified(pairs.size());
  out.pairs.resize(pairs.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int p = 0; p < static_cast<int>(pairs.size()); ++p) {
    const auto [a, b] = pairs[p];
    out.pairs[p].a = a;
    out.pairs[p].b = b;
    if (features[a].descriptors.rows < 2 || features[b].descriptors.rows < 2) continue;
    cv::FlannBasedMatcher matcher;
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(features[a].descriptors, features[b].descriptors, knn, 2);
    std::vector<cv::DMatch> putative;
    for (const auto& m : knn)
      if (m.size() == 2 && m[0].distance < options.ratio * m[1].distance) putative.push_back(m[0]);
    out.pairs[p].putative = static_cast<int>(putative.size());
    verified[p] = VerifyMatches(putative, features[a], features[b],
                                dataset.views[a].camera.projection(), options, 1000003ull * p + 17);
    out.pairs[p].inliers = static_cast<int>(verified[p].size());
  }

  // Tracks: connected keypoints across the verified matches.
  std::vector<int> offset(n + 1, 0);
  for (int v = 0; v < n; ++v) offset[v + 1] = offset[v] + out.keypoints[v];
  UnionFind sets(offset[n]);
  for (std::size_t p = 0; p < pairs.size(); ++p)
    for (const cv::DMatch& m : verified[p])
      sets.Join(offset[pairs[p].first] + m.queryIdx, offset[pairs[p].second] + m.trainIdx);
  std::map<int, std::vector<int>> members;
  for (std::size_t p = 0; p < pairs.size(); ++p)
    for (const cv::DMatch& m : verified[p])
      for (const int node :
           {offset[pairs[p].first] + m.queryIdx, offset[pairs[p].second] + m.trainIdx})
        members[sets.Find(node)].push_back(node);
  for (auto& [root, nodes] : members) {
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    Track track;
    bool consistent = true;
    for (const int node : nodes) {
      const int v =
          static_cast<int>(std::upper_bound(offset.begin(), offset.end(), node) - offset.begin()) -
          1;
      // Two keypoints of one view in a track: a wrong match somewhere; drop the track.
      if (!track.observations.empty() && track.observations.back().view == v) consistent = false;
      const cv::Point2f& pt = features[v].keypoints[node - offset[v]].pt;
      track.observations.push_back({v, Eigen::Vector2d(pt.x + 0.5, pt.y + 0.5)});
    }
    if (!consistent || track.observations.size() < 2) continue;
    out.tracks.push_back(std::move(track));
  }
  return out;
}

}  // namespace semfield
