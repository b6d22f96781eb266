#include "semfield/render/ray_marcher.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <omp.h>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"

namespace semfield {

void MarchOptions::Check(std::string_view prefix) const {
  if (!(step >= 1e-6 && step <= 10)) ThrowSettingError(prefix, "step", "must be in [1e-6, 10]");
}

void RaySampleBatch::KeepFirstRays(std::size_t n) {
  if (n >= RayCount()) return;
  ray_begin.resize(n + 1);
  const auto samples = static_cast<std::size_t>(ray_begin.back());
  t.resize(samples);
  step.resize(samples);
  position.resize(3 * samples);
}

void MarchRays(std::span<const Ray> rays, const SceneBox& box, const OccupancyGrid* grid,
               const MarchOptions& options, std::uint64_t seed, RaySampleBatch& out,
               std::span<const Eigen::Vector2f> windows) {
  options.Check();
  if (!windows.empty() && windows.size() != rays.size())
    throw std::logic_error("MarchRays: one window per ray");
  const std::int64_t n = static_cast<std::int64_t>(rays.size());
  // Each thread appends its rays' samples to buffers of its own (a vector per ray cost a
  // few allocations per ray); the rays' pieces are then copied out in ray order.
  struct Piece {
    int thread = 0;
    std::size_t offset = 0, count = 0;
  };
  std::vector<Piece> pieces(n);
  std::vector<std::vector<float>> thread_t(omp_get_max_threads()), thread_dt(omp_get_max_threads());
#pragma omp parallel
  {
    const int thread = omp_get_thread_num();
    std::vector<float>& ts = thread_t[thread];
    std::vector<float>& dts = thread_dt[thread];
#pragma omp for schedule(dynamic, 16)
    for (std::int64_t r = 0; r < n; ++r) {
      pieces[r] = {thread, ts.size(), 0};
      const Ray& ray = rays[r];
      const auto span = box.Intersect(ray);
      if (!span) continue;
      const double offset =
          options.stratified ? counter_random::Uniform(counter_random::Hash(seed, r)) : 0.5;
      double first = span->first + (offset - 0.5) * options.step, last = span->second;
      if (!windows.empty()) {
        // Whole intervals of the unwindowed grid that overlap the window (the skip stops one
        // interval short, against rounding; the loop drops that one).
        const double skip = std::floor((windows[r].x() - first) / options.step) - 1;
        if (skip > 0) first += skip * options.step;
        last = std::min<double>(last, windows[r].y());
      }
      for (double start = first; start < last; start += options.step) {
        // Interval [start, start + Δ] clipped to the box; the first one begins at the box.
        const double lo = std::max(start, span->first);
        const double hi = std::min(start + options.step, span->second);
        if (hi <= lo) continue;
        if (!windows.empty() && start + options.step <= windows[r].x()) continue;
        const double mid = 0.5 * (lo + hi);
        if (grid) {
          const OccupancyGrid::Cell cell = grid->At(ray.At(mid));
          if (cell == OccupancyGrid::Cell::kInside) break;
          if (cell == OccupancyGrid::Cell::kEmpty) continue;
        }
        ts.push_back(static_cast<float>(mid));
        dts.push_back(static_cast<float>(hi - lo));
      }
      pieces[r].count = ts.size() - pieces[r].offset;
    }
  }
  out.ray_begin.assign(n + 1, 0);
  for (std::int64_t r = 0; r < n; ++r)
    out.ray_begin[r + 1] = out.ray_begin[r] + static_cast<std::int64_t>(pieces[r].count);
  const std::size_t total = out.ray_begin[n];
  out.t.resize(total);
  out.step.resize(total);
  out.position.resize(3 * total);
#pragma omp parallel for schedule(static)
  for (std::int64_t r = 0; r < n; ++r) {
    const std::int64_t begin = out.ray_begin[r];
    const Piece& piece = pieces[r];
    const float* ts = thread_t[piece.thread].data() + piece.offset;
    const float* dts = thread_dt[piece.thread].data() + piece.offset;
    for (std::size_t k = 0; k < piece.count; ++k) {
      const std::int64_t i = begin + static_cast<std::int64_t>(k);
      out.t[i] = ts[k];
      out.step[i] = dts[k];
      const Eigen::Vector3d p = rays[r].At(out.t[i]);
      out.position[3 * i] = static_cast<float>(p.x());
      out.position[3 * i + 1] = static_cast<float>(p.y());
      out.position[3 * i + 2] = static_cast<float>(p.z());
    }
  }
}

}  // namespace semfield
