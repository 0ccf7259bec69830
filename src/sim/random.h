// Random numbers for the simulators: counter-based streams, so that a result depends only on
// (seed, frame, row, purpose) and never on thread scheduling or on which frames were simulated.
//
// The samplers are written here rather than taken from <random> because the standard ones are
// too slow for per-pixel use with a different mean at every pixel (std::poisson_distribution
// rebuilds its tables for each new mean: ~280 ns a sample, 86 ms for one 640x480 frame).
// Both are exact methods, not approximations.
#pragma once

#include <cmath>
#include <cstdint>

namespace darkslam::sim {

// What a stream is used for; part of the stream key so that streams never overlap.
enum class Stream : uint64_t { ShotNoise = 1, ReadNoise = 2, RowNoise = 3, Dsnu = 4, Prnu = 5, Scene = 6, Trajectory = 7 };

// xoshiro256++ (Blackman & Vigna 2019) seeded through splitmix64 from a stream key.
class Rng {
 public:
  Rng(uint64_t seed, Stream stream, uint64_t a = 0, uint64_t b = 0);

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Marsaglia polar method; the second value is kept for the next call).
  double normal();
  // Poisson with mean `mean` >= 0: inversion by sequential search below 10, Hörmann's
  // transformed rejection with squeeze (PTRS, Insurance: Mathematics and Economics 12, 1993)
  // above; the same split numpy uses.
  int64_t poisson(double mean);

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace darkslam::sim
