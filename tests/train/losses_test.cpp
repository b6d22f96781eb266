#include "semfield/train/losses.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace semfield {
namespace {

// Central difference of f with respect to x (a float or double held by reference).
template <typename T, typename F>
double Central(T& x, F&& f, double h) {
  const T x0 = x;
  x = static_cast<T>(x0 + h);
  const double up = f();
  x = static_cast<T>(x0 - h);
  const double down = f();
  x = x0;
  return (up - down) / (2 * h);
}

TEST(Losses, DepthIsConfidenceWeightedL1OverValidRays) {
  const std::vector<float> rendered = {1.0f, 2.0f, 3.0f, 4.0f};
  const std::vector<float> target = {1.5f, NAN, 2.0f, 4.5f};
  const std::vector<float> conf = {1.0f, 1.0f, 0.0f, 0.5f};
  std::vector<float> d(4);
  const double loss = DepthLoss(rendered, target, conf, 2.0, d);
  EXPECT_NEAR(loss, (1.0 * 0.5 + 0.01 * 1.0 + 0.505 * 0.5) / 3, 1e-7);
  EXPECT_NEAR(d[0], -2.0 * 1.0 / 3, 1e-6);
  EXPECT_EQ(d[1], 0.0f);
  EXPECT_NEAR(d[2], 2.0 * 0.01 / 3, 1e-6);
}

// A silhouette: a ray aimed at a grazing side (coarse conf 0.1) that renders a frontal surface
// behind it, a ray aimed at that frontal surface (conf 0.9) that renders the grazing side in
// front of it, a ray that rendered nothing, and a ray whose target (conf 0.1) lies deep behind
// the frontal surface it renders: coarse noise, which only kCoarseOrRendered trusts.
TEST(Losses, DepthConfidenceModes) {
  const std::vector<float> coarse = {0.1f, 0.9f, 0.2f, 0.1f};
  const std::vector<float> target = {4.0f, 4.5f, 4.2f, 6.0f};
  const std::vector<float> rendered_depth = {4.5f, 4.0f, 0.0f, 4.5f};
  const Eigen::Vector3d down(0, 0, -1);
  const std::vector<Ray> rays = {
      {{0, 0, 5}, down}, {{1, 0, 5}, down}, {{2, 0, 5}, down}, {{3, 0, 5}, down}};
  const Eigen::Vector3d frontal(0, 0.6, 0.8);
  const std::vector<Eigen::Vector3d> rendered = {
      frontal, {std::sin(1.4), 0, std::cos(1.4)}, Eigen::Vector3d::Zero(), frontal};
  std::vector<float> conf(4);
  auto confidences = [&](DepthConfidence mode) {
    DepthConfidences(mode, coarse, target, rendered_depth, rendered, rays, conf);
    return conf;
  };
  EXPECT_EQ(confidences(DepthConfidence::kCoarse), coarse);
  confidences(DepthConfidence::kCoarseOrRendered);
  EXPECT_NEAR(conf[0], 0.8, 1e-6);  // |n̂·d| of the frontal surface it rendered
  EXPECT_NEAR(conf[1], 0.9, 1e-6);  // the coarse conf, larger than cos 1.4 = 0.17
  EXPECT_NEAR(conf[2], 0.2, 1e-6);  // nothing rendered: the coarse conf
  EXPECT_NEAR(conf[3], 0.8, 1e-6);  // the frontal surface's, though the target asks to carve
  confidences(DepthConfidence::kCoarseOrRenderedBehind);
  EXPECT_NEAR(conf[0], 0.8, 1e-6);  // rendered beyond the target: raised
  EXPECT_NEAR(conf[1], 0.9, 1e-6);
  EXPECT_NEAR(conf[2], 0.2, 1e-6);
  EXPECT_NEAR(conf[3], 0.1, 1e-6);  // rendered in front of the target: the coarse conf
  EXPECT_EQ(confidences(DepthConfidence::kNone), std::vector<float>(4, 1.0f));
}

TEST(Losses, NormalTargetIsMeanL1OverRaysWithATarget) {
  std::vector<Eigen::Vector3d> rendered = {{0.0, 0.6, 0.8}, {1.0, 0.0, 0.0}, {0.3, -0.4, 0.866}};
  const std::vector<float> target = {0.1f, 0.5f, 0.7f, NAN, NAN, NAN, 0.0f, 0.0f, 1.0f};
  std::vector<float> d(9, 7.0f);
  const double loss = NormalTargetLoss(rendered, target, 3.0, d);
  // Two rays with a target: (0.1 + 0.1 + 0.1) and (0.3 + 0.4 + 0.134), halved.
  EXPECT_NEAR(loss, (0.3 + 0.3 + 0.4 + (1.0 - 0.866)) / 2, 1e-6);
  for (int k = 3; k < 6; ++k) EXPECT_EQ(d[k], 0.0f);  // no target: no gradient
  // Away from the kinks of |·| the gradient is the central difference of weight × loss.
  for (int r : {0, 2})
    for (int k = 0; k < 3; ++k) {
      std::vector<float> scratch(9);
      const double numeric = Central(
          rendered[r][k], [&] { return 3.0 * NormalTargetLoss(rendered, target, 3.0, scratch); },
          1e-4);
      EXPECT_NEAR(d[3 * r + k], numeric, 1e-4) << "ray " << r << " axis " << k;
    }
}

TEST(Losses, EikonalAndSparsityGradients) {
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0, 1);
  std::vector<float> g(30), f(10);
  for (auto& v : g) v = n(rng);
  for (auto& v : f) v = n(rng);
  std::vector<float> dg(30, 0.0f), df(10, 0.0f), scratch_g(30), scratch_f(10);
  EikonalLoss(g, 0.7, dg);
  SparsityLoss(f, 0.3, df);
  for (int i = 0; i < 30; ++i) {
    const double fd = Central(
        g[i], [&] { return 0.7 * EikonalLoss(g, 1.0, scratch_g); }, 1e-3);
    EXPECT_NEAR(dg[i], fd, 1e-3 * (1 + std::abs(fd)));
  }
  for (int i = 0; i < 10; ++i) {
    const double fd = Central(
        f[i], [&] { return 0.3 * SparsityLoss(f, 1.0, scratch_f); }, 1e-3);
    EXPECT_NEAR(df[i], fd, 1e-3 * (1 + std::abs(fd)));
  }
  // (‖g‖ − 1)² of unit gradients is 0; exp(−|0|) = 1.
  EXPECT_NEAR(EikonalLoss(std::vector<float>{0.6f, 0.8f, 0.0f}, 1.0, scratch_g), 0.0, 1e-12);
  EXPECT_NEAR(SparsityLoss(std::vector<float>{0.0f}, 1.0, scratch_f), 1.0, 1e-12);
}

