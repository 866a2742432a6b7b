#pragma once
// Encoder model: quantization plus optional seeded Gaussian noise, drawn from the plant state's
// robots::RandomSource, so a run replays bit for bit on any machine.

#include "hil/robots/random.hpp"
#include "hil/robots/robot.hpp"

#include <cstdint>

namespace hil::plant {

// Reading of one encoder: round((q + σ·n) / resolution) · resolution, n ~ N(0, 1).
// Returns the count; the position is count × resolution.
[[nodiscard]] std::int64_t encoder_count(double q, double resolution, double noise_counts,
                                         hil::robots::RandomSource& noise) noexcept;

void read_encoders(const hil::robots::ActuatorVector& q, const hil::robots::ActuatorVector& resolution,
                   const hil::robots::ActuatorVector& noise_counts, hil::robots::RandomSource& noise,
                   hil::robots::ActuatorVector& reading) noexcept;

}  // namespace hil::plant
