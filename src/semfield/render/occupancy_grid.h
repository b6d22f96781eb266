#pragma once
// Occupancy grid for empty-space skipping (SPEC §5): 128³ cells over the scene box
// (training coordinates), refreshed from the current field every few steps, as nerfacc's
// estimator does for NeuS. It also marks the cells its last visit found deep inside the solid,
// where a ray ends (see OccupancyOptions::stop_transmittance).
#include <cstdint>
#include <random>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "semfield/core/scene_box.h"
#include "semfield/core/sdf_function.h"

namespace semfield {

struct OccupancyOptions {
  int resolution = 128;      // cells per axis
  double threshold = 0.001;  // keep a cell whose NeuS alpha (one step Δ) exceeds this
  // Exponential moving average of the cell's alpha, per update. SPEC §5 (nerfacc) says 0.95;
  // a cell then takes ~120 visits to forget an alpha of 0.5, longer than our 3000 steps
  // (after step 256 a cell is visited every 2–4 updates), so the early, blurry field's cells
  // stay occupied to the end, several times as many as a fresh refresh keeps. 0.8 forgets
  // in ~28 visits and is more accurate in the same time (measured: bench/README.md
  // "Reconstruction").
  double decay = 0.8;
  int update_interval = 16;  // training steps between updates
  // Updates before this training step visit every cell; later ones, as nerfacc's, a quarter
  // of the cells drawn uniformly plus as many drawn from the occupied ones (all of them if
  // fewer), so an update costs about half a full pass or less.
  int warmup_steps = 256;
  // Early ray termination, our addition (nerfacc's early_stop_eps plays this part when the
  // estimator is given the field): a cell whose every point the last visit found at SDF
  // below −ln(1/ε)/s, with ε this value, lies where a ray that has crossed the surface keeps
  // less than ε of its transmittance (NeuS: T ≈ σ(s·f) past a surface), so rays end at it.
  // Without it a third of a step's samples lay behind the surface. 0 turns it off.
  double stop_transmittance = 1e-4;

  void Check(std::string_view prefix = {}) const;
};

class OccupancyGrid {
 public:
  OccupancyGrid(const SceneBox& box, const OccupancyOptions& options);

  // One refresh: each visited cell's value becomes max(decay·value, α), with α the NeuS
  // alpha of a step Δ against the ray (cos = −1, the largest α any ray direction gives) at a
  // random point of the cell; `all_cells` visits every cell, otherwise the sample of
  // OccupancyOptions::warmup_steps (unvisited cells keep their value). The SDF there is first
  // reduced by the cell's half-diagonal (the field is close to 1-Lipschitz), so a cell the surface
  // passes through stays occupied even when s is large and the random point lies away from the
  // surface; this is our addition to nerfacc's rule, which can lose thin surfaces at high s.
  // A visited cell's inside mark is set anew from the same SDF value (no average: a mark must
  // follow the current field).
  void Update(const SdfFunction& sdf, double s, double step, std::mt19937_64& rng,
              bool all_cells = true);

  // What a ray does at p: skip an empty cell, sample an occupied one, end in one marked
  // deep inside the solid. One cell lookup (the marcher's inner loop).
  enum class Cell : std::uint8_t { kEmpty, kOccupied, kInside };
  Cell At(const Eigen::Vector3d& p) const;
  bool Occupied(const Eigen::Vector3d& p) const { return occupied_[CellOf(p)]; }
  bool Inside(const Eigen::Vector3d& p) const { return inside_[CellOf(p)]; }
  double OccupiedFraction() const;
  const SceneBox& box() const { return box_; }
  int resolution() const { return options_.resolution; }
  std::size_t CellCount() const { return values_.size(); }
  const std::vector<std::uint8_t>& inside() const { return inside_; }

  // The grid's state for checkpoints: the cells' float values (native byte order), then their
  // inside marks, one byte each. SetState takes a state of StateSize() bytes (std::logic_error
  // otherwise) and leaves the occupied flags as they were until RefreshBits derives them from
  // the values (which a grid that has never been updated must not do: it starts all occupied).
  std::size_t StateSize() const { return values_.size() * (sizeof(float) + 1); }
  std::vector<std::byte> State() const;
  void SetState(std::span<const std::byte> state);
  void RefreshBits();

 private:
  std::size_t CellOf(const Eigen::Vector3d& p) const;

  SceneBox box_;
  OccupancyOptions options_;
  std::vector<float> values_;
  std::vector<std::uint8_t> occupied_;
  std::vector<std::uint8_t> inside_;
};

}  // namespace semfield
