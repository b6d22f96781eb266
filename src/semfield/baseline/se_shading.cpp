#include "semfield/baseline/se_shading.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include <spdlog/spdlog.h>
#include <Eigen/Dense>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <opencv2/imgproc.hpp>

#include "semfield/core/error.h"
#include "semfield/core/statistics.h"
#include "semfield/core/stopwatch.h"
#include "semfield/geometry/ray_caster.h"
#include "semfield/physics/bse_model.h"

namespace semfield {

namespace {

// log f(m) = −n·log m_z + c·P(m_x, m_y): the unknowns of the calibration, in this order.
constexpr double kDegree = std::numbers::pi / 180;
constexpr int kDirectional = 5;
constexpr double kMinCos = 0.25;  // m_z is clamped here (75°): the law's grazing limit

struct SeModel {
  double exponent = 1;
  Eigen::Matrix<double, kDirectional, 1> c = Eigen::Matrix<double, kDirectional, 1>::Zero();
  std::vector<double> log_brightness;  // g_k

  static Eigen::Matrix<double, kDirectional, 1> Monomials(const Eigen::Vector3d& m) {
    Eigen::Matrix<double, kDirectional, 1> p;
    p << m.x(), m.y(), m.x() * m.x(), m.x() * m.y(), m.y() * m.y();
    return p;
  }
  double LogF(const Eigen::Vector3d& m) const {
    return -exponent * std::log(std::max(m.z(), kMinCos)) + c.dot(Monomials(m));
  }
  // ∂ log f / ∂m.
  Eigen::Vector3d Gradient(const Eigen::Vector3d& m) const {
    const double dz = m.z() > kMinCos ? -exponent / m.z() : 0.0;
    return {c[0] + 2 * c[2] * m.x() + c[3] * m.y(), c[1] + c[3] * m.x() + 2 * c[4] * m.y(), dz};
  }
};

// What the views see of each vertex: CSR over vertices of (view, log I).
struct Samples {
  std::vector<std::size_t> begin;  // vertices + 1
  std::vector<std::uint16_t> view;
  std::vector<float> log_intensity;
  std::size_t Count(std::size_t v) const { return begin[v + 1] - begin[v]; }
};

// Unique neighbours of each vertex (CSR).
struct Adjacency {
  std::vector<std::uint32_t> begin;
  std::vector<std::uint32_t> neighbour;
};

Adjacency BuildAdjacency(const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  std::vector<std::vector<std::uint32_t>> lists(n);
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const int a = t[e], b = t[(e + 1) % 3];
      lists[a].push_back(b);
      lists[b].push_back(a);
    }
  Adjacency adjacency;
  adjacency.begin.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) {
    std::sort(lists[v].begin(), lists[v].end());
    lists[v].erase(std::unique(lists[v].begin(), lists[v].end()), lists[v].end());
    adjacency.begin[v + 1] = adjacency.begin[v] + static_cast<std::uint32_t>(lists[v].size());
  }
  adjacency.neighbour.reserve(adjacency.begin[n]);
  for (const auto& list : lists)
    adjacency.neighbour.insert(adjacency.neighbour.end(), list.begin(), list.end());
  return adjacency;
}

// Area-weighted vertex normals, then `smoothing` rounds of averaging with the neighbours:
// the fused mesh's shape without its voxel-scale noise.
std::vector<Eigen::Vector3d> SmoothedNormals(const TriangleMesh& mesh, const Adjacency& adjacency,
                                             int smoothing) {
  std::vector<Eigen::Vector3d> normals = VertexNormals(mesh);
  for (int round = 0; round < smoothing; ++round) {
    std::vector<Eigen::Vector3d> next(normals.size());
#pragma omp parallel for schedule(static)
    for (std::size_t v = 0; v < normals.size(); ++v) {
      Eigen::Vector3d sum = normals[v];
      for (std::uint32_t k = adjacency.begin[v]; k < adjacency.begin[v + 1]; ++k)
        sum += normals[adjacency.neighbour[k]];
      next[v] = sum.norm() > 0 ? sum.normalized() : normals[v];
    }
    normals = std::move(next);
  }
  return normals;
}

Eigen::Vector3d TowardCamera(const Camera& camera, const Eigen::Vector3d& x) {
  if (camera.projection() == Projection::kPinhole) return (camera.Centre() - x).normalized();
  return -camera.ViewDirection();
}

