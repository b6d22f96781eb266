#pragma once
// Refinement of a fused stereo mesh by the shading of the SE images themselves: the normals
// the secondary-electron yield says, across the views that see each vertex, then positions
// that take their detail from those normals and their shape from the mesh.
//
// The SE yield grows with the incidence θ between the surface normal and the beam (the
// secant law, SE ∝ 1/cosⁿθ, SPEC §9) and the Everhart–Thornley detector at the chamber's
// side adds a weak directional term. Both depend only on the normal in the camera frame m,
// and scale with the surface's own yield (its albedo A), so at a vertex seen by views k
//   log I_k = a + log f(m_k) + g_k,   log f(m) = −n·log m_z + c·P(m_x, m_y)
// with a = log A unknown per vertex, P the monomials of degree 1 and 2, and g_k a brightness
// of each view. The albedo cancels between views: what remains constrains the normal, along
// the directions the views' tilts span. f and g are calibrated on the fused mesh's own
// (smoothed) normals, which are noisy but unbiased, as NFH-SEM calibrates its BSE model; then
// each vertex's normal is fitted, with the mesh normal as a prior where the views say
// little. Positions follow as in Nehab et al. 2005 ("Efficiently combining positions and
// normals"): each vertex moves along its normal so that its edges lie in the fitted tangent
// planes, held to the fused position at long wavelengths; a vertex too few views see takes
// its smoothed normal, the prior alone. (At small incidence n acts as the quadratic terms do, and
// the linear terms as the views' brightness: only their sums are determined, which is all the fit
// needs.)
#include <string_view>
#include <vector>

#include "semfield/core/triangle_mesh.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct SeShadingOptions {
  double exponent = 1.0;          // start of the secant exponent n (learned from the mesh)
  double max_incidence_deg = 70;  // a view seeing a vertex more obliquely than this is not used
  int min_views = 3;              // a vertex seen unoccluded by fewer keeps its mesh normal
  double prior_deg = 10;          // spread of the fused mesh's smoothed normals (the prior)
  double log_noise = 0.05;        // σ of log SE about the model (noise, texture, edges)
  // Wavelength, in mesh edges, above which the fused positions hold; shorter detail
  // follows the SE normals.
  double detail_wavelength = 60;
  int rounds = 4;  // fit normals and move the vertices this many times (calibrated in the first)
  double image_blur_px = 0.7;  // σ of the Gaussian the SE images are sampled through

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct SeShadingStats {
  double exponent = 0;                   // secant exponent learned (last round)
  std::vector<double> directional;       // c of P = (m_x, m_y, m_x², m_x m_y, m_y²)
  std::vector<double> view_brightness;   // exp(g_k) per view (first view 1)
  std::size_t vertices = 0, fitted = 0;  // of the mesh; whose normal the views determined
  double median_views = 0;               // unoccluded views per fitted vertex
  double rms_log_residual_mesh = 0;      // of log I about the model with the mesh normals
  double rms_log_residual_fitted = 0;    //   ... and with the fitted normals (last round)
  double median_normal_change_deg = 0;   // fitted against the mesh normals (last round)
  double rms_displacement = 0;           // of the vertices, scene units (all rounds)
  double seconds = 0;
};

// The refined mesh (same triangles). InputError if the dataset has no SE images.
TriangleMesh RefineWithSeShading(const TriangleMesh& fused, const Dataset& dataset,
                                 const SeShadingOptions& options, SeShadingStats* stats = nullptr);

}  // namespace semfield
