#include "semfield/eval/bse_metrics.h"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace semfield {
namespace {

nlohmann::json Vectors() {
  std::ifstream in(std::string(SEMFIELD_TEST_DATA_DIR) + "/metrics.json");
  return nlohmann::json::parse(in);
}

BseParameters FromJson(const nlohmann::json& j) {
  BseParameters p;
  p.c = j["c"].get<std::vector<double>>();
  p.d = j["d"].get<std::vector<double>>();
  p.e = j["e"].get<std::vector<double>>();
  const auto poly = j["p"].get<std::vector<double>>();
  for (int k = 0; k < 4; ++k) p.p[k] = poly[k];
  return p;
}

std::vector<std::vector<FloatImage>> Maps(const nlohmann::json& j) {
  std::vector<std::vector<FloatImage>> maps;
  for (const auto& view : j) {
    maps.emplace_back();
    for (const auto& segment : view) {
      const auto rows = segment.get<std::vector<std::vector<double>>>();
      FloatImage image(rows.size(), rows[0].size());
      for (size_t r = 0; r < rows.size(); ++r)
        for (size_t c = 0; c < rows[r].size(); ++c) image(r, c) = static_cast<float>(rows[r][c]);
      maps.back().push_back(image);
    }
  }
  return maps;
}

TEST(BseMetrics, ModelErrorMatchesIndependentVector) {
  const nlohmann::json v = Vectors();
  const BseForwardModel model(v["segment_azimuth_deg"].get<std::vector<double>>());
  const BseParameters truth = FromJson(v["phi_true"]), estimate = FromJson(v["phi_est"]);
  EXPECT_NEAR(BseModelError(model, truth, estimate, v["T"].get<int>()), v["E_BSE"].get<double>(),
              1e-9 * v["E_BSE"].get<double>());
  EXPECT_EQ(BseModelError(model, truth, truth), 0.0);
}

TEST(BseMetrics, ShadowScoreMatchesIndependentVectorAndLimits) {
  const nlohmann::json v = Vectors();
  const auto truth = Maps(v["shadow_true"]), estimate = Maps(v["shadow_est"]);
  // Maps are float32 here: 1e-5 relative (tests/data/VECTORS.md).
  EXPECT_NEAR(ShadowScore(truth, estimate), v["S_shadow"].get<double>(),
              1e-5 * v["S_shadow"].get<double>());
  EXPECT_NEAR(ShadowScore(truth, truth), 100.0, 1e-12);
  // Disjoint supports: |ψ̄ − ψ̂| = ψ̄ + ψ̂ everywhere, so the score is 0.
  std::vector<std::vector<FloatImage>> a(1), b(1);
  FloatImage left = FloatImage::Zero(4, 4), right = FloatImage::Zero(4, 4);
  left.leftCols(2).setConstant(0.3f);
  right.rightCols(2).setConstant(0.7f);
  a[0] = {left};
  b[0] = {right};
  EXPECT_NEAR(ShadowScore(a, b), 0.0, 1e-12);
}

}  // namespace
}  // namespace semfield
