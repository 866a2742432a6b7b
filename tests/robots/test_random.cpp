// The one generator of the models' and the plant's draws (robots/random.hpp): the published
// xoshiro256** seeded through splitmix64, checked against an independent implementation of both
// (Python integers, at the time of writing), and a standard normal law.

#include "hil/robots/random.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hil::robots {
namespace {

TEST(RandomSource, GivesThePublishedAlgorithmsNumbers) {
  RandomSource g(1);
  EXPECT_EQ(g.next(), 0xb3f2af6d0fc710c5ULL);
  EXPECT_EQ(g.next(), 0x853b559647364ceaULL);
  EXPECT_EQ(g.next(), 0x92f89756082a4514ULL);
  // Box-Muller on two uniforms (53 bits, half a step off zero), both values used.
  RandomSource n(42);
  EXPECT_DOUBLE_EQ(n.gaussian(), -1.6132237513849164);
  EXPECT_DOUBLE_EQ(n.gaussian(), 1.5344873235334187);
}

TEST(RandomSource, IsStandardNormalAndReproducible) {
  robots::RandomSource a(42), b(42), c(43);
  constexpr int kSamples = 200000;
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
  bool differs = false;
  for (int i = 0; i < kSamples; ++i) {
    const double x = a.gaussian();
    ASSERT_EQ(x, b.gaussian());
    differs = differs || x != c.gaussian();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
  }
  EXPECT_TRUE(differs);
  const double mean = sum / kSamples;
  const double var = sum2 / kSamples - mean * mean;
  EXPECT_NEAR(mean, 0.0, 4.0 / std::sqrt(kSamples));
  EXPECT_NEAR(var, 1.0, 0.015);
  EXPECT_NEAR(sum4 / kSamples, 3.0, 0.1);  // the kurtosis of a normal law
}

}  // namespace
}  // namespace hil::robots
