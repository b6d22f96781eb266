#pragma once
// Secondary-electron image model of the simulator (SPEC §9): the image the multi-view
// stereo step matches, so it needs a surface-fixed texture besides the tilt contrast.
//
//   SE = a·δ₀(x) / cosⁿ(min(θ, θ_max)) + edge·blur(convex curvature, depth-step edges)
//        + side·max(m·s, 0)
// with θ the angle between the normal and the beam, δ₀ a fine albedo texture fixed to the
// surface, s the direction of the Everhart–Thornley detector at the side of the chamber.
#include <cstdint>
#include <string_view>

#include <Eigen/Core>

#include "semfield/core/image.h"

namespace semfield {

struct SeOptions {
  double gain = 0.3;             // a: signal at normal incidence, 0..1
  double exponent = 1.0;         // n of 1/cosⁿθ
  double max_tilt_deg = 70.0;    // θ is clamped here so that grazing walls stay finite
  double edge_gain = 0.35;       // brightness added at convex edges, 0..1
  double edge_length_um = 0.5;   // curvature κ (1/µm) times this, clamped to 1, is an edge
  double edge_step_um = 0.2;     // a z-depth jump above this to a neighbour is a step edge
  double edge_blur_um = 0.25;    // σ of the Gaussian that spreads edge brightness (escape range)
  double side_gain = 0.08;       // weak side-detector term; 0 disables it
  double side_polar_deg = 60.0;  // side detector direction from the beam axis
  double side_azimuth_deg = 180.0;     // counter-clockwise from image x (180: left of the image)
  double texture_amplitude = 0.15;     // relative albedo variation of δ₀
  double texture_wavelength_um = 0.6;  // finest feature of δ₀
  double noise_sigma = 2.0 / 255.0;    // additive Gaussian noise, intensity units

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

// Albedo δ₀ at a surface point (µm): 1 + amplitude·(two octaves of 3D value noise in
// [−1, 1]), the same for every view so that stereo can match it.
double SeAlbedo(const SeOptions& options, const Eigen::Vector3d& point_um, std::uint64_t seed);

// One view's maps, all H×W. normal_*: the normal in the §6 camera frame (x right, y up, z
// toward the detector), NaN where the pixel sees nothing; z_depth in µm.
struct SeInputs {
  const FloatImage* normal_x;
  const FloatImage* normal_y;
  const FloatImage* normal_z;
  const FloatImage* z_depth_um;
  const FloatImage* albedo;
  double pixel_size_um;
};

// Noise-free SE signal (0 where the pixel sees nothing), not clamped.
FloatImage RenderSeSignal(const SeOptions& options, const SeInputs& inputs);

}  // namespace semfield
