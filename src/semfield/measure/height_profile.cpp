#include "semfield/measure/height_profile.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "semfield/core/error.h"
#include "semfield/geometry/ray_caster.h"

namespace semfield {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Least-squares lines over runs of the profile in O(1) each, from prefix sums.
class LineFits {
 public:
  explicit LineFits(const HeightProfile& p) : n_(p.s.size() + 1), s_(n_), z_(n_), ss_(n_), sz_(n_) {
    for (std::size_t i = 0; i < p.s.size(); ++i) {
      const double s = p.s[i], z = std::isfinite(p.z[i]) ? p.z[i] : 0.0;
      n_[i + 1] = n_[i] + (std::isfinite(p.z[i]) ? 1 : 0);
      s_[i + 1] = s_[i] + (std::isfinite(p.z[i]) ? s : 0.0);
      z_[i + 1] = z_[i] + z;
      ss_[i + 1] = ss_[i] + (std::isfinite(p.z[i]) ? s * s : 0.0);
      sz_[i + 1] = sz_[i] + s * z;
    }
  }
  // The line through samples [lo, hi): its slope and its value at s, or NaN where a sample
  // has no surface or fewer than 3 remain.
  struct Line {
    double slope = kNaN, value = kNaN;
  };
  Line Fit(std::size_t lo, std::size_t hi, double s) const {
    const double n = n_[hi] - n_[lo];
    if (n < 3 || n != static_cast<double>(hi - lo)) return {};
    const double S = s_[hi] - s_[lo], Z = z_[hi] - z_[lo];
    const double var = n * (ss_[hi] - ss_[lo]) - S * S;
    if (!(var > 0)) return {};
    const double slope = (n * (sz_[hi] - sz_[lo]) - S * Z) / var;
    return {slope, Z / n + slope * (s - S / n)};
  }

 private:
  std::vector<double> n_, s_, z_, ss_, sz_;
};

}  // namespace

HeightProfile SampleHeightProfile(const TriangleMesh& mesh, const Eigen::Vector2d& from,
                                  const Eigen::Vector2d& to, int samples, const std::string& what) {
  if (mesh.Empty()) throw InputError(what + ": the mesh has no triangles to take a profile of");
  if (!from.allFinite() || !to.allFinite())
    ThrowSettingError("profile", "the line's ends must be finite numbers");
  if (!((to - from).norm() > 0)) ThrowSettingError("profile", "the line's ends coincide");
  if (samples < 2) ThrowSettingError("samples", "must be >= 2");
  const RayCaster caster(mesh, false);
  const Eigen::AlignedBox3d& bounds = caster.MeshBounds();
  // From above the whole mesh straight down: the first hit is the topmost surface.
  const double top = bounds.max().z() + 1 + 0.01 * bounds.sizes().norm();
  HeightProfile profile;
  profile.from = from;
  profile.to = to;
  profile.s.resize(samples);
  profile.z.resize(samples);
  const double length = (to - from).norm();
#pragma omp parallel for schedule(static)
  for (int i = 0; i < samples; ++i) {
    const double f = static_cast<double>(i) / (samples - 1);
    const Eigen::Vector2d xy = from + f * (to - from);
    const RayHit hit = caster.Intersect({{xy.x(), xy.y(), top}, -Eigen::Vector3d::UnitZ()});
    profile.s[i] = f * length;
    profile.z[i] = hit.Hit() ? top - hit.t : kNaN;
  }
  return profile;
}

void StepOptions::Check(std::string_view prefix) const {
  if (!(smoothing > 0) || !std::isfinite(smoothing))
    ThrowSettingError(prefix, "smoothing", "must be a length > 0");
  if (!(contrast >= 1) || !std::isfinite(contrast))
    ThrowSettingError(prefix, "contrast", "must be >= 1");
  if (!(min_height >= 0) || !std::isfinite(min_height))
    ThrowSettingError(prefix, "min_height", "must be a height >= 0");
}

