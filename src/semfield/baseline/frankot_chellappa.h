#pragma once
// Frankot–Chellappa integration (Frankot & Chellappa 1988): the height whose gradient is
// closest, in the least-squares sense over all frequencies, to a given gradient field,
// solved in the Fourier domain. The field is mirrored to 2H × 2W first (the even extension
// of the height), so that a height which is not periodic — a tilt, a bump near the border —
// is still periodic where the FFT looks, and the border does not ring.
#include "semfield/core/image.h"

namespace semfield {

// dh_dcol(r, c) = ∂h/∂(column), dh_drow(r, c) = ∂h/∂(row) at the pixel centres, in height
// units per pixel (same size, at least 2 × 2, finite). Returns h at the pixel centres with
// zero mean (the integration constant is not determined by the gradient).
FloatImage FrankotChellappa(const FloatImage& dh_dcol, const FloatImage& dh_drow);

}  // namespace semfield
