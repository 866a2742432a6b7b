// The controller's trajectory ring: a controller that joins a run late is handed the trajectory
// history from the middle of the plan (the writer's transient-local history), far beyond the
// ring's reach from step 0; it must keep the newest samples, where the plant is, and only once it
// answers a step does overflow count as such.

#include "controller_node.hpp"

#include <gtest/gtest.h>

namespace hil::controller {
namespace {

constexpr int kActuators = 4, kPose = 5;

wire::TrajectoryChunk chunk(std::uint64_t first, std::size_t n, bool last = false) {
  wire::TrajectoryChunk c;
  c.first_sample = first;
  c.step = 4e-4;
  c.last = last;
  c.samples.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& s = c.samples[i];
    s.q.setConstant(kActuators, static_cast<double>(first + i));  // each sample carries its index
    s.qd.setZero(kActuators);
    s.qdd.setZero(kActuators);
    s.pose.setZero(kPose);
    s.pose_velocity.setZero(kPose);
    s.pose_acceleration.setZero(kPose);
  }
  return c;
}

TEST(ReferenceBuffer, ALateJoinerKeepsTheNewestSamplesOfTheHistory) {
  ReferenceBuffer ring(1000, kActuators, kPose);
  ASSERT_EQ(ring.capacity(), 1024U);
  // The history of a run 30000 samples in: chunks 25000..30999, in order.
  for (std::uint64_t first = 25000; first < 31000; first += 100) ring.insert(chunk(first, 100));
  EXPECT_EQ(ring.overflowed(), 0U);
  EXPECT_EQ(ring.held(), 1024U);
  for (std::uint64_t k : {29976ULL, 30500ULL, 30999ULL}) {
    const Reference* r = ring.find(k);
    ASSERT_NE(r, nullptr) << k;
    EXPECT_EQ(r->q[0], static_cast<double>(k));
  }
  EXPECT_EQ(ring.find(29975), nullptr);  // slid out
  // The first step it answers anchors the ring: from then on, beyond reach is overflow.
  ring.advance_to(30400);
  ring.insert(chunk(31000, 100));
  ring.insert(chunk(31400, 100));
  EXPECT_EQ(ring.overflowed(), 76U);  // 31424..31499 lie past 30400 + 1024
  ASSERT_NE(ring.find(31423), nullptr);
  EXPECT_EQ(ring.find(31424), nullptr);
  ASSERT_NE(ring.find(30400), nullptr);  // the current step was not pushed out
}

TEST(ReferenceBuffer, FromTheStartNothingIsDroppedOrSlid) {
  ReferenceBuffer ring(1000, kActuators, kPose);
  for (std::uint64_t first = 0; first < 1000; first += 100) ring.insert(chunk(first, 100));
  EXPECT_EQ(ring.held(), 1000U);
  ASSERT_NE(ring.find(0), nullptr);
  EXPECT_EQ(ring.find(0)->q[0], 0.0);
  ring.advance_to(0);
  ring.insert(chunk(1000, 100));
  EXPECT_EQ(ring.overflowed(), 76U);  // 1024..1099: the anchored ring does not slide
  ASSERT_NE(ring.find(0), nullptr);
}

}  // namespace
}  // namespace hil::controller
