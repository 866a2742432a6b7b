// Encoders: readings are exact multiples of the resolution, within half a count of the truth
// without noise; the noise has the stated standard deviation (its generator: tests/robots/test_random.cpp).

#include "hil/plant/encoder.hpp"
#include "hil/plant/plant.hpp"
#include "plant_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace hil::plant::test {
namespace {

TEST(EncoderCount, RoundsToTheNearestCount) {
  robots::RandomSource g;
  EXPECT_EQ(encoder_count(0.0, 1e-7, 0.0, g), 0);
  EXPECT_EQ(encoder_count(3.4e-7, 1e-7, 0.0, g), 3);
  EXPECT_EQ(encoder_count(3.6e-7, 1e-7, 0.0, g), 4);
  EXPECT_EQ(encoder_count(-3.6e-7, 1e-7, 0.0, g), -4);
  // A rotary encoder far from zero: 1.3 rad at 2^18·22 counts/rev.
  const double res = 2.0 * std::numbers::pi / (262144.0 * 22.0);
  EXPECT_EQ(encoder_count(1.3, res, 0.0, g), std::llround(1.3 / res));
}

class PlantEncoders : public testing::TestWithParam<std::string> {};

PlantConfig config_for(const std::string& robot, double noise_counts, unsigned long long seed) {
  PlantConfig c;
  c.robot = robot;
  c.encoder.noise_counts = {noise_counts};
  c.encoder.seed = seed;
  return c;
}

std::vector<EncoderCounts> run(const PlantSimulator& plant, double seconds, std::vector<ActuatorVector>* truth) {
  PlantState s = plant.initial_state();
  const auto ref = ReferenceMotion::around_home(plant.info());
  ActuatorVector force;
  std::vector<EncoderCounts> counts;
  for (int k = 0; k < static_cast<int>(seconds / plant.period_s()); ++k) {
    computed_torque(plant.robot(), ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
    plant.apply_command(s, force);
    plant.step(s);
    counts.push_back(s.encoder_count);
    if (truth != nullptr) truth->push_back(s.joint_position);
    for (int i = 0; i < plant.info().actuators; ++i) {
      const double res = plant.config().encoder.resolution[i];
      // The reading is an integer number of counts: dividing by the resolution gives it back.
      const double in_counts = s.encoder_position[i] / res;
      EXPECT_NEAR(in_counts, std::round(in_counts), 1e-6);
      EXPECT_EQ(std::llround(in_counts), s.encoder_count[i]);
    }
  }
  return counts;
}

TEST_P(PlantEncoders, QuantizationIsExactWithoutNoise) {
  const PlantSimulator plant(config_for(GetParam(), 0.0, 1));
  std::vector<ActuatorVector> truth;
  const auto counts = run(plant, 0.2, &truth);
  std::vector<bool> moved(plant.info().actuators, false);
  for (std::size_t k = 0; k < counts.size(); ++k) {
    for (int i = 0; i < plant.info().actuators; ++i) {
      const double res = plant.config().encoder.resolution[i];
      // Half a count at most, and the count is the true position rounded.
      EXPECT_LE(std::abs(static_cast<double>(counts[k][i]) * res - truth[k][i]), 0.5 * res * (1 + 1e-9));
      EXPECT_EQ(counts[k][i], std::llround(truth[k][i] / res));
      if (k > 0 && counts[k][i] != counts[0][i]) moved[i] = true;
    }
  }
  for (int i = 0; i < plant.info().actuators; ++i) EXPECT_TRUE(moved[i]) << "actuator " << i << " never moved";
}

TEST_P(PlantEncoders, NoiseIsSeededReproducibleAndOfTheStatedSize) {
  constexpr double kSigma = 3.0;  // counts
  const PlantSimulator a(config_for(GetParam(), kSigma, 7));
  const PlantSimulator b(config_for(GetParam(), kSigma, 7));
  const PlantSimulator c(config_for(GetParam(), kSigma, 8));
  std::vector<ActuatorVector> truth;
  const auto ca = run(a, 0.4, &truth);
  EXPECT_EQ(ca, run(b, 0.4, nullptr));
  EXPECT_NE(ca, run(c, 0.4, nullptr));
  // Reading − truth in counts: noise plus rounding, variance σ² + 1/12.
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < ca.size(); ++k) {
    for (int i = 0; i < a.info().actuators; ++i) {
      const double e = static_cast<double>(ca[k][i]) - truth[k][i] / a.config().encoder.resolution[i];
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 5.0 * kSigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), std::sqrt(kSigma * kSigma + 1.0 / 12.0), 0.05 * kSigma);
}

INSTANTIATE_TEST_SUITE_P(BothRobots, PlantEncoders, testing::Values("arrow", "spider4"), param_name);

}  // namespace
}  // namespace hil::plant::test
