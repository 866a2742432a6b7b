// A live swap from one law to another, mid-run, with real processes in lockstep: the owner runs
// one law at strength 20, a second controller process runs another law at strength 10 as a hot
// standby; both have the schedule "at 0.3 s, 'new' takes over with strength 30" (--swap-at, as
// the launcher gives it), so the standby raises itself and the owner withholds that one answer.
// Checked:
//  - the hand-over happens exactly at the scheduled step (the first at or after 0.3 s), however
//    loaded the machine;
//  - the plant follows without a restart: every step is answered in time, no safe stop, and
//    applied_owner changes exactly once, from the old controller to the new one;
//  - the whole swapped run equals its in-process replay (the controllers' own ControlLoop, the
//    plant's own configuration, the owner sequence read back from PlantTruth), to 1e-12: the
//    hand-over is exactly the designed one;
//  - bumpless: the command change at the hand-over is no larger than a normal sample-to-sample
//    change of the owner before it (stated bound below), and much smaller than the jump of the
//    same law started cold at the same step;
//  - the error transient after the swap is bounded: over the 0.1 s after it the tracking error
//    stays below the larger of the two laws' own errors over the same window (each law running
//    the whole run alone, in-process) plus 50 %, and below the cold-start swap's.
#include "node_test_support.hpp"

#include <cstdio>

