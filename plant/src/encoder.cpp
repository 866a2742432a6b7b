#include "hil/plant/encoder.hpp"

#include <cmath>

namespace hil::plant {

std::int64_t encoder_count(double q, double resolution, double noise_counts, robots::RandomSource& noise) noexcept {
  double counts = q / resolution;
  if (noise_counts > 0.0) counts += noise_counts * noise.gaussian();
  return std::llround(counts);
}

void read_encoders(const hil::robots::ActuatorVector& q, const hil::robots::ActuatorVector& resolution,
                   const hil::robots::ActuatorVector& noise_counts, robots::RandomSource& noise,
                   hil::robots::ActuatorVector& reading) noexcept {
  reading.resize(q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    reading[i] = static_cast<double>(encoder_count(q[i], resolution[i], noise_counts[i], noise)) * resolution[i];
  }
}

}  // namespace hil::plant
