#pragma once
// Occupancy grid for empty-space skipping (SPEC §5): 128³ cells over the scene box
// (training coordinates), refreshed from the current field every few steps, as nerfacc's
// estimator does for NeuS.
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/scene_box.h"

namespace semfield {

struct OccupancyOptions {
  int resolution = 128;      // cells per axis
  double threshold = 0.001;  // keep a cell whose NeuS alpha (one step Δ) exceeds this
  double decay = 0.95;       // exponential moving average of the cell's alpha, per update
  int update_interval = 16;  // training steps between updates
  // Updates before this training step visit every cell; later ones, as nerfacc's, a quarter
  // of the cells drawn uniformly plus as many drawn from the occupied ones (all of them if
  // fewer), so an update costs about half a full pass or less.
  int warmup_steps = 256;

  void Check() const;
};

class OccupancyGrid {
 public:
  // Evaluates the SDF at n points (xyz interleaved, training units).
  using SdfBatch = std::function<void(const float* points, std::size_t n, float* sdf)>;

  OccupancyGrid(const SceneBox& box, const OccupancyOptions& options);

  // One refresh: each visited cell's value becomes max(decay·value, α), with α the NeuS
  // alpha of a step Δ against the ray (cos = −1, the largest α any ray direction gives) at a
  // random point of the cell; `all_cells` visits every cell, otherwise the sample of
  // OccupancyOptions::warmup_steps (unvisited cells keep their value). The SDF there is first
  // reduced by the cell's half-diagonal (the field is close to 1-Lipschitz), so a cell the surface
  // passes through stays occupied even when s is large and the random point lies away from the
  // surface; this is our addition to nerfacc's rule, which can lose thin surfaces at high s.
  void Update(const SdfBatch& sdf, double s, double step, std::mt19937_64& rng,
              bool all_cells = true);

  bool Occupied(const Eigen::Vector3d& p) const;
  double OccupiedFraction() const;
  const SceneBox& box() const { return box_; }
  int resolution() const { return options_.resolution; }
  // Raw cell values and occupancy bits, for checkpoints.
  std::vector<float>& values() { return values_; }
  const std::vector<float>& values() const { return values_; }
  void RefreshBits();

 private:
  SceneBox box_;
  OccupancyOptions options_;
  std::vector<float> values_;
  std::vector<std::uint8_t> occupied_;
};

}  // namespace semfield
