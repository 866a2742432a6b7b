// The controller's per-sample function refuses a joint state it cannot trust: a non-finite
// encoder reading (or, as a standby, a non-finite applied command) from DDS is not fed to the
// law, so an integrator or filter is not poisoned for the rest of the run. Evidence: after the
// refused sample, the loop answers exactly as a loop that never received it.

#include "controller_node.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace hil::controller {
namespace {

struct Case {
  std::string robot, law;
};

class ControlLoopInput : public ::testing::TestWithParam<Case> {};

// The reference of a machine holding its home pose.
Reference holding_home(const robots::Robot& nominal) {
  const int n = nominal.info().actuators;
  Reference ref;
  ref.x = nominal.info().home;
  ref.xd = ref.xdd = robots::PoseVector::Zero(ref.x.size());
  ref.q.resize(n);
  nominal.inverse_kinematics(ref.x, ref.q);
  ref.qd = ref.qdd = robots::ActuatorVector::Zero(n);
  return ref;
}

TEST_P(ControlLoopInput, ANonFiniteJointStateIsRefusedAndLeavesTheLawUntouched) {
  const Case c = GetParam();
  const auto nominal = robots::make_robot(c.robot);
  const auto law = make_law(c.robot, c.law, "", *nominal);
  ControlLoop hit(*law, "ctl", 10), clean(*law, "ctl", 10);
  const int n = nominal->info().actuators;
  const Reference ref = holding_home(*nominal);

  wire::JointState js;
  js.applied_command = robots::ActuatorVector::Zero(n);
  const auto sample = [&](std::uint64_t k, double offset) {
    js.sequence_number = k;
    js.sim_time = static_cast<double>(k) * nominal->info().period_s;
    js.positions = ref.q + robots::ActuatorVector::Constant(n, offset);
    return js;
  };
  for (std::uint64_t k = 0; k < 5; ++k) {
    ASSERT_TRUE(hit.answer(sample(k, 1e-5 * static_cast<double>(k)), ref));
    ASSERT_TRUE(clean.answer(sample(k, 1e-5 * static_cast<double>(k)), ref));
  }
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    wire::JointState poisoned = sample(5, 5e-5);
    poisoned.positions[n - 1] = bad;
    EXPECT_FALSE(hit.answer(poisoned, ref)) << "a reading of " << bad << " was fed to the law";
  }
  // As a standby, the applied command is fed to the law too (track): the same rule.
  wire::JointState standby = sample(5, 5e-5);
  standby.applied_owner = "ctl-other";
  standby.applied_command[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(hit.answer(standby, ref));
  for (std::uint64_t k = 5; k < 10; ++k) {
    ASSERT_TRUE(hit.answer(sample(k, 1e-5 * static_cast<double>(k)), ref));
    ASSERT_TRUE(clean.answer(sample(k, 1e-5 * static_cast<double>(k)), ref));
    ASSERT_TRUE(hit.command().forces.allFinite()) << "step " << k;
    EXPECT_EQ(hit.command().forces, clean.command().forces) << "step " << k;
  }
}

// A hot standby takes over where the owner's law stands, even when the plant held a stale command
// just before (late answers of the owner; a real-time hand-over runs through such steps). Evidence:
// the owner's own loop, fed the same joint states: on the first sample that names the standby the
// owner, the standby answers what the owner's law would have answered.
TEST_P(ControlLoopInput, AStandbyTakesOverAfterHeldStepsWhereTheOwnersLawStands) {
  const Case c = GetParam();
  const auto nominal = robots::make_robot(c.robot);
  const auto law = make_law(c.robot, c.law, "", *nominal);
  ControlLoop owner(*law, "ctl-owner", 20), standby(*law, "ctl-standby", 10);
  const int n = nominal->info().actuators;
  const double ts = nominal->info().period_s;
  const Reference ref = holding_home(*nominal);
  // A tracking error that keeps changing, so the integrals have something to do.
  const auto sample = [&](std::uint64_t k, const robots::ActuatorVector& applied, const std::string& applied_owner,
                          std::uint32_t flags) {
    wire::JointState js;
    js.sequence_number = k;
    js.sim_time = static_cast<double>(k) * ts;
    js.positions = ref.q;
    for (int i = 0; i < n; ++i) js.positions[i] += 2e-4 * std::sin(40.0 * js.sim_time + i);
    js.applied_command = applied;
    js.applied_owner = applied_owner;
    js.flags = flags;
    return js;
  };
  robots::ActuatorVector applied = robots::ActuatorVector::Zero(n);
  constexpr std::uint64_t kFresh = 200, kHeld = 25;
  double one_step = 0;  // the owner's largest one-step change of command, lately
  for (std::uint64_t k = 0; k < kFresh; ++k) {
    const wire::JointState js = sample(k, applied, k == 0 ? "" : "ctl-owner", 0);
    ASSERT_TRUE(owner.answer(js, ref));
    ASSERT_TRUE(standby.answer(js, ref));
    if (k + 10 >= kFresh) one_step = std::max(one_step, (owner.command().forces - applied).cwiseAbs().maxCoeff());
    applied = owner.command().forces;
  }
  // The owner's answers come late: the plant holds the last one it applied.
  for (std::uint64_t k = kFresh; k < kFresh + kHeld; ++k) {
    const wire::JointState js = sample(k, applied, "ctl-owner", wire::kFlagCommandHeld);
    ASSERT_TRUE(owner.answer(js, ref));
    ASSERT_TRUE(standby.answer(js, ref));
    EXPECT_TRUE(standby.standby());
  }
  // The hand-over: the plant applied the standby's answer to the last step. The owner's loop is
  // the evidence: fed the same reading as if it still owned the plant, it answers what its law
  // would have answered.
  const wire::JointState taken = sample(kFresh + kHeld, standby.command().forces, "ctl-standby", 0);
  wire::JointState as_owner = taken;
  as_owner.applied_owner = "ctl-owner";
  as_owner.applied_command = applied;
  as_owner.flags = wire::kFlagCommandHeld;
  ASSERT_TRUE(owner.answer(as_owner, ref));
  EXPECT_FALSE(owner.standby());
  ASSERT_TRUE(standby.answer(taken, ref));
  EXPECT_FALSE(standby.standby());
  const double owners_step = (owner.command().forces - applied).cwiseAbs().maxCoeff();
  const double difference = (standby.command().forces - owner.command().forces).cwiseAbs().maxCoeff();
  std::printf("%s %s: after %d held steps the standby's first command differs from the owner's law's by %.3g "
              "(the owner's command moved %.3g over them, %.3g in one step before them)\n",
              c.robot.c_str(), c.law.c_str(), static_cast<int>(kHeld), difference, owners_step, one_step);
  // A standby follows the command applied over the step before: one step's change behind.
  EXPECT_LT(difference, 2 * one_step);
  EXPECT_GT(owners_step, 5 * one_step) << "the held steps must leave something to take up";
}

INSTANTIATE_TEST_SUITE_P(Laws, ControlLoopInput,
                         ::testing::Values(Case{"arrow", "pidff"}, Case{"spider4", "rise_ff_ag"}, Case{"spider4", "pid"}),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.robot + "_" + i.param.law; });

}  // namespace
}  // namespace hil::controller
