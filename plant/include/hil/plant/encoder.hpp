#pragma once
// Encoder model: quantization plus optional seeded Gaussian noise. The generator is small,
// portable and part of the plant state, so a run replays bit for bit on any machine (the
// standard library's normal_distribution is implementation-defined).

#include "hil/robots/robot.hpp"

#include <cstdint>

namespace hil::plant {

// xoshiro256** (Blackman & Vigna), seeded through splitmix64.
class NoiseGenerator {
 public:
  explicit NoiseGenerator(std::uint64_t seed = 1) noexcept;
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

// Reading of one encoder: round((q + σ·n) / resolution) · resolution, n ~ N(0, 1).
// Returns the count; the position is count × resolution.
[[nodiscard]] std::int64_t encoder_count(double q, double resolution, double noise_counts,
                                         NoiseGenerator& noise) noexcept;

void read_encoders(const hil::robots::ActuatorVector& q, const hil::robots::ActuatorVector& resolution,
                   const hil::robots::ActuatorVector& noise_counts, NoiseGenerator& noise,
                   hil::robots::ActuatorVector& reading) noexcept;

}  // namespace hil::plant
