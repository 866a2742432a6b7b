// The plant must survive a bad controller: saturation, rejection of bad commands, the watchdog's
// safe stop (brakes to rest, holds against gravity, latches until re-armed), start-pose checks.

#include "hil/plant/plant.hpp"
#include "plant_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hil::plant::test {
namespace {

PlantConfig config_for(const std::string& robot) {
  PlantConfig c;
  c.robot = robot;
  c.mismatch.mass_scale = 1.05;
  c.mismatch.geometry_offset_m = 1e-4;
  c.mismatch.seed = 3;
  return c;
}

class PlantSafety : public testing::TestWithParam<std::string> {
 protected:
  PlantSafety() : plant_(config_for(GetParam())) {}

  // Follows the reference motion for `seconds`, leaving the machine moving.
  void track(PlantState& s, double seconds) const {
    const auto ref = ReferenceMotion::around_home(plant_.info());
    ActuatorVector force;
    const int steps = static_cast<int>(std::lround(seconds / plant_.period_s()));
    for (int k = 0; k < steps; ++k) {
      computed_torque(plant_.robot(), ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
      ASSERT_TRUE(plant_.apply_command(s, force).accepted());
      plant_.step(s);
    }
  }

  void expect_within_limits(const PlantState& s) const {
    for (int i = 0; i < plant_.info().actuators; ++i) {
      ASSERT_TRUE(std::isfinite(s.applied_force[i]));
      ASSERT_LE(std::abs(s.applied_force[i]), plant_.info().force_limit[i]) << "actuator " << i;
    }
  }

  PlantSimulator plant_;
};

TEST_P(PlantSafety, CommandsBeyondTheLimitAreSaturatedAndCounted) {
  PlantState s = plant_.initial_state();
  const auto& limit = plant_.info().force_limit;
  const int n = plant_.info().actuators;
  ActuatorVector cmd = 0.5 * limit;
  cmd[0] = 3.0 * limit[0];
  cmd[n - 1] = -2.0 * limit[n - 1];
  const CommandVerdict v = plant_.apply_command(s, cmd);
  EXPECT_EQ(v.status, CommandStatus::Saturated);
  EXPECT_TRUE(v.accepted());
  EXPECT_EQ(v.saturated_components, 2);
  EXPECT_EQ(v.component, 0);
  EXPECT_DOUBLE_EQ(v.value, 3.0 * limit[0]);
  EXPECT_DOUBLE_EQ(s.commanded_force[0], limit[0]);
  EXPECT_DOUBLE_EQ(s.commanded_force[n - 1], -limit[n - 1]);
  for (int i = 1; i < n - 1; ++i) EXPECT_DOUBLE_EQ(s.commanded_force[i], 0.5 * limit[i]);
  EXPECT_TRUE(s.last_command_saturated);
  EXPECT_EQ(s.counters.commands_saturated, 1u);
  EXPECT_EQ(s.counters.commands_applied, 1u);
  plant_.step(s);
  expect_within_limits(s);
  EXPECT_DOUBLE_EQ(s.applied_force[0], limit[0]);

  // Exactly at the limit is not saturation.
  const CommandVerdict at = plant_.apply_command(s, limit);
  EXPECT_EQ(at.status, CommandStatus::Applied);
  EXPECT_FALSE(s.last_command_saturated);
}

TEST_P(PlantSafety, NonFiniteOrWronglySizedCommandsAreRejectedAndThePreviousOneHeld) {
  PlantState s = plant_.initial_state();
  const int n = plant_.info().actuators;
  ActuatorVector good = 0.01 * plant_.info().force_limit;
  ASSERT_EQ(plant_.apply_command(s, good).status, CommandStatus::Applied);
  plant_.step(s);

  ActuatorVector nan_cmd = good;
  nan_cmd[2] = std::numeric_limits<double>::quiet_NaN();
  CommandVerdict v = plant_.apply_command(s, nan_cmd);
  EXPECT_EQ(v.status, CommandStatus::RejectedNonFinite);
  EXPECT_FALSE(v.accepted());
  EXPECT_EQ(v.component, 2);
  EXPECT_TRUE(std::isnan(v.value));
  EXPECT_TRUE(s.last_command_rejected);

  ActuatorVector inf_cmd = good;
  inf_cmd[n - 1] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(plant_.apply_command(s, inf_cmd).status, CommandStatus::RejectedNonFinite);

  const ActuatorVector short_cmd = ActuatorVector::Zero(n - 1);
  v = plant_.apply_command(s, short_cmd);
  EXPECT_EQ(v.status, CommandStatus::RejectedSize);
  EXPECT_EQ(v.received_size, n - 1);
  const ActuatorVector long_cmd = ActuatorVector::Zero(hil::robots::kMaxActuators);
  if (n < hil::robots::kMaxActuators) {
    EXPECT_EQ(plant_.apply_command(s, long_cmd).status, CommandStatus::RejectedSize);
  }
  const ActuatorVector empty;
  EXPECT_EQ(plant_.apply_command(s, empty).status, CommandStatus::RejectedSize);

  plant_.step(s);
  EXPECT_EQ(s.commanded_force, good);
  EXPECT_EQ(s.applied_force, good);
  EXPECT_TRUE(s.applied_force.allFinite());
  EXPECT_EQ(s.counters.commands_rejected_non_finite, 2u);
  EXPECT_EQ(s.counters.commands_rejected_size, n < hil::robots::kMaxActuators ? 3u : 2u);
  EXPECT_EQ(s.counters.commands_applied, 1u);
}

// Garbage does not keep the watchdog fed: a controller sending only NaN is a silent controller.
TEST_P(PlantSafety, RejectedCommandsDoNotFeedTheWatchdog) {
  PlantState s = plant_.initial_state();
  track(s, 0.01);
  ActuatorVector nan_cmd = s.commanded_force;
  nan_cmd[0] = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < plant_.config().watchdog_periods; ++k) {
    plant_.apply_command(s, nan_cmd);
    plant_.step(s);
  }
  EXPECT_EQ(s.mode, PlantMode::SafeStop);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::Watchdog);
}

