#pragma once
// Feature tracks across the views of a tilt series (for the coarse geometry's pose refinement):
// SIFT keypoints per view, matched between views whose viewing directions are close (within
// two tilt steps, which also links the x and y series through their shared untilted view),
// with Lowe's ratio test, then verified by RANSAC on the epipolar geometry (the affine
// fundamental matrix of orthographic views, the fundamental matrix of pinhole ones) and
// chained into tracks by union-find. Triangulated with the dataset's cameras.
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "semfield/core/camera.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct FeatureOptions {
  int max_features = 6000;  // per view, the strongest SIFT keypoints
  // SIFT's threshold on a keypoint's contrast, for images in [0, 1]. Lowe's 0.04 (OpenCV's
  // default) misses the faint texture of smooth specimens in SE images: 0.01 gives them 5–10
  // times the tracks and links every view of small images that 0.04 left apart (bench/README.md
  // "Coarse geometry: SIFT contrast"); the epipolar test and the robust adjustments take the
  // extra false matches.
  double contrast_threshold = 0.01;
  double ratio = 0.8;                // Lowe's ratio test
  double max_pair_angle_deg = 0;     // views matched when their axes differ by less; 0: 2.1 steps
  double ransac_threshold_px = 2.0;  // distance to the epipolar line
  int min_inliers = 20;              // a pair with fewer verified matches is dropped
  int ransac_iterations = 2000;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct Observation {
  int view = 0;           // 0-based index into dataset.views
  Eigen::Vector2d pixel;  // continuous pixel coordinates (centres at +0.5)
};

struct Track {
  std::vector<Observation> observations;            // at most one per view, at least two
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // triangulated, world
};

struct MatchedPair {
  int a = 0, b = 0;  // views
  int putative = 0, inliers = 0;
};

struct FeatureTracks {
  std::vector<Track> tracks;
  std::vector<MatchedPair> pairs;
  std::vector<int> keypoints;  // per view
};

// The grey image stereo and features work on, in [0, 1]: the SE image, else the mean of the
// BSE segments (their shading differs by segment; their mean is the total BSE signal).
cv::Mat MatchingImage(const View& view);

// Angle between two cameras' viewing directions, degrees.
double AxisAngleDeg(const Camera& a, const Camera& b);

// The pairs of views to match: axes within `max_angle_deg` (0: 2.1 × the median angle
// between a view and its nearest other view).
std::vector<std::pair<int, int>> NeighbourPairs(const Dataset& dataset, double max_angle_deg);

// Homogeneous epipolar constraint of two orthographic views: a·u' + b·v' + c·u + d·v + e = 0
// for (u, v) in the first and (u', v') in the second, from ≥ 4 matches by total least squares
// (Hartley & Zisserman, algorithm 14.1). Returns (a, b, c, d, e) with a² + b² + c² + d² = 1.
Eigen::Matrix<double, 5, 1> FitAffineFundamental(const std::vector<Eigen::Vector2d>& first,
                                                 const std::vector<Eigen::Vector2d>& second);
// Distance of the match to its epipolar lines (the larger of the two images').
double AffineEpipolarDistance(const Eigen::Matrix<double, 5, 1>& f, const Eigen::Vector2d& first,
                              const Eigen::Vector2d& second);

FeatureTracks MatchFeatureTracks(const Dataset& dataset, const FeatureOptions& options);

// The same over the given pairs of views, the tracks not triangulated (their points zero): for
// views whose cameras are not known yet.
FeatureTracks MatchTracks(const Dataset& dataset, const FeatureOptions& options,
                          const std::vector<std::pair<int, int>>& pairs);

// Least-squares intersection of the observations' pixel rays (orthographic or pinhole).
Eigen::Vector3d TriangulateTrack(const Dataset& dataset, const Track& track);
// Root mean square reprojection error of a track's point, pixels.
double TrackReprojectionError(const Dataset& dataset, const Track& track);

}  // namespace semfield
