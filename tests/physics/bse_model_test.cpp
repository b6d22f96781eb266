#include "semfield/physics/bse_model.h"

#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"

namespace semfield {
namespace {

nlohmann::json ReadVectors() {
  std::ifstream in(std::string(SEMFIELD_TEST_DATA_DIR) + "/bse_forward.json");
  EXPECT_TRUE(in.good());
  return nlohmann::json::parse(in);
}

BseParameters ParametersFrom(const nlohmann::json& j) {
  BseParameters params;
  params.c = j["c"].get<std::vector<double>>();
  params.d = j["d"].get<std::vector<double>>();
  params.e = j["e"].get<std::vector<double>>();
  const auto p = j["p"].get<std::vector<double>>();
  for (int k = 0; k < 4; ++k) params.p[k] = p[k];
  return params;
}

void ExpectRelativelyNear(double actual, double expected, double relative) {
  EXPECT_NEAR(actual, expected, relative * std::max(1.0, std::abs(expected)));
}

TEST(BseForwardModel, MatchesIndependentVectors) {
  const nlohmann::json vectors = ReadVectors();
  ASSERT_FALSE(vectors["cases"].empty());
  for (const nlohmann::json& test : vectors["cases"]) {
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = test["R_w2c"][r][c].get<double>();
    const BseParameters params = ParametersFrom(test["params"]);
    const BseForwardModel model(test["segment_azimuth_deg"].get<std::vector<double>>());
    const auto& normals = test["normals_world"];
    for (size_t i = 0; i < normals.size(); ++i) {
      const Eigen::Vector3d n(normals[i][0], normals[i][1], normals[i][2]);
      const BseAngles angles = ComputeBseAngles(n, R);
      ExpectRelativelyNear(angles.theta, test["theta"][i].get<double>(), 1e-9);
      ExpectRelativelyNear(angles.phi, test["phi"][i].get<double>(), 1e-9);
      EXPECT_EQ(angles.Valid(), test["valid"][i].get<bool>()) << "normal " << i;
      for (int k = 0; k < model.SegmentCount(); ++k) {
        const double expected = test["F"][i][k].get<double>();
        ExpectRelativelyNear(model.Evaluate(params, k, n, R), expected, 1e-9);
        ExpectRelativelyNear(model.Evaluate(params, k, angles.theta, angles.phi), expected, 1e-9);
      }
    }
  }
}

struct GradientCase {
  BseParameters params;
  BseForwardModel model{{-65.0, 205.0, 115.0, 25.0}};
};

GradientCase RandomCase(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  GradientCase g;
  g.params = BseParameters::Initial(4);
  for (int k = 0; k < 4; ++k) {
    g.params.c[k] = 0.1 + 0.05 * u(rng);
    g.params.d[k] = 0.3 + 0.1 * u(rng);
    g.params.e[k] = 0.4 + 0.1 * u(rng);
    g.params.p[k] = 0.05 * u(rng);
  }
  return g;
}

TEST(BseForwardModel, NormalGradientMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const GradientCase g = RandomCase(rng);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix() *
        Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
    // Unnormalised normals pointing roughly toward the camera, away from the pole.
    const Eigen::Vector3d m(0.6 * u(rng), 0.6 * u(rng), 1.0);
    Eigen::Vector3d n = R.transpose() * Eigen::Vector3d(m.x(), -m.y(), -m.z());
    n *= 0.5 + std::abs(u(rng));
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d analytic;
      g.model.Evaluate(g.params, k, n, R, &analytic);
      const double h = 1e-6;
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d plus = n, minus = n;
        plus[a] += h;
        minus[a] -= h;
        const double numeric =
            (g.model.Evaluate(g.params, k, plus, R) - g.model.Evaluate(g.params, k, minus, R)) /
            (2 * h);
        EXPECT_NEAR(analytic[a], numeric, 1e-7) << "trial " << trial << " segment " << k;
      }
      EXPECT_NEAR(analytic.dot(n), 0.0, 1e-12);  // F depends on the direction only
    }
  }
}

