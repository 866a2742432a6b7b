// The papers' criteria against values computed by hand.

#include "hil/supervisor/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hil::supervisor {
namespace {

TEST(Metrics, Spider4CriteriaByHand) {
  TrackingMetrics m(error_definition_for("spider4"));
  Eigen::VectorXd pose(5), joints(6);
  pose << 3e-6, -4e-6, 0, 1.0, 1.0;              // wrist errors are not counted
  joints << 1e-3, -1e-3, 2e-3, 0, 5.0, 5.0;      // nor are the wrist motors
  m.add(pose, joints);
  pose << 0, 0, 12e-6, 0, 0;
  joints << 0, 0, 0, 2e-3, 0, 0;
  m.add(pose, joints);
  // eq. 57: sqrt((9+16 + 144)e-12 / 2); eq. 59: (3+4 + 12)e-6 / 2
  EXPECT_NEAR(m.rmse_cartesian(), std::sqrt(169e-12 / 2), 1e-18);
  EXPECT_NEAR(m.mse_cartesian(), 19e-6 / 2, 1e-18);
  // eq. 58: sqrt((1+1+4 + 4)e-6 / 2); eq. 60: (1+1+2 + 2)e-3 / 2
  EXPECT_NEAR(m.rmse_joint(), std::sqrt(10e-6 / 2), 1e-15);
  EXPECT_NEAR(m.mse_joint(), 6e-3 / 2, 1e-15);
  EXPECT_NEAR(m.max_cartesian(), 12e-6, 1e-18);
}

TEST(Metrics, ArrowRotationalAndTurntable) {
  TrackingMetrics m(error_definition_for("arrow"));
  Eigen::VectorXd pose(5), joints(8);
  pose << 0, 0, 0, 0.003, 0.004;  // θz, θx (eq. 56)
  joints << 1, 1, 1, 1, 1, 1, 0.5, -0.5;
  m.add(pose, joints);
  EXPECT_NEAR(m.rmse_rotational(), 0.005, 1e-15);
  EXPECT_NEAR(m.rmse_joint(), std::sqrt(6.0), 1e-15);          // eq. 57: six linear actuators
  EXPECT_NEAR(m.rmse_secondary_joint(), std::sqrt(0.5), 1e-15);  // eq. 58: the two turntable motors
}

TEST(Metrics, Percentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 1000; ++i) v.push_back(i);
  const Percentiles p = percentiles(v);
  EXPECT_NEAR(p.p50, 500.0, 1.0);
  EXPECT_NEAR(p.p99, 990.0, 1.0);
  EXPECT_NEAR(p.p999, 999.0, 1.0);
  EXPECT_EQ(p.max, 1000.0);
  EXPECT_EQ(p.count, 1000U);
}

// The constant-memory percentiles agree with the exact nearest-rank ones to the bins' 0.05 %, on
// a spread like a run's round trips (tens of µs to tens of ms); a constant stream is exact.
TEST(Metrics, LatencyHistogramGivesTheExactPercentilesToTheBinWidth) {
  std::vector<double> v;
  LatencyHistogram h;
  std::uint64_t x = 12345;
  for (int i = 0; i < 200000; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(x >> 11) / 9007199254740992.0;  // [0, 1)
    const double us = 40.0 * std::exp(7.0 * u * u * u);                  // 40 µs .. 44 ms, heavy tail
    v.push_back(us);
    h.add(us);
  }
  const Percentiles exact = percentiles(v);
  const Percentiles binned = h.percentiles();
  EXPECT_EQ(binned.count, exact.count);
  EXPECT_EQ(binned.max, exact.max);
  EXPECT_NEAR(binned.p50, exact.p50, 5e-4 * exact.p50);
  EXPECT_NEAR(binned.p99, exact.p99, 5e-4 * exact.p99);
  EXPECT_NEAR(binned.p999, exact.p999, 5e-4 * exact.p999);
  LatencyHistogram constant;
  for (int i = 0; i < 10; ++i) constant.add(158.9);
  EXPECT_EQ(constant.percentiles().p50, 158.9);
  EXPECT_EQ(LatencyHistogram().percentiles().count, 0U);
}

}  // namespace
}  // namespace hil::supervisor
