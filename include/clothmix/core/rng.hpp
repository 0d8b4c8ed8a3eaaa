#pragma once
// An explicit, seeded random engine whose output is fixed by this code alone (not by the standard
// library's distributions), so results are bit-identical across compilers and platforms.
// xoshiro256** seeded through splitmix64; normals by the Box–Muller transform.
#include <array>
#include <cstdint>

namespace clothmix {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1);
  /// Next 64 random bits.
  std::uint64_t next_u64();
  /// Uniform in [0, 1) with 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal N(0, 1).
  double normal();
  /// Uniform integer in [0, n) (n > 0), without modulo bias.
  std::uint64_t below(std::uint64_t n);
  /// An independent engine for a sub-task, derived deterministically from this one's seed.
  Rng split(std::uint64_t stream) const;

 private:
  std::array<std::uint64_t, 4> s_{};
  std::uint64_t seed_ = 0;
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace clothmix
