#pragma once
// Sampled Gaussian kernel for separable blurs.
#include <cmath>
#include <vector>

namespace semfield {

// Weights at offsets −r…r (r = ⌈3σ⌉, σ > 0 in samples), normalised to sum to 1.
inline std::vector<float> GaussianKernel(double sigma) {
  const int radius = static_cast<int>(std::ceil(3 * sigma));
  std::vector<float> kernel(2 * radius + 1);
  double sum = 0;
  for (int k = -radius; k <= radius; ++k)
    sum += kernel[k + radius] = static_cast<float>(std::exp(-0.5 * k * k / (sigma * sigma)));
  for (float& k : kernel) k = static_cast<float>(k / sum);
  return kernel;
}

}  // namespace semfield