std::vector<Step> FindSteps(const HeightProfile& profile, const StepOptions& options) {
  options.Check();
  const std::size_t n = profile.s.size();
  if (profile.z.size() != n) throw std::logic_error("FindSteps: s and z differ in length");
  // The smoothed profile: slope and height of the line over ± smoothing / 2 at each sample.
  const LineFits fits(profile);
  std::vector<double> slope(n, kNaN), level(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    const auto lo =
        std::lower_bound(profile.s.begin(), profile.s.end(), profile.s[i] - options.smoothing / 2);
    const auto hi =
        std::upper_bound(profile.s.begin(), profile.s.end(), profile.s[i] + options.smoothing / 2);
    const LineFits::Line line =
        fits.Fit(lo - profile.s.begin(), hi - profile.s.begin(), profile.s[i]);
    slope[i] = line.slope;
    level[i] = line.value;
  }
  auto steepness = [&](std::size_t i) {
    return i < n && std::isfinite(slope[i]) ? std::abs(slope[i]) : kInf;
  };
  // Tread candidates: the middles of runs of equal steepness lower than their neighbours (a
  // perfectly flat tread is one run). At the profile's ends and at gaps only a flat run
  // counts: a single lowest sample there may be the middle of a slope that continues out
  // of sight.
  std::vector<std::size_t> candidates;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && steepness(j) == steepness(i)) ++j;
    const bool left_end = i == 0 || !std::isfinite(steepness(i - 1));
    const bool right_end = j == n || !std::isfinite(steepness(j));
    if (std::isfinite(steepness(i)) && (left_end || steepness(i) < steepness(i - 1)) &&
        (right_end || steepness(i) < steepness(j)) && (j - i >= 2 || !(left_end || right_end)))
      candidates.push_back((i + j - 1) / 2);
    i = j;
  }
  auto riser = [&](std::size_t a, std::size_t b) {  // the steepest sample in [a, b]
    std::size_t at = a;
    for (std::size_t k = a; k <= b; ++k) {
      if (steepness(k) > steepness(at)) at = k;
    }
    return at;
  };
  // Walk the candidates: a riser steep enough and a level change large enough start a new
  // tread; otherwise the two are one tread, the flatter point standing for it. A gap ends a
  // run of treads.
  // The riser between the run's last tread and the candidate is kept as the candidates
  // advance: scanning from the tread again for each would be quadratic along a long tread.
  std::vector<std::vector<std::size_t>> runs;
  std::size_t scanned = 0, steepest = 0;  // riser(last tread, scanned) is `steepest`
  auto restart = [&](std::size_t tread) { scanned = steepest = tread; };
  auto riser_to = [&](std::size_t c) {
    while (scanned < c)
      if (steepness(++scanned) > steepness(steepest)) steepest = scanned;
    return steepest;
  };
  for (const std::size_t c : candidates) {
    if (runs.empty() || !std::isfinite(steepness(riser_to(c)))) {
      runs.push_back({c});
      restart(c);
      continue;
    }
    std::size_t& last = runs.back().back();
    const bool steep_between =
        steepness(riser_to(c)) >= options.contrast * std::max(steepness(c), steepness(last));
    if (steep_between && std::abs(level[c] - level[last]) >= options.min_height) {
      runs.back().push_back(c);
      restart(c);
    } else if (steepness(c) < steepness(last)) {
      last = c;
      restart(c);
    }
  }
  std::vector<Step> steps;
  for (const std::vector<std::size_t>& treads : runs) {
    for (std::size_t k = 1; k < treads.size(); ++k) {
      const std::size_t a = treads[k - 1], b = treads[k];
      Step step;
      step.s = profile.s[riser(a, b)];
      step.from = profile.s[a];
      step.to = profile.s[b];
      step.level_height = level[b] - level[a];
      step.height_across = step.level_height - 0.5 * (slope[a] + slope[b]) * (step.to - step.from);
      steps.push_back(step);
    }
  }
  return steps;
}

}  // namespace semfield
