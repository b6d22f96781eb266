#include "semfield/render/compositing.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace semfield {
namespace {

using Vec3 = Eigen::Vector3d;

struct RandomRay {
  std::vector<double> sdf, gradient, t, step;
  Vec3 direction;
  RaySamplesView<double> View() const {
    return {sdf.data(), gradient.data(), t.data(), step.data(), static_cast<int>(sdf.size())};
  }
};

// A ray crossing a bumpy surface: SDF decreasing through zero, gradients near the
// (negated) ray direction with noise and non-unit norms.
RandomRay MakeRay(std::mt19937& rng, int count) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  RandomRay r;
  r.direction = Vec3(n(rng), n(rng), n(rng)).normalized();
  double t = 1.0;
  for (int k = 0; k < count; ++k) {
    const double dt = 0.03 + 0.02 * u(rng);
    t += dt;
    r.t.push_back(t);
    r.step.push_back(dt);
    r.sdf.push_back(0.15 - 0.01 * k + 0.01 * n(rng));
    const Vec3 g = -r.direction * (0.8 + 0.4 * u(rng)) + 0.5 * Vec3(n(rng), n(rng), n(rng));
    r.gradient.insert(r.gradient.end(), {g.x(), g.y(), g.z()});
  }
  return r;
}

double Loss(const RayComposite<double>& c, double a, const Vec3& b, double o) {
  return a * c.depth + b.dot(c.Normal()) + o * c.opacity;
}

TEST(Compositing, BackwardMatchesCentralDifferences) {
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    RandomRay ray = MakeRay(rng, 30);
    NeusSettings neus{20.0 + 40.0 * trial, 0.05 * trial};
    const double a = n(rng), o = n(rng);
    const Vec3 b(n(rng), n(rng), n(rng));
    std::vector<double> d_sdf(30), d_grad(90);
    double d_s = 0;
    CompositeRayBackward<double>(ray.View(), ray.direction, neus, a, b, o, d_sdf.data(),
                                 d_grad.data(), &d_s);
    auto loss = [&] {
      return Loss(CompositeRay<double>(ray.View(), ray.direction, neus), a, b, o);
    };
    const double h = 1e-6;
    auto central = [&](double& x) {
      const double x0 = x;
      x = x0 + h;
      const double up = loss();
      x = x0 - h;
      const double down = loss();
      x = x0;
      return (up - down) / (2 * h);
    };
    for (int k = 0; k < 30; ++k) {
      const double fd = central(ray.sdf[k]);
      EXPECT_NEAR(d_sdf[k], fd, 1e-6 * (1 + std::abs(fd))) << "trial " << trial << " sample " << k;
      for (int c = 0; c < 3; ++c) {
        const double fdg = central(ray.gradient[3 * k + c]);
        EXPECT_NEAR(d_grad[3 * k + c], fdg, 1e-6 * (1 + std::abs(fdg)));
      }
    }
    NeusSettings up = neus, down = neus;
    up.s += h;
    down.s -= h;
    const double fds = (Loss(CompositeRay<double>(ray.View(), ray.direction, up), a, b, o) -
                        Loss(CompositeRay<double>(ray.View(), ray.direction, down), a, b, o)) /
                       (2 * h);
    EXPECT_NEAR(d_s, fds, 1e-6 * (1 + std::abs(fds)));
  }
}