// Bilinear sample at pixel coordinates (u, v) (pixel centres at +0.5); NaN outside.
float Sample(const cv::Mat& image, double u, double v) {
  const double x = u - 0.5, y = v - 0.5;
  if (image.cols < 2 || image.rows < 2 ||
      !(x >= 0 && y >= 0 && x <= image.cols - 1 && y <= image.rows - 1))
    return std::numeric_limits<float>::quiet_NaN();
  const int x0 = std::min(static_cast<int>(x), image.cols - 2),
            y0 = std::min(static_cast<int>(y), image.rows - 2);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

Samples CollectSamples(const TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& normals,
                       const Dataset& dataset, const std::vector<cv::Mat>& images, double offset,
                       const SeShadingOptions& options) {
  const RayCaster caster(mesh, false);
  const double min_cos = std::cos(options.max_incidence_deg * kDegree);
  const std::size_t n = mesh.vertices.size();
  std::vector<std::vector<std::pair<std::uint16_t, float>>> per_vertex(n);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d& x = mesh.vertices[v];
    for (std::size_t k = 0; k < dataset.views.size(); ++k) {
      if (images[k].empty()) continue;
      const Camera& camera = dataset.views[k].camera;
      const Eigen::Vector3d d = TowardCamera(camera, x);
      if (normals[v].dot(d) < min_cos) continue;
      const Eigen::Vector3d uvz = camera.Project(x);
      const float intensity = Sample(images[k], uvz.x(), uvz.y());
      // Outside, no signal to take a log of, or saturated (the law does not hold there).
      if (!(intensity > 1.0f / 255 && intensity < 254.0f / 255)) continue;
      // From just off the surface, so that a wall a little way in front counts.
      const Eigen::Vector3d origin = x + offset * normals[v];
      const double reach = camera.projection() == Projection::kPinhole
                               ? (camera.Centre() - origin).norm()
                               : std::numeric_limits<double>::infinity();
      if (caster.Intersect({origin, d}, 0.0, reach).Hit()) continue;  // another part in front
      per_vertex[v].emplace_back(static_cast<std::uint16_t>(k), std::log(intensity));
    }
  }
  Samples samples;
  samples.begin.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v)
    samples.begin[v + 1] = samples.begin[v] + per_vertex[v].size();
  samples.view.reserve(samples.begin[n]);
  samples.log_intensity.reserve(samples.begin[n]);
  for (const auto& list : per_vertex)
    for (const auto& [k, value] : list) {
      samples.view.push_back(k);
      samples.log_intensity.push_back(value);
    }
  return samples;
}

// The SE model's parameters from the mesh normals: linear least squares in (n, c, g) with each
// vertex's unknown albedo eliminated (its samples centred), Huber-reweighted.
SeModel Calibrate(const Samples& samples, const std::vector<Eigen::Vector3d>& normals,
                  const Dataset& dataset, const SeShadingOptions& options, double* rms) {
  const int views = static_cast<int>(dataset.views.size());
  const int unknowns = 1 + kDirectional + (views - 1);
  SeModel model;
  model.exponent = options.exponent;
  model.log_brightness.assign(views, 0.0);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(unknowns);
  theta[0] = options.exponent;
  const std::size_t n = normals.size();
  std::vector<Eigen::Matrix3d> rotations(views);
  for (int k = 0; k < views; ++k) rotations[k] = dataset.views[k].camera.R();

  auto features = [&](std::size_t v, std::size_t s, Eigen::VectorXd& phi) {
    const int k = samples.view[s];
    const Eigen::Vector3d m = BseCameraNormal(normals[v], rotations[k]);
    phi.setZero();
    phi[0] = -std::log(std::max(m.z(), kMinCos));
    phi.segment<kDirectional>(1) = SeModel::Monomials(m);
    if (k > 0) phi[kDirectional + k] = 1;
  };

  double sum_squares = 0, count = 0;
  for (int pass = 0; pass < 3; ++pass) {
    const double huber = 2 * options.log_noise * (pass == 0 ? 1e6 : 1.0);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(unknowns, unknowns);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(unknowns);
    sum_squares = 0, count = 0;
#pragma omp parallel
    {
      Eigen::MatrixXd A_local = Eigen::MatrixXd::Zero(unknowns, unknowns);
      Eigen::VectorXd b_local = Eigen::VectorXd::Zero(unknowns);
      Eigen::MatrixXd phi(unknowns, 64);
      Eigen::VectorXd y(64), phi_s(unknowns);
      double ss = 0, cnt = 0;
#pragma omp for schedule(dynamic, 1024)
      for (std::size_t v = 0; v < n; ++v) {
        const std::size_t m = samples.Count(v);
        if (m < static_cast<std::size_t>(options.min_views)) continue;
        if (static_cast<Eigen::Index>(m) > phi.cols()) phi.resize(unknowns, m), y.resize(m);
        for (std::size_t s = 0; s < m; ++s) {
          features(v, samples.begin[v] + s, phi_s);
          phi.col(s) = phi_s;
          y[s] = samples.log_intensity[samples.begin[v] + s];
        }
        auto P = phi.leftCols(m);
        auto Y = y.head(m);
        const Eigen::VectorXd phi_mean = P.rowwise().mean();
        const double y_mean = Y.mean();
        for (std::size_t s = 0; s < m; ++s) {
          const Eigen::VectorXd f = P.col(s) - phi_mean;
          const double target = Y[s] - y_mean;
          const double r = target - f.dot(theta);
          const double w = std::abs(r) > huber ? huber / std::abs(r) : 1.0;
          A_local.selfadjointView<Eigen::Lower>().rankUpdate(f, w);
          b_local += w * target * f;
          ss += r * r, cnt += 1;
        }
      }
#pragma omp critical
      {
        A += A_local;
        b += b_local;
        sum_squares += ss, count += cnt;
      }
    }
    A = A.selfadjointView<Eigen::Lower>();
    A.diagonal().array() += 1e-9 * A.diagonal().sum() + 1e-12;
    theta = A.ldlt().solve(b);
  }
  if (count == 0) return model;
  if (!theta.allFinite()) {
    spdlog::warn("se shading: the SE law could not be calibrated; the secant law (n = {}) is used",
                 options.exponent);
    return model;
  }
  model.exponent = theta[0];
  model.c = theta.segment<kDirectional>(1);
  for (int k = 1; k < views; ++k) model.log_brightness[k] = theta[kDirectional + k];
  if (rms) *rms = std::sqrt(sum_squares / count);
  return model;
}

