#pragma once
// Seeded random numbers that give the same bits on every platform. The one home of the
// project's random streams:
//  - std::mt19937_64 (its sequence is fixed by the standard) with UnitFromBits and
//    StandardNormal (Box-Muller), for model set-up (grains, pole layout, motion, start states);
//  - GaussianSource: xoshiro256** (Blackman & Vigna) seeded through std::seed_seq/mt19937_64,
//    both Box-Muller branches, for long noise streams (electronics).
// std::uniform_real_distribution and std::normal_distribution are implementation-defined and
// are not used.

#include <cmath>
#include <cstdint>
#include <random>

namespace xmr {

// Uniform in [0, 1) from the top 53 bits of a 64-bit engine output.
inline double UnitFromBits(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }
// Uniform in (0, 1]: never 0, so that log() is finite.
inline double OpenUnitFromBits(uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 1.0) * 0x1.0p-53;
}

// A standard normal deviate from two outputs of the engine (Box-Muller, cosine branch).
inline double StandardNormal(std::mt19937_64& rng) {
  const double u1 = OpenUnitFromBits(rng());
  const double u2 = UnitFromBits(rng());
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

class GaussianSource {
 public:
  explicit GaussianSource(uint64_t seed) {
    std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), 0x9e3779b9u};
    std::mt19937_64 rng(seq);
    for (auto& s : s_) s = rng();
  }
  // Uniform in [0, 1).
  double Uniform() { return UnitFromBits(NextBits()); }
  // Standard normal.
  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = OpenUnitFromBits(NextBits());
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(6.283185307179586 * u2);
    has_spare_ = true;
    return r * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t NextBits() {
    auto rotl = [](uint64_t x, int k) { return (x << k) | (x >> (64 - k)); };
    const uint64_t result = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace xmr
