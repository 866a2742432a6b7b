#pragma once
// The one generator of every random draw of the models and the plant (a machine's mismatch, encoder
// noise): small, portable and copyable as part of a state, so a seed means the same numbers with
// any compiler and standard library (std::normal_distribution is implementation-defined).

#include <cstdint>

namespace hil::robots {

// xoshiro256** (Blackman & Vigna), seeded through splitmix64.
class RandomSource {
 public:
  explicit RandomSource(std::uint64_t seed = 1) noexcept;
  std::uint64_t next() noexcept;
  // Uniform in (0, 1), never 0 so that log() is finite.
  double uniform() noexcept;
  // Standard normal (Box-Muller, both values used).
  double gaussian() noexcept;

 private:
  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace hil::robots