namespace hil::controller::test {
namespace {

struct SwapCase {
  std::string robot;
  std::string from_law;
  std::string to_law;
  Vendor plant;
  Vendor from;
  Vendor to;
  int domain;
};

class LiveSwap : public ::testing::TestWithParam<SwapCase> {};

double max_change(const std::vector<robots::ActuatorVector>& commands, std::size_t from, std::size_t to) {
  double m = 0.0;
  for (std::size_t k = std::max<std::size_t>(from, 1); k < to && k < commands.size(); ++k) {
    m = std::max(m, (commands[k] - commands[k - 1]).norm());
  }
  return m;
}

TEST_P(LiveSwap, HandsOverWithoutRestartOrBump) {
  const SwapCase c = GetParam();
  RunSpec spec;
  spec.robot = c.robot;
  spec.program = std::string(HIL_CONTROLLER_TEST_PROGRAMS) + "/" + c.robot + "-square.gcode";
  spec.plant_vendor = c.plant;
  spec.planner_vendor = c.to;
  spec.test_vendor = c.plant;
  const double swap_at_s = 0.3;
  const std::vector<std::string> schedule{"--swap-at", "0.3:new:30"};
  spec.controllers = {ControllerSpec{"old", c.from_law, 20, c.from, schedule},
                      ControllerSpec{"new", c.to_law, 10, c.to, schedule}};
  spec.plant.machine.mass_scale = 1.1;
  spec.plant.machine.inertia_scale = 1.1;
  spec.plant.machine.geometry_offset_m = 2e-5;
  spec.plant.seed = 11;
  spec.duration_s = 0.7;

  Bench bench(spec, c.domain);
  bench.start_all();
  ASSERT_TRUE(bench.wait_ready()) << bench.logs();
  const double period = robots::make_robot(c.robot)->info().period_s;
  bool swapped = false;
  std::optional<wire::NodeStatus> new_before_swap;
  ASSERT_TRUE(bench.run([&](const std::vector<wire::PlantTruth>& truths) {
    if (!swapped && !truths.empty() && truths.back().sim_time >= swap_at_s) {
      new_before_swap = bench.status("new");
      swapped = true;
    }
  })) << bench.logs();
  ASSERT_TRUE(swapped);
  // Statuses after the swap: the new controller owns, the old one is the standby now.
  std::optional<wire::NodeStatus> old_after, new_after;
  for (int i = 0; i < 1000; ++i) {  // up to 10 s: statuses come at the status period, later under load
    bench.poll();
    old_after = bench.status("old");
    new_after = bench.status("new");
    if (old_after && new_after && old_after->samples >= bench.steps() && new_after->samples >= bench.steps()) break;
    std::this_thread::sleep_for(10ms);
  }
  const RecordedPlan plan = wait_for_plan(bench);
  const auto codes = bench.shutdown();
  for (const auto& [name, code] : codes) EXPECT_EQ(code, std::optional<int>(0)) << name;
  ASSERT_TRUE(plan.complete);
  ASSERT_TRUE(new_before_swap && old_after && new_after);
  EXPECT_EQ(new_before_swap->state, wire::NodeState::standby) << "the standby reports STANDBY before the swap";
  EXPECT_EQ(new_after->state, wire::NodeState::running);
  EXPECT_EQ(old_after->state, wire::NodeState::standby);
  EXPECT_NE(new_after->message.find("strength 30"), std::string::npos) << new_after->message;
  for (const auto* st : {&*old_after, &*new_after}) {
    EXPECT_NE(st->message.find(" skipped 0 "), std::string::npos) << "every joint state reached " << st->node << ": "
                                                                   << st->message;
  }

  // The plant followed without restart; who answered each step.
  const auto& truths = bench.truths();
  const std::uint64_t n = bench.steps();
  ASSERT_EQ(truths.size(), n);
  std::vector<std::string> owner_of(n, "");
  std::vector<robots::ActuatorVector> applied(n);  // command answering k, as applied
  int owner_changes = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    ASSERT_EQ(truths[k].sequence_number, k);
    ASSERT_EQ(truths[k].flags & (wire::kFlagSafeStop | wire::kFlagCommandHeld), 0U) << "step " << k << bench.logs();
    if (k + 1 < n) {
      owner_of[k] = truths[k + 1].applied_owner;
      applied[k] = truths[k + 1].applied_command;
    }
    // From the second command on (see below for the first).
    if (k >= 3 && truths[k].applied_owner != truths[k - 1].applied_owner) ++owner_changes;
  }
  owner_of[n - 1] = owner_of[n - 2];
  applied[n - 1] = applied[n - 2];
  // The answer to k = 0 may be either controller's: until the stronger writer's first sample
  // has arrived, the plant applies whichever live controller it knows. From then on the stronger
  // one owns.
  EXPECT_EQ(owner_of[1], "old");
  EXPECT_EQ(owner_of[n - 2], "new");
  EXPECT_EQ(owner_changes, 1) << "ownership passed once, and stayed";
  std::uint64_t k_swap = 2;
  while (k_swap < n && !(owner_of[k_swap] == "new" && owner_of[k_swap - 1] == "old")) ++k_swap;
  ASSERT_EQ(k_swap, static_cast<std::uint64_t>(std::llround(swap_at_s / period))) << "the scheduled step";
  std::printf("%s %s -> %s: swap scheduled at %.3f s, first command of 'new' applied at step %llu (t = %.4f s)\n",
              c.robot.c_str(), c.from_law.c_str(), c.to_law.c_str(), swap_at_s,
              static_cast<unsigned long long>(k_swap), static_cast<double>(k_swap) * period);

  // The in-process replay of exactly this run.
  const std::vector<ReplayController> both{{"old", c.from_law}, {"new", c.to_law}};
  const auto owner = [&](std::uint64_t k) { return owner_of[static_cast<std::size_t>(k)]; };
  const auto replayed = replay(spec, both, plan, n, owner);
  double max_position_difference = 0.0;
  for (std::uint64_t k = 0; k < n; ++k) {
    max_position_difference = std::max(
        max_position_difference, (truths[k].joint_positions - replayed[k].joint_position).cwiseAbs().maxCoeff());
  }
  std::uint64_t first_difference = n;
  for (std::uint64_t k = 0; k < n && first_difference == n; ++k) {
    if ((truths[k].joint_positions - replayed[k].joint_position).cwiseAbs().maxCoeff() > 1e-12) first_difference = k;
  }
  EXPECT_LE(max_position_difference, 1e-12)
      << "the swapped run equals its in-process replay; first difference at step " << first_difference << "\n"
      << bench.logs();