TEST_P(PlantSafety, SilenceTripsTheSafeStopWhichBrakesToRestHoldsAndLatchesUntilRearm) {
  PlantState s = plant_.initial_state();
  track(s, 0.3);  // moving at a few cm/s
  ASSERT_EQ(s.mode, PlantMode::Commanded);
  ASSERT_FALSE(s.at_rest);
  const double speed_before = s.joint_velocity.cwiseAbs().maxCoeff();
  ASSERT_GT(speed_before, 1e-3);

  const int n_silent = plant_.config().watchdog_periods;
  EXPECT_EQ(n_silent, 5);
  for (int k = 1; k < n_silent; ++k) {
    plant_.step(s);
    EXPECT_EQ(s.mode, PlantMode::Commanded) << "tripped after " << k << " silent periods";
  }
  plant_.step(s);
  ASSERT_EQ(s.mode, PlantMode::SafeStop);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::Watchdog);
  EXPECT_EQ(s.counters.safe_stops, 1u);

  // Brakes within the force limits until at rest, inside the workspace.
  double rest_time = -1.0;
  const double t_trip = s.time_s;
  for (int k = 0; k < static_cast<int>(1.0 / plant_.period_s()); ++k) {
    plant_.step(s);
    expect_within_limits(s);
    ASSERT_TRUE(plant_.robot().workspace_violation(s.pose).empty()) << plant_.robot().workspace_violation(s.pose);
    if (s.at_rest && rest_time < 0.0) rest_time = s.time_s - t_trip;
  }
  ASSERT_GE(rest_time, 0.0) << "not at rest one second after the trip; speed " << s.joint_velocity.transpose();
  EXPECT_LT(rest_time, 0.5);
  RecordProperty("stop_time_s", std::to_string(rest_time));
  std::cout << "[ " << GetParam() << " ] at rest " << rest_time * 1e3 << " ms after the trip, from "
            << speed_before << " (max |q̇|)\n";

  // Holds against gravity: the encoders do not move over a further half second.
  const EncoderCounts held = s.encoder_count;
  const auto noise_free_drift = [&] {
    double worst = 0.0;
    for (int i = 0; i < plant_.info().actuators; ++i) {
      worst = std::max(worst, std::abs(static_cast<double>(s.encoder_count[i] - held[i])));
    }
    return worst;
  };
  ActuatorVector cmd = 0.2 * plant_.info().force_limit;
  for (int k = 0; k < static_cast<int>(0.5 / plant_.period_s()); ++k) {
    // Latched: every command is ignored.
    EXPECT_EQ(plant_.apply_command(s, cmd).status, CommandStatus::IgnoredSafeStop);
    plant_.step(s);
  }
  EXPECT_LE(noise_free_drift(), 1.0);
  EXPECT_EQ(s.mode, PlantMode::SafeStop);
  EXPECT_TRUE(s.at_rest);

  // Explicit re-arm: holding until the next command, then commanded again.
  EXPECT_TRUE(plant_.rearm(s));
  EXPECT_FALSE(plant_.rearm(s));
  EXPECT_EQ(s.mode, PlantMode::Holding);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::None);
  for (int k = 0; k < 3 * n_silent; ++k) plant_.step(s);  // holding is not watched
  EXPECT_EQ(s.mode, PlantMode::Holding);
  EXPECT_LE(noise_free_drift(), 1.0);
  track(s, 0.05);
  EXPECT_EQ(s.mode, PlantMode::Commanded);
  EXPECT_EQ(s.counters.rearms, 1u);
}