// Each vertex's normal from its samples (Gauss–Newton on two tangent angles, the albedo
// eliminated, Huber-reweighted), with the prior normal as a soft constraint.
std::vector<Eigen::Vector3d> FitNormals(const Samples& samples,
                                        const std::vector<Eigen::Vector3d>& prior,
                                        const Dataset& dataset, const SeModel& model,
                                        const SeShadingOptions& options, std::size_t* fitted,
                                        double* rms) {
  const std::size_t n = prior.size();
  const int views = static_cast<int>(dataset.views.size());
  std::vector<Eigen::Matrix3d> to_camera(views);  // world normal → §6 camera frame
  for (int k = 0; k < views; ++k)
    to_camera[k] = Eigen::Vector3d(1, -1, -1).asDiagonal() * dataset.views[k].camera.R();
  const double lambda = std::pow(options.log_noise / std::sin(options.prior_deg * kDegree), 2.0);
  const double huber = 2 * options.log_noise;
  const double max_step = 10 * kDegree;
  std::vector<Eigen::Vector3d> normals = prior;
  std::size_t fitted_count = 0;
  double sum_squares = 0, count = 0;
#pragma omp parallel for schedule(dynamic, 1024) reduction(+ : fitted_count, sum_squares, count)
  for (std::size_t v = 0; v < n; ++v) {
    const std::size_t m = samples.Count(v);
    if (m < static_cast<std::size_t>(options.min_views)) continue;
    Eigen::Vector3d normal = prior[v];
    std::vector<double> z(m);
    std::vector<Eigen::Vector2d> J(m);
    std::vector<double> w(m, 1.0);
    double residual_ss = 0;
    for (int iteration = 0; iteration < 6; ++iteration) {
      // Tangent basis at the current normal.
      const Eigen::Vector3d t1 = normal.unitOrthogonal(), t2 = normal.cross(t1);
      double z_mean = 0, w_sum = 0;
      Eigen::Vector2d J_mean = Eigen::Vector2d::Zero();
      for (std::size_t s = 0; s < m; ++s) {
        const int k = samples.view[samples.begin[v] + s];
        const Eigen::Vector3d mk = to_camera[k] * normal;
        z[s] =
            samples.log_intensity[samples.begin[v] + s] - model.log_brightness[k] - model.LogF(mk);
        const Eigen::Vector3d g = to_camera[k].transpose() * model.Gradient(mk);
        J[s] = {g.dot(t1), g.dot(t2)};  // ∂ log f / ∂(α, β)
        z_mean += w[s] * z[s], J_mean += w[s] * J[s], w_sum += w[s];
      }
      z_mean /= w_sum, J_mean /= w_sum;
      Eigen::Matrix2d H = lambda * Eigen::Matrix2d::Identity();
      const Eigen::Vector3d off_prior = normal - prior[v];
      Eigen::Vector2d g = -lambda * Eigen::Vector2d(t1.dot(off_prior), t2.dot(off_prior));
      residual_ss = 0;
      for (std::size_t s = 0; s < m; ++s) {
        const double r = z[s] - z_mean;  // the model's log f is what must grow by r
        const Eigen::Vector2d j = J[s] - J_mean;
        H += w[s] * j * j.transpose();
        g += w[s] * r * j;
        residual_ss += r * r;
      }
      // The next iteration's weights (the means above used this one's).
      for (std::size_t s = 0; s < m; ++s) {
        const double r = std::abs(z[s] - z_mean);
        w[s] = r > huber ? huber / r : 1.0;
      }
      Eigen::Vector2d step = H.ldlt().solve(g);
      if (!step.allFinite()) break;
      if (step.norm() > max_step) step *= max_step / step.norm();
      normal = (normal + step.x() * t1 + step.y() * t2).normalized();
      if (step.norm() < 1e-4) break;
    }
    normals[v] = normal;
    ++fitted_count;
    sum_squares += residual_ss, count += static_cast<double>(m);
  }
  if (fitted) *fitted = fitted_count;
  if (rms) *rms = count > 0 ? std::sqrt(sum_squares / count) : 0.0;
  return normals;
}