  // Bumpless. The new controller's first applied command (k_swap) is its tracked stand-in for
  // the old one's last (k_swap − 1); its first own step follows at k_swap + 1.
  const double owner_change = max_change(applied, k_swap - 50, k_swap);
  const double swap_change = max_change(applied, k_swap, k_swap + 2);
  // Cold start for comparison: the new law with a fresh state taking over at k_swap.
  const auto cold = replay(
      spec, both, plan, n, [&](std::uint64_t k) { return k < k_swap ? std::string("old") : std::string("new"); },
      {{"new", k_swap}});
  std::vector<robots::ActuatorVector> cold_applied(n);
  for (std::uint64_t k = 0; k + 1 < n; ++k) cold_applied[k] = cold[k + 1].applied;
  const double cold_change = max_change(cold_applied, k_swap, k_swap + 2);
  std::printf("command change per sample: owner before the swap <= %.4g, at the swap %.4g, cold start %.4g\n",
              owner_change, swap_change, cold_change);
  EXPECT_LE(swap_change, 2.0 * owner_change + 1e-9)
      << "the hand-over changes the command no more than two samples of the owner's own change";
  EXPECT_LT(swap_change, 0.1 * cold_change) << "a cold start would jump";

  // Error transient.
  const std::uint64_t window = static_cast<std::uint64_t>(std::lround(0.1 / period));
  auto max_error = [&](auto joint_position_at, std::uint64_t from, std::uint64_t to) {
    double m = 0.0;
    for (std::uint64_t k = from; k < to && k < n; ++k) m = std::max(m, (plan.at(k).q - joint_position_at(k)).norm());
    return m;
  };
  const auto alone_old = replay(spec, {{"old", c.from_law}}, plan, n, [](std::uint64_t) { return "old"; });
  const auto alone_new = replay(spec, {{"new", c.to_law}}, plan, n, [](std::uint64_t) { return "new"; });
  const double e_swap = max_error([&](std::uint64_t k) { return truths[k].joint_positions; }, k_swap, k_swap + window);
  const double e_before = max_error([&](std::uint64_t k) { return truths[k].joint_positions; }, k_swap - window, k_swap);
  const double e_old = max_error([&](std::uint64_t k) { return alone_old[k].joint_position; }, k_swap, k_swap + window);
  const double e_new = max_error([&](std::uint64_t k) { return alone_new[k].joint_position; }, k_swap, k_swap + window);
  const double e_cold = max_error([&](std::uint64_t k) { return cold[k].joint_position; }, k_swap, k_swap + window);
  std::printf("max joint error in the 0.1 s before the swap %.4g, after it %.4g; same window, %s alone %.4g, %s alone "
              "%.4g, cold-start swap %.4g\n",
              e_before, e_swap, c.from_law.c_str(), e_old, c.to_law.c_str(), e_new, e_cold);
  EXPECT_LE(e_swap, 1.5 * std::max(e_old, e_new)) << "bounded transient";
  EXPECT_LE(e_swap, e_cold) << "no worse than a cold start";
}

std::string swap_name(const ::testing::TestParamInfo<SwapCase>& info) {
  return info.param.robot + "_" + info.param.from_law + "_to_" + info.param.to_law + "_plant_" +
         vendor_name(info.param.plant) + "_from_" + vendor_name(info.param.from) + "_to_" + vendor_name(info.param.to);
}

INSTANTIATE_TEST_SUITE_P(
    Laws, LiveSwap,
    ::testing::Values(SwapCase{"arrow", "pidff", "pid", Vendor::fastdds, Vendor::fastdds, Vendor::cyclonedds, 87},
                      SwapCase{"spider4", "rise_ff", "rise_ff_ag", Vendor::cyclonedds, Vendor::cyclonedds,
                               Vendor::fastdds, 88}),
    swap_name);

}  // namespace
}  // namespace hil::controller::test
