#pragma once
// Counter-based random numbers: every value is a hash of its coordinates (seed, view, pixel,
// step, purpose), so results do not depend on how OpenMP splits the work, and a run resumed
// at step k draws what the uninterrupted run drew.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace semfield::counter_random {

inline std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline std::uint64_t Hash(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0,
                          std::uint64_t d = 0) {
  return Mix(Mix(Mix(Mix(a) ^ b) ^ c) ^ d);
}

// Uniform in [0, 1).
inline double Uniform(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Standard normal from two hashes (Box–Muller).
inline double Gaussian(std::uint64_t h1, std::uint64_t h2) {
  const double u1 = 1.0 - Uniform(h1);  // (0, 1]
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * Uniform(h2));
}

}  // namespace semfield::counter_random
