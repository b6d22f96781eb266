#include "semfield/render/neus.h"

#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace semfield {
namespace {

TEST(NeusAlpha, MatchesIndependentVectors) {
  std::ifstream in(std::string(SEMFIELD_TEST_DATA_DIR) + "/neus_alpha.json");
  ASSERT_TRUE(in) << "missing tests/data/neus_alpha.json";
  const nlohmann::json vectors = nlohmann::json::parse(in);
  const auto sdf = vectors["sdf"].get<std::vector<double>>();
  const auto cos = vectors["cos_ray_normal"].get<std::vector<double>>();
  const auto step = vectors["step"].get<std::vector<double>>();
  int checked = 0;
  for (const auto& c : vectors["cases"]) {
    const double s = c["s"], anneal = c["anneal"];
    const auto expected = c["alpha"].get<std::vector<double>>();
    for (size_t k = 0; k < sdf.size(); ++k) {
      const double a64 = NeusAlpha<double>(sdf[k], cos[k], step[k], s, anneal).alpha;
      EXPECT_NEAR(a64, expected[k], 1e-9 * std::abs(expected[k]) + 1e-15)
          << "s=" << s << " k=" << k;
      const float a32 = NeusAlpha<float>(static_cast<float>(sdf[k]), static_cast<float>(cos[k]),
                                         static_cast<float>(step[k]), static_cast<float>(s),
                                         static_cast<float>(anneal))
                            .alpha;
      EXPECT_NEAR(a32, expected[k], 1e-5 * std::abs(expected[k]) + 2e-7);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6 * 32);
}

TEST(NeusAlpha, DerivativesMatchCentralDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> f(-0.05, 0.05), c(-1, 1), st(0.01, 0.05), s(10, 300),
      a(0, 1);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double f0 = f(rng), c0 = c(rng), st0 = st(rng), s0 = s(rng), a0 = a(rng);
    const auto r = NeusAlpha(f0, c0, st0, s0, a0);
    if (r.alpha <= 1e-6 || r.alpha >= 1 - 1e-6) continue;  // clamp active: zero gradient
    // Stay away from the kinks of the relu terms at cos = 0 and cos = 1.
    if (std::abs(c0) < 1e-3) continue;
    const double h = 1e-6;
    const double df =
        (NeusAlpha(f0 + h, c0, st0, s0, a0).alpha - NeusAlpha(f0 - h, c0, st0, s0, a0).alpha) /
        (2 * h);
    const double dc =
        (NeusAlpha(f0, c0 + h, st0, s0, a0).alpha - NeusAlpha(f0, c0 - h, st0, s0, a0).alpha) /
        (2 * h);
    const double ds =
        (NeusAlpha(f0, c0, st0, s0 + h, a0).alpha - NeusAlpha(f0, c0, st0, s0 - h, a0).alpha) /
        (2 * h);
    EXPECT_NEAR(r.d_sdf, df, 1e-5 * (1 + std::abs(df)));
    EXPECT_NEAR(r.d_cos, dc, 1e-5 * (1 + std::abs(dc)));
    EXPECT_NEAR(r.d_s, ds, 1e-5 * (1 + std::abs(ds)));
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

}  // namespace
}  // namespace semfield
