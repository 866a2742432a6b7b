// The controller's per-sample function refuses a joint state it cannot trust: a non-finite
// encoder reading (or, as a standby, a non-finite applied command) from DDS is not fed to the
// law, so an integrator or filter is not poisoned for the rest of the run. Evidence: after the
// refused sample, the loop answers exactly as a loop that never received it.

#include "controller_node.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace hil::controller {
namespace {

struct Case {
  std::string robot, law;
};

class ControlLoopInput : public ::testing::TestWithParam<Case> {};

TEST_P(ControlLoopInput, ANonFiniteJointStateIsRefusedAndLeavesTheLawUntouched) {
  const Case c = GetParam();
  const auto nominal = robots::make_robot(c.robot);
  const auto law = make_law(c.robot, c.law, "", *nominal);
  ControlLoop hit(*law, "ctl", 10), clean(*law, "ctl", 10);
  const int n = nominal->info().actuators;
  Reference ref;
  ref.x = nominal->info().home;
  ref.xd = ref.xdd = robots::PoseVector::Zero(ref.x.size());
  ref.q.resize(n);
  nominal->inverse_kinematics(ref.x, ref.q);
  ref.qd = ref.qdd = robots::ActuatorVector::Zero(n);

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

INSTANTIATE_TEST_SUITE_P(Laws, ControlLoopInput,
                         ::testing::Values(Case{"arrow", "pidff"}, Case{"spider4", "rise_ff_ag"}, Case{"spider4", "pid"}),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.robot + "_" + i.param.law; });

}  // namespace
}  // namespace hil::controller
