// The plant's contact-wrench schedule: sums of overlapping segments, "until replaced", replacement
// by id, "from now", the completeness horizon, and refusal of bad segments. Known answers.

#include "plant_node.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace hil::plant {
namespace {

using hil::robots::Wrench;

Wrench fx(double v) {
  Wrench w = Wrench::Zero();
  w[0] = v;
  return w;
}

TEST(WrenchSchedule, SumsTheSegmentsActiveAtTheStepTime) {
  WrenchSchedule s;
  ASSERT_TRUE(s.add(1, 0.1, 0.2, fx(10.0), "milling", 0.0));  // [0.1, 0.3)
  ASSERT_TRUE(s.add(2, 0.2, 0.2, fx(1.0), "step", 0.0));      // [0.2, 0.4)
  EXPECT_EQ(s.at(0.0999)[0], 0.0);
  EXPECT_EQ(s.at(0.1)[0], 10.0);
  EXPECT_EQ(s.at(0.25)[0], 11.0);
  EXPECT_EQ(s.at(0.3)[0], 1.0);  // the end is exclusive
  EXPECT_EQ(s.at(0.4)[0], 0.0);
  // Computed differently (k·period vs start + i·dt), times within a nanosecond are the same time.
  EXPECT_EQ(s.at(0.1 - 1e-12)[0], 10.0);
}

TEST(WrenchSchedule, DurationZeroLastsUntilReplacedBySameSource) {
  WrenchSchedule s;
  ASSERT_TRUE(s.add(1, 0.1, 0.0, fx(5.0), "step", 0.0));
  ASSERT_TRUE(s.add(2, 0.5, 0.0, fx(-2.0), "step", 0.0));
  ASSERT_TRUE(s.add(3, 0.2, 0.0, fx(100.0), "inject", 0.0));  // another source: not a replacement
  EXPECT_EQ(s.at(0.15)[0], 5.0);
  EXPECT_EQ(s.at(10.0 - 1.0)[0], 98.0);
  EXPECT_EQ(s.at(0.3)[0], 105.0);
  EXPECT_EQ(s.at(0.6)[0], 98.0);
}

TEST(WrenchSchedule, SameIdReplacesAndNegativeTimeMeansNow) {
  WrenchSchedule s;
  ASSERT_TRUE(s.add(7, 0.1, 0.1, fx(5.0), "inject", 0.0));
  ASSERT_TRUE(s.add(7, 0.1, 0.1, fx(8.0), "inject", 0.0));
  EXPECT_EQ(s.size(), 1U);
  EXPECT_EQ(s.at(0.15)[0], 8.0);
  ASSERT_TRUE(s.add(8, -1.0, 0.05, fx(1.0), "inject", 2.0));  // from the plant's current 2 s
  EXPECT_EQ(s.at(1.99)[0], 0.0);
  EXPECT_EQ(s.at(2.0)[0], 1.0);
  EXPECT_EQ(s.at(2.05)[0], 0.0);
}

TEST(WrenchSchedule, PruningForgetsOnlyWhatCanNoLongerApply) {
  WrenchSchedule s;
  ASSERT_TRUE(s.add(1, 0.0, 0.1, fx(1.0), "a", 0.0));
  ASSERT_TRUE(s.add(2, 0.0, 0.0, fx(2.0), "b", 0.0));
  ASSERT_TRUE(s.add(3, 0.3, 0.0, fx(4.0), "b", 0.0));
  ASSERT_TRUE(s.add(4, 0.5, 0.1, fx(8.0), "a", 0.0));
  s.prune(0.35);
  EXPECT_EQ(s.size(), 2U);  // 1 ended, 2 replaced by 3
  EXPECT_EQ(s.at(0.35)[0], 4.0);
  EXPECT_EQ(s.at(0.55)[0], 12.0);
}

TEST(WrenchSchedule, HorizonSaysWhenTheScheduleIsComplete) {
  WrenchSchedule s;
  EXPECT_FALSE(s.complete_at(0.0));  // nothing known yet
  s.extend_horizon(0.1);
  EXPECT_TRUE(s.complete_at(0.0998));
  EXPECT_FALSE(s.complete_at(0.1));  // a segment may still start at exactly 0.1
  s.extend_horizon(0.05);             // never moves back
  EXPECT_FALSE(s.complete_at(0.1));
  EXPECT_TRUE(s.complete_at(0.05));
  s.extend_horizon(1e18);
  EXPECT_TRUE(s.complete_at(1e6));
}

TEST(WrenchSchedule, RefusesNonFiniteAndNegativeDurations) {
  WrenchSchedule s;
  EXPECT_FALSE(s.add(1, 0.0, 0.1, fx(std::numeric_limits<double>::quiet_NaN()), "x", 0.0));
  EXPECT_FALSE(s.add(2, 0.0, -0.1, fx(1.0), "x", 0.0));
  EXPECT_FALSE(s.add(3, std::numeric_limits<double>::infinity(), 0.1, fx(1.0), "x", 0.0));
  EXPECT_EQ(s.size(), 0U);
}

TEST(JitterSummary, PercentilesOfKnownSamples) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  const JitterSummary j = summarize_jitter(v);
  EXPECT_EQ(j.samples, 100U);
  EXPECT_EQ(j.p50_us, 50.0);
  EXPECT_EQ(j.p99_us, 99.0);
  EXPECT_EQ(j.max_us, 100.0);
}

}  // namespace
}  // namespace hil::plant
