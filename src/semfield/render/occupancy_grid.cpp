#include "semfield/render/occupancy_grid.h"

#include <algorithm>
#include <cmath>

#include "semfield/core/error.h"
#include "semfield/render/neus.h"

namespace semfield {

void OccupancyOptions::Check() const {
  if (resolution < 1 || resolution > 1024)
    ThrowSettingError("occupancy.resolution", "must be in [1, 1024]");
  if (!(threshold >= 0 && threshold < 1))
    ThrowSettingError("occupancy.threshold", "must be in [0, 1)");
  if (!(decay >= 0 && decay <= 1)) ThrowSettingError("occupancy.decay", "must be in [0, 1]");
  if (update_interval < 1) ThrowSettingError("occupancy.update_interval", "must be at least 1");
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
}

void OccupancyGrid::Update(const SdfBatch& sdf, double s, double step, std::mt19937_64& rng) {
  const int R = options_.resolution;
  const size_t cells = values_.size();
  const Eigen::Vector3d cell = (box_.hi - box_.lo) / R;
  const double half_diagonal = 0.5 * cell.norm();
  std::vector<float> points(3 * cells), values(cells);
  std::uniform_real_distribution<float> jitter(0.0f, 1.0f);
  for (size_t i = 0; i < cells; ++i) {
    const int x = static_cast<int>(i % R), y = static_cast<int>((i / R) % R),
              z = static_cast<int>(i / (size_t(R) * R));
    points[3 * i] = static_cast<float>(box_.lo.x() + (x + jitter(rng)) * cell.x());
    points[3 * i + 1] = static_cast<float>(box_.lo.y() + (y + jitter(rng)) * cell.y());
    points[3 * i + 2] = static_cast<float>(box_.lo.z() + (z + jitter(rng)) * cell.z());
  }
  sdf(points.data(), cells, values.data());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(cells); ++i) {
    const double nearest = std::max(std::abs(static_cast<double>(values[i])) - half_diagonal, 0.0);
    const double alpha = NeusAlpha<double>(nearest, -1.0, step, s, 0.0).alpha;
    values_[i] =
        std::max(values_[i] * static_cast<float>(options_.decay), static_cast<float>(alpha));
  }
  RefreshBits();
}

void OccupancyGrid::RefreshBits() {
  const float threshold = static_cast<float>(options_.threshold);
  for (size_t i = 0; i < values_.size(); ++i) occupied_[i] = values_[i] > threshold;
}

bool OccupancyGrid::Occupied(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d u = box_.ToUnit(p) * options_.resolution;
  const int R = options_.resolution;
  const int x = std::clamp(static_cast<int>(std::floor(u.x())), 0, R - 1);
  const int y = std::clamp(static_cast<int>(std::floor(u.y())), 0, R - 1);
  const int z = std::clamp(static_cast<int>(std::floor(u.z())), 0, R - 1);
  return occupied_[(static_cast<size_t>(z) * R + y) * R + x];
}

double OccupancyGrid::OccupiedFraction() const {
  return static_cast<double>(std::count(occupied_.begin(), occupied_.end(), 1)) / occupied_.size();
}

}  // namespace semfield
