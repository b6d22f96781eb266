#include "semfield/render/occupancy_grid.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "semfield/core/counter_random.h"
#include "semfield/core/error.h"
#include "semfield/render/neus.h"

namespace semfield {

void OccupancyOptions::Check(std::string_view prefix) const {
  if (resolution < 1 || resolution > 1024)
    ThrowSettingError(prefix, "resolution", "must be in [1, 1024]");
  if (!(threshold >= 0 && threshold <= 0.999))
    ThrowSettingError(prefix, "threshold", "must be in [0, 0.999]");
  if (!(decay >= 0 && decay <= 1)) ThrowSettingError(prefix, "decay", "must be in [0, 1]");
  if (update_interval < 1 || update_interval > 1000000)
    ThrowSettingError(prefix, "update_interval", "must be in [1, 1000000]");
  if (warmup_steps < 0 || warmup_steps > 1000000)
    ThrowSettingError(prefix, "warmup_steps", "must be in [0, 1000000]");
  if (!(stop_transmittance >= 0 && stop_transmittance <= 0.999))
    ThrowSettingError(prefix, "stop_transmittance", "must be in [0, 0.999]");
}

OccupancyGrid::OccupancyGrid(const SceneBox& box, const OccupancyOptions& options)
    : box_(box), options_(options) {
  box.Check();
  options.Check();
  const size_t cells =
      static_cast<size_t>(options.resolution) * options.resolution * options.resolution;
  // Every cell is occupied until the first update, which alone then decides (values 0).
  values_.assign(cells, 0.0f);
  occupied_.assign(cells, 1);
  inside_.assign(cells, 0);
}

void OccupancyGrid::Update(const SdfFunction& sdf, double s, double step, std::mt19937_64& rng,
                           bool all_cells) {
  const int R = options_.resolution;
  const std::size_t cells = values_.size();
  std::vector<std::uint32_t> visit;
  if (!all_cells) {
    const std::size_t quarter = std::max<std::size_t>(cells / 4, 1);
    std::vector<std::uint32_t> occupied;
    for (std::size_t i = 0; i < cells; ++i)
      if (occupied_[i]) occupied.push_back(static_cast<std::uint32_t>(i));
    std::uniform_int_distribution<std::uint32_t> any(0, static_cast<std::uint32_t>(cells - 1));
    visit.reserve(quarter + std::min(quarter, occupied.size()));
    for (std::size_t k = 0; k < quarter; ++k) visit.push_back(any(rng));
    if (occupied.size() <= quarter) {
      visit.insert(visit.end(), occupied.begin(), occupied.end());
    } else {
      std::uniform_int_distribution<std::size_t> pick(0, occupied.size() - 1);
      for (std::size_t k = 0; k < quarter; ++k) visit.push_back(occupied[pick(rng)]);
    }
  }
  const std::size_t n = all_cells ? cells : visit.size();
  auto cell_of = [&](std::size_t k) { return all_cells ? k : visit[k]; };
  const Eigen::Vector3d cell = (box_.hi - box_.lo) / R;
  const double half_diagonal = 0.5 * cell.norm();
  // Inside when the SDF at the point plus the half-diagonal (the field is close to
  // 1-Lipschitz) is still below −ln(1/ε)/s.
  const double eps = options_.stop_transmittance;
  const double inside_below = eps > 0 ? -(half_diagonal + std::log(1.0 / eps) / s)
                                      : -std::numeric_limits<double>::infinity();
  const std::uint64_t seed = rng();
  std::vector<float> points(3 * n), values(n);
  std::vector<std::uint8_t> inside(n);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(n); ++k) {
    const std::size_t i = cell_of(k);
    const int x = static_cast<int>(i % R), y = static_cast<int>((i / R) % R),
              z = static_cast<int>(i / (std::size_t(R) * R));
    const std::uint64_t h = counter_random::Hash(seed, static_cast<std::uint64_t>(k));
    const Eigen::Vector3d u(counter_random::Uniform(counter_random::Mix(h)),
                            counter_random::Uniform(counter_random::Mix(h + 1)),
                            counter_random::Uniform(counter_random::Mix(h + 2)));
    for (int a = 0; a < 3; ++a)
      points[3 * k + a] =
          static_cast<float>(box_.lo[a] + (Eigen::Vector3i(x, y, z)[a] + u[a]) * cell[a]);
  }
  sdf(points.data(), n, values.data());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(n); ++k) {
    inside[k] = values[k] < inside_below;
    const double nearest = std::max(std::abs(static_cast<double>(values[k])) - half_diagonal, 0.0);
    values[k] = static_cast<float>(NeusAlpha<double>(nearest, -1.0, step, s, 0.0).alpha);
  }
  // Serial: a cell drawn twice takes the larger of its two values and is inside only if both
  // visits found it so (all of a sample's cells are set first, then each visit can clear).
  const float decay = static_cast<float>(options_.decay);
  if (all_cells) {
    for (std::size_t i = 0; i < cells; ++i) {
      values_[i] = std::max(values_[i] * decay, values[i]);
      inside_[i] = inside[i];
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) inside_[visit[k]] = 1;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = visit[k];
      values_[i] = std::max(values_[i] * decay, values[k]);
      inside_[i] &= inside[k];
    }
  }
  RefreshBits();
}

void OccupancyGrid::RefreshBits() {
  const float threshold = static_cast<float>(options_.threshold);
  for (size_t i = 0; i < values_.size(); ++i) occupied_[i] = values_[i] > threshold;
}

std::size_t OccupancyGrid::CellOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = box_.ToUnit(p) * options_.resolution;
  const int R = options_.resolution;
  const int x = std::clamp(static_cast<int>(std::floor(u.x())), 0, R - 1);
  const int y = std::clamp(static_cast<int>(std::floor(u.y())), 0, R - 1);
  const int z = std::clamp(static_cast<int>(std::floor(u.z())), 0, R - 1);
  return (static_cast<size_t>(z) * R + y) * R + x;
}

OccupancyGrid::Cell OccupancyGrid::At(const Eigen::Vector3d& p) const {
  const std::size_t i = CellOf(p);
  if (inside_[i]) return Cell::kInside;
  return occupied_[i] ? Cell::kOccupied : Cell::kEmpty;
}

double OccupancyGrid::OccupiedFraction() const {
  return static_cast<double>(std::count(occupied_.begin(), occupied_.end(), 1)) / occupied_.size();
}

std::vector<std::byte> OccupancyGrid::State() const {
  std::vector<std::byte> state(StateSize());
  std::memcpy(state.data(), values_.data(), values_.size() * sizeof(float));
  std::memcpy(state.data() + values_.size() * sizeof(float), inside_.data(), inside_.size());
  return state;
}

void OccupancyGrid::SetState(std::span<const std::byte> state) {
  if (state.size() != StateSize()) throw std::logic_error("OccupancyGrid::SetState: wrong size");
  std::memcpy(values_.data(), state.data(), values_.size() * sizeof(float));
  std::memcpy(inside_.data(), state.data() + values_.size() * sizeof(float), inside_.size());
}

}  // namespace semfield
