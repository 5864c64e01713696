#pragma once
// Deterministic randomness for the simulator: a hash to derive independent
// seeds from (scene seed, frame, camera, row), a small counter-based
// generator, and Gaussian samples from a quantile table. Integer arithmetic
// plus one table, so frames do not depend on how a standard library
// implements its distributions (std:: leaves that open).
#include <array>
#include <cstdint>

namespace multiscope::sim {

// splitmix64's finaliser: a bijective 64-bit mix with good avalanche.
constexpr uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A seed for one stream, from the values that identify it.
constexpr uint64_t stream_seed(uint64_t a, uint64_t b = 0, uint64_t c = 0, uint64_t d = 0) {
  return mix64(mix64(mix64(mix64(a) ^ b) ^ c) ^ d);
}

// Standard normal quantiles at (i + 0.5) / 65536: a Gaussian sample from 16
// random bits (tails reach 4.3 sigma, enough for sensor noise and textures).
const std::array<float, 65536>& normal_quantiles();

// splitmix64 as a generator: one mix per 64 random bits.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ull;
    uint64_t x = state_;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  float normal() { return normal_quantiles()[next() & 0xFFFF]; }

 private:
  uint64_t state_;
};

}  // namespace multiscope::sim