TEST(Compositing, SharpPlaneGivesItsDepthNormalAndFullOpacity) {
  // The plane z = 0 seen by a ray from (0, 0, 0.2) going down at 30° off the normal. The
  // ray starts close: every sample in front of the surface leaks α ≈ 1e−5 (the ε of the
  // alpha formula), which biases depth towards the camera when there are many of them.
  const Vec3 dir = Vec3(std::sin(0.5236), 0, -std::cos(0.5236));
  const Vec3 origin(0, 0, 0.2);
  const double hit = 0.2 / std::cos(0.5236);
  std::vector<double> sdf, grad, t, step;
  for (double s = 0.0; s < 0.5; s += 0.005) {
    const Vec3 p = origin + (s + 0.0025) * dir;
    t.push_back(s + 0.0025);
    step.push_back(0.005);
    sdf.push_back(p.z());
    grad.insert(grad.end(), {0, 0, 1});
  }
  const RaySamplesView<double> view{sdf.data(), grad.data(), t.data(), step.data(),
                                    static_cast<int>(sdf.size())};
  const auto c = CompositeRay<double>(view, dir, {2000.0, 1.0});
  EXPECT_NEAR(c.depth, hit, 0.0025);  // half a step
  EXPECT_NEAR(c.opacity, 1.0, 1e-3);
  EXPECT_NEAR(c.Normal().z(), 1.0, 1e-9);
}

// How far the composite depth follows a plane that moves (the SDF shifted by ε everywhere, so
// the surface moves by ε along the normal): ∂D̂/∂ε = Σ_k ∂D̂/∂f_k, over 200 places of the
// crossing between two samples, for s·Δ = sΔ. Its mean is 1 at any s (the depth is unbiased),
// but the sharper s, the fewer rays carry it, each the more: the grip L_depth has on the
// surface turns into a few large pulls (training_options.h, depth_max_s_times_step).
struct DepthFollowing {
  double mean = 0;
  double carrying = 0;  // share of the places where the ray follows by more than a quarter
};

DepthFollowing FollowPlane(double s_times_step) {
  const double step = 0.05, s = s_times_step / step;
  const Vec3 dir(0, 0, -1);
  const int places = 200;
  DepthFollowing out;
  for (int p = 0; p < places; ++p) {
    const double hit = 1.0 + step * (p + 0.5) / places;
    std::vector<double> sdf, grad, t, steps;
    for (double x = 0.5 * step; x < 2.0; x += step) {
      t.push_back(x);
      steps.push_back(step);
      sdf.push_back(hit - x);
      grad.insert(grad.end(), {0, 0, 1});
    }
    const RaySamplesView<double> view{sdf.data(), grad.data(), t.data(), steps.data(),
                                      static_cast<int>(sdf.size())};
    std::vector<double> d_sdf(sdf.size()), d_grad(grad.size());
    double d_s = 0;
    CompositeRayBackward<double>(view, dir, {s, 1.0}, 1.0, Vec3::Zero(), 0.0, d_sdf.data(),
                                 d_grad.data(), &d_s);
    double follow = 0;
    for (double d : d_sdf) follow += d;
    out.mean += follow / places;
    out.carrying += (follow > 0.25) / static_cast<double>(places);
  }
  return out;
}

TEST(Compositing, ASharpDensityFollowsItsSurfaceOnFewRays) {
  for (const double s_times_step : {4.0, 10.0, 60.0})
    EXPECT_NEAR(FollowPlane(s_times_step).mean, 1.0, 0.01) << "s·Δ = " << s_times_step;
  EXPECT_GT(FollowPlane(4).carrying, 0.99);
  EXPECT_GT(FollowPlane(10).carrying, 0.7);
  EXPECT_LT(FollowPlane(60).carrying, 0.2);
}

TEST(Compositing, FloatAndDoubleAgree) {
  std::mt19937 rng(3);
  const RandomRay ray = MakeRay(rng, 40);
  std::vector<float> sdf(ray.sdf.begin(), ray.sdf.end()),
      grad(ray.gradient.begin(), ray.gradient.end()), t(ray.t.begin(), ray.t.end()),
      step(ray.step.begin(), ray.step.end());
  const RaySamplesView<float> view{sdf.data(), grad.data(), t.data(), step.data(), 40};
  const auto cf = CompositeRay<float>(view, ray.direction.cast<float>(), {50.0, 0.3});
  const auto cd = CompositeRay<double>(ray.View(), ray.direction, {50.0, 0.3});
  EXPECT_NEAR(cf.depth, cd.depth, 1e-5 * cd.depth);
  EXPECT_NEAR(cf.opacity, cd.opacity, 1e-5);
}

}  // namespace
}  // namespace semfield
