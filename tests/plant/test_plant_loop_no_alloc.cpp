// The plant's step as the plant process and the batch both run it (PlantLoop: wrench, records,
// whose answer, apply, integrate) never touches the heap once the run is going: every malloc of
// the test's thread is counted (tests/support/malloc_limiter.hpp), operator new's and Eigen's.

#include "plant_loop.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace hil::plant::test {
namespace {

class PlantLoopNoAlloc : public testing::TestWithParam<std::string> {};

TEST_P(PlantLoopNoAlloc, AStepWithTwoControllersAndWrenchesDoesNotAllocate) {
  PlantOptions o;
  o.robot = GetParam();
  o.machine.encoder_noise_counts = 0.5;
  o.machine.geometry_offset_m = 1e-4;
  PlantLoop loop(o, 200'000'000);
  const int n = loop.sim().info().actuators;
  const auto period_ns = static_cast<std::int64_t>(loop.sim().period_s() * 1e9);
  // An owner and a hot standby, as hil-controller fills its commands (short names: no heap).
  wire::TorqueCommand owner, standby;
  for (auto* c : {&owner, &standby}) {
    c->forces.setZero(n);
    c->diagnostics.setConstant(8, 1.0);
    c->law = "pid";
  }
  owner.controller_id = "ctl-owner";
  owner.strength = 20;
  standby.controller_id = "ctl-standby";
  standby.strength = 10;
  hil::robots::Wrench push = hil::robots::Wrench::Zero();
  push[2] = 20.0;
  loop.wrenches().extend_horizon(1e18);
  loop.reset_run();
  double largest_push = 0.0;
  const auto step = [&](std::uint64_t k) {
    loop.set_wrench(k);
    loop.fill_records(k, true);
    largest_push = std::max(largest_push, loop.truth().contact_wrench[2]);
    const std::int64_t now = static_cast<std::int64_t>(k) * period_ns;
    // A segment arrives now and then, as the supervisor's milling feed sends them.
    if (k % 10 == 0) loop.wrenches().add(k + 1, loop.sim_time(k) + 0.001, 0.002, push, "milling", loop.sim_time(k));
    owner.answers_sequence = standby.answers_sequence = k;
    loop.offer(owner, now, now, k);
    loop.offer(standby, now, now, k);
    const Decision d = loop.decide(k, now, true);
    ASSERT_NE(d.command, nullptr);
    loop.apply(d, 0.0, now);
    loop.step();
  };
  for (std::uint64_t k = 0; k < 20; ++k) step(k);  // the first samples size the names and slots
  long allocations = 0;
  {
    const hil::test::MallocLimiter guard;
    for (std::uint64_t k = 20; k < 520; ++k) step(k);
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(loop.truth().applied_owner, "ctl-owner");
  EXPECT_EQ(loop.late(), 0u);
  EXPECT_EQ(largest_push, 20.0);  // the segments were applied and recorded
}

INSTANTIATE_TEST_SUITE_P(BothRobots, PlantLoopNoAlloc, testing::Values("arrow", "spider4"),
                         [](const testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace hil::plant::test
