#pragma once
// The detector-side metrics of SPEC §10.
#include <vector>

#include "semfield/core/image.h"
#include "semfield/physics/bse_model.h"

namespace semfield {

// E_BSE = (1/(K·T)) Σ_i Σ_q |F_i(θ_q, φ_i; Φ̄) − F_i(θ_q, φ_i; Φ̂)|, θ_q = q·60°/T, q = 0…T−1.
double BseModelError(const BseForwardModel& model, const BseParameters& truth,
                     const BseParameters& estimate, int T = 600);

// S_shadow = 100·(1 − (1/(K·P)) Σ_i Σ_u Σ_v|ψ̄ − ψ̂| / Σ_v(ψ̄ + ψ̂)) over P views u, K segments
// i and the pixels v of each map. maps[u][i]; pixels where either map is NaN are left out; a
// view and segment whose maps are both zero counts as a perfect match.
double ShadowScore(const std::vector<std::vector<FloatImage>>& truth,
                   const std::vector<std::vector<FloatImage>>& estimate);

}  // namespace semfield