TEST(Losses, RegularizerIsTheSumOfUnbiasedVariances) {
  BseParameters p = BseParameters::Initial(4);
  p.d = {0.1, 0.2, 0.3, 0.4};
  p.c = {0.5, 0.5, 0.5, 0.9};
  p.e = {0.2, 0.2, 0.2, 0.2};
  BseParameters d = BseParameters::Initial(4);
  d.c.assign(4, 0);
  const double loss = BseRegularizer(p, 1.0, d);
  EXPECT_NEAR(loss, 0.05 / 3 + 0.12 / 3, 1e-12);  // Var(d) = 0.0166…, Var(c) = 0.04
  EXPECT_NEAR(d.d[0], 2 * (0.1 - 0.25) / 3, 1e-12);
  EXPECT_NEAR(d.c[3], 2 * (0.9 - 0.6) / 3, 1e-12);
  EXPECT_NEAR(d.e[1], 0.0, 1e-12);
}

TEST(Losses, BseGradientsMatchCentralDifferences) {
  const BseForwardModel model({-65, 205, 115, 25});
  BseParameters params = BseParameters::Initial(4);
  params.c = {0.1, 0.12, 0.09, 0.11};
  params.d = {0.3, 0.25, 0.35, 0.28};
  params.e = {0.5, 0.45, 0.55, 0.5};
  params.p = {0.1, -0.05, 0.02, 0.01};
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> normals;
  std::vector<float> observed;
  for (int r = 0; r < 40; ++r) {
    // Normals within ~45° of the view axis (world direction of camera −z in the §6 frame).
    const Eigen::Vector3d towards_detector = -R.row(2).transpose();
    normals.push_back(
        (towards_detector + 0.5 * Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized());
    for (int i = 0; i < 4; ++i) observed.push_back(static_cast<float>(0.5 + 0.2 * n(rng)));
  }
  auto make_rays = [&] {
    std::vector<BseRay> rays;
    for (int r = 0; r < 40; ++r) rays.push_back({normals[r], &R, observed.data() + 4 * r});
    return rays;
  };
  for (const bool mask : {false, true}) {
    BseLossOptions options;
    options.shadow_mask = mask;
    options.shadow_alpha = 1.0;
    std::vector<float> d_normal(120);
    BseParameters d = params;
    d.c.assign(4, 0), d.d.assign(4, 0), d.e.assign(4, 0), d.p = {0, 0, 0, 0};
    const auto result = BseLoss(make_rays(), model, params, options, 1.0, d_normal, d);
    EXPECT_GT(result.kept, 40);
    if (mask) EXPECT_LT(result.kept, result.total);
    std::vector<float> scratch(120);
    auto loss = [&] {
      BseParameters unused = d;
      return BseLoss(make_rays(), model, params, options, 1.0, scratch, unused).loss;
    };
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(d.c[i], Central(params.c[i], loss, 1e-7), 1e-6);
      EXPECT_NEAR(d.e[i], Central(params.e[i], loss, 1e-7), 1e-6);
      if (!mask) EXPECT_NEAR(d.d[i], Central(params.d[i], loss, 1e-7), 1e-6);  // d moves the mask
      EXPECT_NEAR(d.p[i], Central(params.p[i], loss, 1e-7), 1e-6);
    }
    for (int r = 0; r < 40; ++r)
      for (int c = 0; c < 3; ++c) {
        // ∂L/∂n̂ of a unit normal: compare the tangential part only (F sees n/‖n‖).
        const double fd = Central(normals[r][c], loss, 1e-7);
        const Eigen::Vector3d dn(d_normal[3 * r], d_normal[3 * r + 1], d_normal[3 * r + 2]);
        EXPECT_NEAR(dn[c], fd, 1e-5) << "ray " << r;
      }
  }
}

}  // namespace
}  // namespace semfield