TEST_P(PlantSafety, RequestedSafeStopReportsItsReason) {
  PlantState s = plant_.initial_state();
  track(s, 0.1);
  plant_.request_safe_stop(s);
  EXPECT_EQ(s.mode, PlantMode::SafeStop);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::Requested);
  // A second request does not overwrite the first reason.
  plant_.request_safe_stop(s, SafeStopReason::Watchdog);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::Requested);
  EXPECT_EQ(s.counters.safe_stops, 1u);
  EXPECT_STREQ(to_string(s.safe_stop_reason), "requested");
}

TEST_P(PlantSafety, LeavingTheWorkspaceTripsTheLimitSafeStop) {
  PlantState s = plant_.initial_state();
  // Constant acceleration command along the first axis, towards the upper bound.
  hil::robots::PoseVector xdd = hil::robots::PoseVector::Zero(plant_.info().dof);
  xdd[0] = 4.0;
  ActuatorVector force;
  bool tripped = false;
  for (int k = 0; k < static_cast<int>(2.0 / plant_.period_s()) && !tripped; ++k) {
    hil::robots::inverse_dynamics(plant_.robot(), s.pose, s.velocity, xdd, s.wrench_operational, force);
    plant_.apply_command(s, force);
    plant_.step(s);
    tripped = s.safe_stop();
  }
  ASSERT_TRUE(tripped);
  EXPECT_EQ(s.safe_stop_reason, SafeStopReason::WorkspaceLimit);
  EXPECT_EQ(s.counters.workspace_violations, 1u);
  for (int k = 0; k < static_cast<int>(1.0 / plant_.period_s()); ++k) {
    plant_.step(s);
    expect_within_limits(s);
  }
  EXPECT_TRUE(s.at_rest);
  EXPECT_TRUE(s.pose.allFinite());
}

TEST_P(PlantSafety, StartPoseOutsideTheWorkspaceIsRefusedWithTheRobotsMessage) {
  const auto& info = plant_.info();
  hil::robots::PoseVector x = info.home;
  x[2] = info.workspace[2].max + 0.05;
  try {
    (void)plant_.initial_state(x);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(info.pose_names[2]), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("start pose"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)plant_.initial_state(info.home.head(info.dof - 1)), std::invalid_argument);

  PlantConfig c = config_for(GetParam());
  c.start_pose.assign(x.data(), x.data() + x.size());
  const PlantSimulator from_config(c);
  EXPECT_THROW((void)from_config.initial_state(), std::invalid_argument);
  c.start_pose.assign(info.home.data(), info.home.data() + info.home.size());
  c.start_pose[0] += 0.01;
  const PlantState s = PlantSimulator(c).initial_state();
  EXPECT_DOUBLE_EQ(s.pose[0], info.home[0] + 0.01);
}

TEST_P(PlantSafety, HoldingBeforeTheFirstCommandKeepsTheMachineAtHome) {
  PlantState s = plant_.initial_state();
  EXPECT_EQ(s.mode, PlantMode::Holding);
  for (int k = 0; k < 500; ++k) plant_.step(s);
  EXPECT_EQ(s.mode, PlantMode::Holding);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT((s.pose - plant_.info().home).cwiseAbs().maxCoeff(), 1e-9);
  expect_within_limits(s);
}

TEST_P(PlantSafety, NonFiniteWrenchIsRefused) {
  PlantState s = plant_.initial_state();
  hil::robots::Wrench w = hil::robots::Wrench::Zero();
  w[0] = 10.0;
  EXPECT_TRUE(plant_.set_wrench(s, w));
  hil::robots::Wrench bad = w;
  bad[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(plant_.set_wrench(s, bad));
  EXPECT_EQ(s.wrench, w);
}

INSTANTIATE_TEST_SUITE_P(BothRobots, PlantSafety, testing::Values("arrow", "spider4"), param_name);

}  // namespace
}  // namespace hil::plant::test
