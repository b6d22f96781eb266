#pragma once
// A height field from its slopes on an arbitrary set of pixels: the least-squares (screened
// Poisson) integration of Agrawal, Raskar & Chellappa (2006) in its simplest robust form. Each
// pair of neighbouring pixels that both have a slope gives one equation, their height
// difference equal to the mean of their slopes along the pair; the heights minimise the
// weighted sum of the squared misfits, with Huber weights re-estimated a few times so that the
// non-integrable parts a slope field carries (shadow rims, noise at grazing incidence) bend
// the surface less than they would in plain least squares. Unlike Frankot–Chellappa's
// Fourier solution it needs no periodic extension: the image border and masked pixels are
// natural boundaries (no equation crosses them), and separate regions are integrated each on
// its own.
#include <cstdint>
#include <string_view>
#include <vector>

#include "semfield/core/image.h"

namespace semfield {

struct SlopeIntegrationOptions {
  // Reweighted solves after the first; 0: plain least squares.
  int robust_iterations = 3;
  // Huber threshold in robust standard deviations of the misfits (1.4826·median |misfit|).
  double huber_sigmas = 1.345;

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

struct IntegratedHeight {
  // At the pixel centres, in the slopes' height unit times pixels; NaN where there is no
  // surface, the pixel has no neighbour to be integrated with, or its region has no slope
  // (kFill pixels alone know no height). Each connected region has zero
  // mean (the slopes leave its offset free).
  FloatImage height;
  std::int64_t pixels = 0, equations = 0, regions = 0;
  // Per pixel (row-major), the region 0 … regions − 1 its height belongs to; −1 for none.
  std::vector<int> region;
  std::int64_t filled = 0;  // kFill pixels given a height
  double rms_misfit = 0;    // of the last solve's slope equations, height units
};

// What `IntegrateSlopes` knows of a pixel.
enum PixelKind : std::uint8_t {
  kNoSurface = 0,  // left out (no signal): no height
  kSlope = 1,      // its slope is known
  kFill = 2,       // surface without a slope (a shadowed pixel): a height interpolated
                   // from its neighbours (each pair with it asks for no height difference)
};

// dh_dcol(r, c) = ∂h/∂(column), dh_drow(r, c) = ∂h/∂(row), per pixel; used where `kinds` says
// kSlope (and they are finite). Same sizes (std::invalid_argument otherwise).
IntegratedHeight IntegrateSlopes(const FloatImage& dh_dcol, const FloatImage& dh_drow,
                                 const ByteImage& kinds,
                                 const SlopeIntegrationOptions& options = {});

}  // namespace semfield