// Positions from the fitted normals: each vertex moves by t along `direction`, minimising
// Σ_i Σ_{j∈N(i)} (n_i·(x_j − x_i))² + μ² Σ_i (t_i − u_i·(x⁰_i − x_i))²
// (Nehab et al. 2005, along the normal), x⁰ the fused mesh: its positions hold at long
// wavelengths over all rounds. A vertex the views did not fit has its prior (smoothed) normal
// as its target, the estimate where the images say nothing. Zero displacements if the solver
// fails.
std::vector<double> SolveDisplacements(const TriangleMesh& mesh, const Adjacency& adjacency,
                                       const std::vector<Eigen::Vector3d>& target,
                                       const std::vector<Eigen::Vector3d>& direction,
                                       const std::vector<Eigen::Vector3d>& fused, double mu) {
  const Eigen::Index n = static_cast<Eigen::Index>(mesh.vertices.size());
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(adjacency.neighbour.size()) * 3 + n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    triplets.emplace_back(i, i, mu * mu);
    rhs[i] += mu * mu * direction[i].dot(fused[i] - mesh.vertices[i]);
    for (std::uint32_t k = adjacency.begin[i]; k < adjacency.begin[i + 1]; ++k) {
      const Eigen::Index j = adjacency.neighbour[k];
      const double ai = -target[i].dot(direction[i]), aj = target[i].dot(direction[j]);
      const double b = -target[i].dot(mesh.vertices[j] - mesh.vertices[i]);
      triplets.emplace_back(i, i, ai * ai);
      triplets.emplace_back(j, j, aj * aj);
      triplets.emplace_back(i, j, ai * aj);
      triplets.emplace_back(j, i, ai * aj);
      rhs[i] += ai * b;
      rhs[j] += aj * b;
    }
  }
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> solver;
  solver.setTolerance(1e-8);
  solver.setMaxIterations(4000);
  solver.compute(A);
  const Eigen::VectorXd t = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !t.allFinite()) {
    spdlog::warn("se shading: the position solve did not converge; the vertices stay");
    return std::vector<double>(n, 0.0);
  }
  return {t.data(), t.data() + n};
}

}  // namespace

void SeShadingOptions::Check(std::string_view prefix) const {
  if (!(exponent > 0 && exponent < 5)) ThrowSettingError(prefix, "exponent", "must lie in (0, 5)");
  if (!(max_incidence_deg > 0 && max_incidence_deg < 90))
    ThrowSettingError(prefix, "max_incidence_deg", "must lie in (0, 90)");
  if (min_views < 2) ThrowSettingError(prefix, "min_views", "must be at least 2");
  if (!(prior_deg > 0 && prior_deg < 90))
    ThrowSettingError(prefix, "prior_deg", "must lie in (0, 90)");
  if (!(log_noise > 0 && std::isfinite(log_noise)))
    ThrowSettingError(prefix, "log_noise", "must be > 0");
  if (!(detail_wavelength > 1 && std::isfinite(detail_wavelength)))
    ThrowSettingError(prefix, "detail_wavelength", "must be > 1 (mesh edges)");
  if (rounds < 1 || rounds > 10) ThrowSettingError(prefix, "rounds", "must lie in 1..10");
  if (!(image_blur_px >= 0 && image_blur_px < 10))
    ThrowSettingError(prefix, "image_blur_px", "must lie in [0, 10)");
}

