#pragma once
// Order statistics of samples, taken by value (partially sorted in the copy), and their RMS.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace semfield {

// The upper median: the value at rank n/2 once sorted; 0 for no values.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// The value at rank ⌊fraction·(n − 1)⌋ once sorted, fraction in [0, 1]; `values` not empty.
inline double Percentile(std::vector<double> values, double fraction) {
  const auto k = static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

// The root mean square of the values; 0 for no values.
inline double Rms(const std::vector<double>& values) {
  double sum = 0;
  for (const double v : values) sum += v * v;
  return values.empty() ? 0 : std::sqrt(sum / static_cast<double>(values.size()));
}

}  // namespace semfield
