// The hil-plant process in lockstep, driven over real DDS by this test acting as the controller:
// with each vendor, and with the plant and the test on different vendors. Every step is
// published once and answered, and the motion is the one an in-process PlantSimulator produces
// from the same commands, bit for bit (lockstep is deterministic, whatever the transport).

#include "plant_process_support.hpp"

namespace hil::plant::test {
namespace {

struct Case {
  Vendor plant;
  Vendor controller;
  std::string robot;
  int domain;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.robot << ", plant on " << vendor_name(c.plant) << ", controller on " << vendor_name(c.controller)
      << ", domain " << c.domain;
}

class Lockstep : public ::testing::TestWithParam<Case> {};

TEST_P(Lockstep, EveryStepAnsweredAndMotionMatchesTheInProcessSimulator) {
  const Case c = GetParam();
  ReferenceConfig config;
  config.robot = c.robot;
  config.mass_scale = 1.1;
  config.inertia_scale = 0.9;
  config.geometry_offset_m = 2e-4;
  config.encoder_noise_counts = 0.5;
  config.seed = 7;
  const PlantSimulator reference = config.simulator();
  const double period = reference.period_s();
  const double duration = 0.5;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / period));

  auto args = config.plant_args();
  args.insert(args.end(), {"--timing", "lockstep", "--step-timeout", "2"});
  PlantProcess plant(c.plant, c.domain, args, "lockstep");
  TestSide side(c.controller, c.domain, dds::loop_timing("lockstep", period, 2.0));
  auto writer = side.command_writer();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  TestPd pd(c.robot, 0.25);
  RunRecord rec;
  const auto started = Clock::now();
  side.send(wire::RunCommandKind::start, duration);
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec);
  const double wall = std::chrono::duration<double>(Clock::now() - started).count();
  std::printf("%s plant on %s, controller on %s: %llu steps in %.2f s wall (%.2f× real time)\n", c.robot.c_str(),
              vendor_name(c.plant).c_str(), vendor_name(c.controller).c_str(),
              static_cast<unsigned long long>(steps), wall, duration / wall);

  ASSERT_EQ(rec.truths.size(), steps) << plant.log();
  ASSERT_EQ(rec.joint_states.size(), steps) << plant.log();
  for (std::uint64_t k = 0; k < steps; ++k) {
    const auto& js = rec.joint_states[k];
    const auto& t = rec.truths[k];
    ASSERT_EQ(js.sequence_number, k) << "joint states out of order or duplicated";
    ASSERT_EQ(t.sequence_number, k);
    EXPECT_DOUBLE_EQ(js.sim_time, static_cast<double>(k) * period);
    EXPECT_NE(js.flags & wire::kFlagLockstep, 0U);
    EXPECT_EQ(js.flags & (wire::kFlagSafeStop | wire::kFlagCommandHeld | wire::kFlagCommandRejected), 0U)
        << "step " << k << " flags " << js.flags;
    ASSERT_TRUE(t.pose.allFinite() && t.pose_velocity.allFinite() && t.applied_command.allFinite()) << "step " << k;
    if (k > 0) {
      EXPECT_EQ(js.applied_answer, k - 1) << "step " << k;
      EXPECT_EQ(js.applied_owner, "test-ctl");
      EXPECT_EQ(t.applied_owner, "test-ctl");
      EXPECT_GT(t.command_latency_us, 0.0);
    }
    ASSERT_TRUE(rec.sent[k].has_value());
  }
  // It moved along the reference (a few mm), and stayed in the workspace.
  const auto& info = reference.info();
  double travel = 0.0;
  for (const auto& t : rec.truths) {
    travel = std::max(travel, (t.pose.head(3) - info.home.head(3)).norm());
    EXPECT_TRUE(reference.robot().workspace_violation(t.pose).empty());
  }
  EXPECT_GT(travel, 1e-3);
  EXPECT_LT(travel, 0.05);

  expect_replay_matches(config, rec, steps);

  ASSERT_TRUE(side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s))
      << plant.log();
  const auto& s = *side.last_status;
  EXPECT_EQ(s.samples, steps);
  EXPECT_EQ(s.late_commands, 0U);
  EXPECT_EQ(s.rejected_commands, 0U);
  EXPECT_EQ(s.matched_writers, 1U);
  EXPECT_NE(s.message.find("done"), std::string::npos) << s.message;
  side.send(wire::RunCommandKind::shutdown);
  const auto rc = plant.process->wait(10s);
  ASSERT_TRUE(rc.has_value()) << "plant did not exit on RUN_SHUTDOWN";
  EXPECT_EQ(*rc, 0) << plant.log();
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return info.param.robot + "_plant_" + vendor_name(info.param.plant) + "_controller_" +
         vendor_name(info.param.controller);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Lockstep,
                         ::testing::Values(Case{Vendor::fastdds, Vendor::fastdds, "arrow", 60},
                                           Case{Vendor::cyclonedds, Vendor::cyclonedds, "arrow", 61},
                                           Case{Vendor::fastdds, Vendor::cyclonedds, "arrow", 62},
                                           Case{Vendor::cyclonedds, Vendor::fastdds, "arrow", 63},
                                           Case{Vendor::cyclonedds, Vendor::fastdds, "spider4", 64}),
                         case_name);

}  // namespace
}  // namespace hil::plant::test