TriangleMesh RefineWithSeShading(const TriangleMesh& fused, const Dataset& dataset,
                                 const SeShadingOptions& options, SeShadingStats* stats) {
  options.Check("se_shading.");
  const Stopwatch clock;
  std::vector<cv::Mat> images(dataset.views.size());
  bool any = false;
  for (std::size_t k = 0; k < dataset.views.size(); ++k) {
    if (!dataset.views[k].se) continue;
    const ByteImage& se = *dataset.views[k].se;
    cv::Mat bytes(static_cast<int>(se.rows()), static_cast<int>(se.cols()), CV_8U,
                  const_cast<std::uint8_t*>(se.data()));
    bytes.convertTo(images[k], CV_32F, 1.0 / 255);
    if (options.image_blur_px > 0)
      cv::GaussianBlur(images[k], images[k], cv::Size(0, 0), options.image_blur_px, 0,
                       cv::BORDER_REFLECT_101);
    any = true;
  }
  if (!any) ThrowFileError(dataset.root, "has no SE images to refine the surface with");
  if (dataset.views.size() > 65535)
    ThrowFileError(dataset.root, "has more than 65535 views (the SE refinement's limit)");

  TriangleMesh mesh = fused;
  const Adjacency adjacency = BuildAdjacency(mesh);
  double edge_sum = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    for (std::uint32_t k = adjacency.begin[v]; k < adjacency.begin[v + 1]; ++k)
      edge_sum += (mesh.vertices[adjacency.neighbour[k]] - mesh.vertices[v]).norm();
  const double edge = edge_sum / std::max<std::size_t>(adjacency.neighbour.size(), 1);
  const double degree = static_cast<double>(adjacency.neighbour.size()) /
                        std::max<std::size_t>(mesh.vertices.size(), 1);
  // A displacement of wavelength L edges costs ≈ degree·(2π/L)²·t² in the normal term
  // against μ²t² in the position term: they balance at L = detail_wavelength.
  const double mu = 2 * std::numbers::pi * std::sqrt(degree) / options.detail_wavelength;

  SeShadingStats s;
  s.vertices = mesh.vertices.size();
  const std::vector<Eigen::Vector3d> original = mesh.vertices;
  SeModel model;
  model.log_brightness.assign(dataset.views.size(), 0.0);
  for (int round = 0; round < options.rounds; ++round) {
    const std::vector<Eigen::Vector3d> prior = SmoothedNormals(mesh, adjacency, 3);
    const Samples samples = CollectSamples(mesh, prior, dataset, images, 0.5 * edge, options);
    if (round == 0) model = Calibrate(samples, prior, dataset, options, &s.rms_log_residual_mesh);
    std::size_t fitted_count = 0;
    double residual = 0;
    const std::vector<Eigen::Vector3d> normals =
        FitNormals(samples, prior, dataset, model, options, &fitted_count, &residual);
    if (fitted_count == 0) {
      // Too few views (a stereo pair): the images say nothing the fused mesh does not.
      spdlog::warn("se shading: no vertex is seen by {} views or more; the fused mesh is kept",
                   options.min_views);
      break;
    }
    s.fitted = fitted_count;
    s.rms_log_residual_fitted = residual;
    std::vector<double> views_seen;
    std::vector<double> change;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
      if (samples.Count(v) >= static_cast<std::size_t>(options.min_views)) {
        views_seen.push_back(static_cast<double>(samples.Count(v)));
        change.push_back(std::acos(std::clamp(normals[v].dot(prior[v]), -1.0, 1.0)) / kDegree);
      }
    s.median_views = Median(views_seen);
    s.median_normal_change_deg = Median(change);
    const std::vector<double> t = SolveDisplacements(mesh, adjacency, normals, prior, original, mu);
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) mesh.vertices[v] += t[v] * prior[v];
    spdlog::info(
        "se shading round {}: {} of {} vertices fitted (median {} views), secant exponent "
        "{:.3f}, log SE residual {:.4f} (mesh normals {:.4f}), median normal change {:.2f}°",
        round + 1, s.fitted, s.vertices, s.median_views, model.exponent, s.rms_log_residual_fitted,
        s.rms_log_residual_mesh, s.median_normal_change_deg);
  }
  double ss = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    ss += (mesh.vertices[v] - original[v]).squaredNorm();
  s.rms_displacement = std::sqrt(ss / std::max<std::size_t>(mesh.vertices.size(), 1));
  s.exponent = model.exponent;
  s.directional.assign(model.c.data(), model.c.data() + kDirectional);
  for (double g : model.log_brightness) s.view_brightness.push_back(std::exp(g));
  s.seconds = clock.Seconds();
  if (stats) *stats = std::move(s);
  return mesh;
}

}  // namespace semfield