TEST(BseForwardModel, ParameterGradientMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const GradientCase g = RandomCase(rng);
    const Eigen::Matrix3d R = Eigen::Vector3d(1, -1, -1).asDiagonal();
    const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), 1.2).normalized();
    for (int k = 0; k < 4; ++k) {
      BseParameterGradient analytic;
      g.model.Evaluate(g.params, k, n, R, nullptr, &analytic);
      const double h = 1e-6;
      auto numeric = [&](auto&& perturb) {
        BseParameters plus = g.params, minus = g.params;
        perturb(plus, h);
        perturb(minus, -h);
        return (g.model.Evaluate(plus, k, n, R) - g.model.Evaluate(minus, k, n, R)) / (2 * h);
      };
      EXPECT_NEAR(analytic.c, numeric([&](BseParameters& p, double s) { p.c[k] += s; }), 1e-8);
      EXPECT_NEAR(analytic.d, numeric([&](BseParameters& p, double s) { p.d[k] += s; }), 1e-8);
      EXPECT_NEAR(analytic.e, numeric([&](BseParameters& p, double s) { p.e[k] += s; }), 1e-8);
      for (int q = 0; q < 4; ++q)
        EXPECT_NEAR(analytic.p[q], numeric([&](BseParameters& p, double s) { p.p[q] += s; }), 1e-8);
      // Another segment's parameters do not enter F_k.
      const int other = (k + 1) % 4;
      EXPECT_EQ(numeric([&](BseParameters& p, double s) { p.d[other] += s; }), 0.0);
    }
  }
}

TEST(BseForwardModel, UntiltedViewSeesTheWorldNormal) {
  // For the untilted camera R₀ = diag(1, −1, −1) the §6 frame is the world frame.
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
  EXPECT_TRUE(BseCameraNormal(n, Eigen::Vector3d(1, -1, -1).asDiagonal()).isApprox(n, 1e-15));
}

// All segments at once (the view maps' path) give what Evaluate gives segment by segment,
// for 3Q and 4Q and normals on either side of the pole.
TEST(BseForwardModel, EvaluatingEverySegmentAtOnceMatchesOneByOne) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix() *
      Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal());
  for (const std::vector<double>& azimuths :
       {std::vector<double>{-65.0, 205.0, 115.0, 25.0}, std::vector<double>{90.0, 210.0, 330.0}}) {
    const BseForwardModel model(azimuths);
    const int K = model.SegmentCount();
    BseParameters params = BseParameters::Initial(K);
    for (int i = 0; i < K; ++i) {
      params.c[i] = 0.1 + 0.05 * i;
      params.d[i] = 0.6 - 0.1 * i;
      params.e[i] = 0.3 + 0.02 * i;
    }
    params.p = {0.1, -0.3, 0.05, 0.02};
    std::vector<double> all(K);
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::Vector3d n(normal(rng), normal(rng), normal(rng));
      EXPECT_EQ(model.EvaluateSegments(params, n, R, all), ComputeBseAngles(n, R).Valid());
      for (int i = 0; i < K; ++i) EXPECT_DOUBLE_EQ(all[i], model.Evaluate(params, i, n, R));
    }
    std::vector<double> short_span(K - 1);
    EXPECT_THROW(model.EvaluateSegments(params, Eigen::Vector3d::UnitZ(), R, short_span),
                 std::logic_error);
  }
}

TEST(BseForwardModel, RejectsMismatchedParameters) {
  const BseForwardModel model({-65.0, 205.0, 115.0, 25.0});
  EXPECT_THROW(model.Evaluate(BseParameters::Initial(3), 0, 0.1, 0.2), std::logic_error);
  BseParameters bad = BseParameters::Initial(4);
  bad.d.pop_back();
  EXPECT_THROW(bad.Check(), InputError);
  EXPECT_THROW(BseForwardModel({}), InputError);
}

}  // namespace
}  // namespace semfield
