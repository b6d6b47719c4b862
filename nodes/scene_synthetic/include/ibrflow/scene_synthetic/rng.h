// Random numbers that are the same on every machine and library version:
// std::mt19937's sequence is fixed by the standard, the distributions on top
// of it are written here (libstdc++'s std::*_distribution may change), and a
// stateless integer hash serves the procedural textures.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace ibrflow::scene_synthetic {

class Rng {
 public:
  // One stream per (seed, purpose), so adding draws to one part of the
  // generator does not shift the others.
  Rng(std::uint32_t seed, std::uint32_t stream) {
    std::seed_seq seq{seed, stream, 0x5eedu};
    g_.seed(seq);
  }
  // [0, 1) with 53 random bits.
  double uniform() {
    const std::uint64_t a = g_() >> 5, b = g_() >> 6;
    return static_cast<double>(a * 67108864ull + b) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // [0, n): multiply-shift, bias below 2^-32.
  std::uint32_t index(std::uint32_t n) {
    return static_cast<std::uint32_t>((static_cast<std::uint64_t>(g_()) * n) >> 32);
  }
  // Standard normal by Box-Muller (one value per call, no cached pair, so
  // the stream position depends only on the number of calls).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  bool chance(double p) { return uniform() < p; }

 private:
  std::mt19937 g_;
};

// splitmix64 finaliser: a well-mixed 64-bit hash of a 64-bit key.
inline std::uint64_t hash64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// Hash of an integer lattice point to [0, 1).
inline double hash01(std::int64_t x, std::int64_t y, std::uint64_t salt) {
  const std::uint64_t k =
      hash64(salt ^ hash64(static_cast<std::uint64_t>(x) * 0x9E3779B1ull + hash64(static_cast<std::uint64_t>(y))));
  return static_cast<double>(k >> 11) * 0x1.0p-53;
}

}  // namespace ibrflow::scene_synthetic
