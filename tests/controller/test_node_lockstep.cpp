// hil-planner + hil-plant + hil-controller as real processes on real DDS, in lockstep, with each
// vendor and mixed: the tracking RMSE the test computes from PlantTruth against the recorded
// trajectory equals the in-process run of the same law on the same trajectory and the same
// plant configuration (PlantSimulator built by the plant's own make_plant_config, the
// controller's own ControlLoop). Lockstep is deterministic and the wire carries doubles
// unchanged, so the two agree to the last bit; the assertion allows 1e-12 relative.
#include "node_test_support.hpp"

#include <cstdio>

namespace hil::controller::test {
namespace {

struct Case {
  std::string robot;
  std::string law;
  Vendor plant;
  Vendor controller;
  int domain;
};

class Lockstep : public ::testing::TestWithParam<Case> {};

TEST_P(Lockstep, TrackingOverDdsEqualsTheInProcessRun) {
  const Case c = GetParam();
  RunSpec spec;
  spec.robot = c.robot;
  spec.program = std::string(HIL_CONTROLLER_TEST_PROGRAMS) + "/" + c.robot + "-square.gcode";
  spec.plant_vendor = c.plant;
  spec.planner_vendor = c.plant;
  spec.test_vendor = c.controller;
  spec.controllers = {ControllerSpec{"ctl", c.law, 10, c.controller, {}}};
  // A machine that differs from the nominal model: heavier, with geometry errors and friction.
  spec.plant.machine.mass_scale = 1.1;
  spec.plant.machine.inertia_scale = 1.1;
  spec.plant.machine.geometry_offset_m = 2e-5;
  spec.plant.seed = 7;
  spec.duration_s = c.robot == "arrow" ? 0.5 : 0.8;  // 2500 / 2000 steps

  Bench bench(spec, c.domain);
  bench.start_all();
  ASSERT_TRUE(bench.wait_ready()) << bench.logs();
  const auto ctl_ready = bench.status("ctl");
  ASSERT_TRUE(ctl_ready);
  EXPECT_EQ(ctl_ready->state, wire::NodeState::ready);

  const auto started = Clock::now();
  ASSERT_TRUE(bench.run()) << "got " << bench.truths().size() << " of " << bench.steps() << " truths\n" << bench.logs();
  const double wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  // The controller reports RUNNING (it owns the plant) within a status period.
  std::optional<wire::NodeStatus> ctl;
  for (int i = 0; i < 1000; ++i) {  // up to 10 s: statuses come at the status period, later under load
    bench.poll();
    ctl = bench.status("ctl");
    if (ctl && ctl->state == wire::NodeState::running && ctl->samples >= bench.steps()) break;
    std::this_thread::sleep_for(10ms);
  }
  const RecordedPlan plan = wait_for_plan(bench);
  ASSERT_TRUE(plan.complete) << "the whole plan was recorded";
  const auto codes = bench.shutdown();
  for (const auto& [name, code] : codes) EXPECT_EQ(code, std::optional<int>(0)) << name << "\n" << bench.logs();
  ASSERT_TRUE(ctl);
  EXPECT_EQ(ctl->state, wire::NodeState::running);
  EXPECT_EQ(ctl->samples, bench.steps()) << "every joint state answered";

  const auto& truths = bench.truths();
  ASSERT_EQ(truths.size(), bench.steps());
  for (std::size_t k = 0; k < truths.size(); ++k) {
    ASSERT_EQ(truths[k].sequence_number, k);
    if (k > 0) {
      ASSERT_EQ(truths[k].applied_owner, "ctl") << "step " << k;
    }
    ASSERT_EQ(truths[k].flags & wire::kFlagCommandHeld, 0U) << "no late answer at step " << k << "\n" << bench.logs();
  }

  const auto replayed = replay(spec, {{"ctl", c.law}}, plan, bench.steps(), [](std::uint64_t) { return "ctl"; });
  const double over_dds = rmse_from_truth(truths, plan);
  const double in_process = rmse_from_replay(replayed, plan);
  double max_position_difference = 0.0, max_command_difference = 0.0;
  for (std::size_t k = 0; k < truths.size(); ++k) {
    max_position_difference =
        std::max(max_position_difference, (truths[k].joint_positions - replayed[k].joint_position).cwiseAbs().maxCoeff());
    max_command_difference =
        std::max(max_command_difference, (truths[k].applied_command - replayed[k].applied).cwiseAbs().maxCoeff());
  }
  std::printf("%s %s, plant %s, controller %s: %llu steps in %.2f s wall; joint RMSE over DDS %.17g, in-process "
              "%.17g (relative difference %.3g); max |Δq| %.3g, max |ΔΓ| %.3g\n",
              c.robot.c_str(), c.law.c_str(), vendor_name(c.plant).c_str(), vendor_name(c.controller).c_str(),
              static_cast<unsigned long long>(bench.steps()), wall_s, over_dds, in_process,
              std::abs(over_dds - in_process) / in_process, max_position_difference, max_command_difference);
  EXPECT_GT(over_dds, 0.0);
  EXPECT_LT(over_dds, 1e-3) << "the law tracks the square (joint RMSE in m / rad)";
  EXPECT_NEAR(over_dds, in_process, 1e-12 * in_process);
  EXPECT_LE(max_position_difference, 1e-12);
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return info.param.robot + "_" + info.param.law + "_plant_" + vendor_name(info.param.plant) + "_controller_" +
         vendor_name(info.param.controller);
}

INSTANTIATE_TEST_SUITE_P(
    VendorsAndLaws, Lockstep,
    ::testing::Values(Case{"arrow", "pidff", Vendor::fastdds, Vendor::fastdds, 81},
                      Case{"arrow", "pidff", Vendor::cyclonedds, Vendor::cyclonedds, 82},
                      Case{"arrow", "pidff", Vendor::fastdds, Vendor::cyclonedds, 83},
                      Case{"arrow", "pidff", Vendor::cyclonedds, Vendor::fastdds, 84},
                      Case{"spider4", "rise_ff_ag", Vendor::fastdds, Vendor::cyclonedds, 85},
                      Case{"spider4", "pid_ff", Vendor::cyclonedds, Vendor::fastdds, 86}),
    case_name);

}  // namespace
}  // namespace hil::controller::test
