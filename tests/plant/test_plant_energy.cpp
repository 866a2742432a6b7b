// Energy evidence for the plant's integration: the work-energy theorem, computed from quantities
// the integrator does not use (the IKM's q at the period boundaries and the tool position).
//
// With the command held over each period (zero-order hold), the actuators' work over period k is
// exactly Γ_k · (q(t_k+1) − q(t_k)), and a constant tool force F does work F · Δp_tool. So with
// friction off, E = T + V from robot.kinetic_energy / potential_energy must change by exactly
// their sum; the residue is the integration error.

#include "hil/plant/plant.hpp"
#include "plant_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hil::plant::test {
namespace {

using hil::robots::Wrench;

PlantConfig config_for(const std::string& robot, bool friction) {
  PlantConfig c;
  c.robot = robot;
  c.friction.enabled = friction;
  // The true machine differs from the nominal one; the balance must hold for it all the same.
  c.mismatch.mass_scale = 1.08;
  c.mismatch.inertia_scale = 0.93;
  c.mismatch.geometry_offset_m = 2e-4;
  c.mismatch.seed = 11;
  return c;
}

// A cutting-force-sized push at the tool, small enough for the SPIDER4 ψ motor (27 N·m) at the
// end of the 1.135 m spindle offset. Along x when its work must be F · Δp_tool: the ARROW
// workpiece turns about x, so a force along x exerts no torque on it and the reaction does no work.
Wrench tool_force(bool along_x_only) {
  Wrench w = Wrench::Zero();
  if (along_x_only) {
    w[0] = 20.0;
  } else {
    w.head<3>() << 15.0, -10.0, 20.0;
    w.tail<3>() << 0.5, -0.8, 1.0;
  }
  return w;
}

struct Balance {
  double energy_change = 0.0;
  double actuator_work = 0.0;             // Σ Γ_k · Δq_k, exact for a held command
  double wrench_work_by_tool = 0.0;       // F · Δp_tool, exact while the workpiece does not move
  double integrated_wrench_work = 0.0;    // the plant's own ∫ τ_extᵀ ẋ dt
  double integrated_actuator_work = 0.0;  // the plant's own ∫ Γᵀ q̇ dt
  double work_scale = 0.0;                // Σ |Γ_k · Δq_k|, to make residues relative
};

// Follows a reference motion for `duration_s` against a constant tool force. With
// `translation_only` the orientation coordinates are held: the ARROW turntable (which carries
// the workpiece and takes the reaction of the contact, see ArrowRobot::wrench_to_operational)
// stays nearly still and the force is along its axis, so the tool force does work F · Δp_tool.
void run_closed_loop(const PlantSimulator& plant, double duration_s, bool translation_only, Balance& b) {
  const Robot& robot = plant.robot();
  PlantState s = plant.initial_state();
  const Wrench w = tool_force(translation_only);
  EXPECT_TRUE(plant.set_wrench(s, w));
  auto ref = ReferenceMotion::around_home(plant.info());
  ref.frequency_hz = 0.75;  // not a whole number of cycles in one second: the end state differs
  if (translation_only) ref = ref.translations_only();
  const double e0 = plant.mechanical_energy(s);
  const Eigen::Vector3d p0 = robot.tool_position(s.pose);
  ActuatorVector force;
  const int steps = static_cast<int>(std::lround(duration_s / plant.period_s()));
  for (int k = 0; k < steps; ++k) {
    computed_torque(robot, ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
    const CommandVerdict v = plant.apply_command(s, force);
    ASSERT_TRUE(v.accepted()) << "t = " << s.time_s << ": " << to_string(v.status) << ", pose "
                              << s.pose.transpose();
    const ActuatorVector applied = s.commanded_force;
    const ActuatorVector q_before = s.joint_position;
    plant.step(s);
    const double dw = applied.dot(s.joint_position - q_before);
    b.actuator_work += dw;
    b.work_scale += std::abs(dw);
  }
  EXPECT_EQ(s.mode, PlantMode::Commanded) << to_string(s.safe_stop_reason);
  b.energy_change = plant.mechanical_energy(s) - e0;
  b.wrench_work_by_tool = w.head<3>().dot(robot.tool_position(s.pose) - p0);
  b.integrated_wrench_work = s.wrench_work;
  b.integrated_actuator_work = s.actuator_work;
}

class PlantEnergy : public testing::TestWithParam<std::string> {};

TEST_P(PlantEnergy, EnergyChangesByTheWorkOfActuatorsAndToolForceOverOneSecond) {
  const PlantSimulator plant(config_for(GetParam(), /*friction=*/false));
  Balance b;
  ASSERT_NO_FATAL_FAILURE(run_closed_loop(plant, 1.0, /*translation_only=*/true, b));
  // The motion is not trivial: work is done, the energy moves, the tool force works.
  EXPECT_GT(b.work_scale, 1.0);
  EXPECT_GT(std::abs(b.wrench_work_by_tool), 0.1);
  // RK4 at the robot's period: the residue is at the level of round-off of the work sums.
  const double residue = b.energy_change - b.actuator_work - b.wrench_work_by_tool;
  EXPECT_LT(std::abs(residue), 1e-9 * b.work_scale)
      << "ΔE = " << b.energy_change << " J, W_act = " << b.actuator_work << " J, W_tool = " << b.wrench_work_by_tool
      << " J, Σ|dW| = " << b.work_scale << " J";
  EXPECT_NEAR(b.integrated_wrench_work, b.wrench_work_by_tool, 1e-9 * b.work_scale);
  std::cout << "[ " << GetParam() << " ] ΔE = " << b.energy_change << " J, residue " << residue << " J over Σ|dW| = "
            << b.work_scale << " J\n";
  EXPECT_NEAR(b.integrated_actuator_work, b.actuator_work, 1e-9 * b.work_scale);
}

// Every coordinate moving (the ARROW workpiece turning under the contact): the wrench's work is
// path-dependent, so it is the plant's integral of τ_extᵀ ẋ; the actuators' stays exact.
TEST_P(PlantEnergy, EnergyBalanceHoldsWithEveryCoordinateMoving) {
  const PlantSimulator plant(config_for(GetParam(), /*friction=*/false));
  Balance b;
  ASSERT_NO_FATAL_FAILURE(run_closed_loop(plant, 1.0, /*translation_only=*/false, b));
  EXPECT_GT(b.work_scale, 1.0);
  const double residue = b.energy_change - b.actuator_work - b.integrated_wrench_work;
  EXPECT_LT(std::abs(residue), 1e-9 * b.work_scale)
      << "ΔE = " << b.energy_change << " J, W_act = " << b.actuator_work << " J, W_wrench = "
      << b.integrated_wrench_work << " J, Σ|dW| = " << b.work_scale << " J";
  EXPECT_NEAR(b.integrated_actuator_work, b.actuator_work, 1e-9 * b.work_scale);
}

// The residue must come from the integrator: advancing the same closed loop with coarser periods
// (RK4, one sub-step) the residue shrinks as the step is halved, at about the fourth order.
TEST_P(PlantEnergy, EnergyResidueShrinksWithTheStep) {
  const PlantSimulator plant(config_for(GetParam(), /*friction=*/false));
  const Robot& robot = plant.robot();
  auto ref = ReferenceMotion::around_home(plant.info());
  ref.frequency_hz = 0.75;
  for (int i = 0; i < plant.info().dof; ++i) {
    if (plant.info().pose_is_angle[i]) ref.amplitude[i] = 0.0;
  }
  const Wrench w = tool_force(true);
  std::vector<double> residues;
  for (const double dt : {4e-3, 2e-3, 1e-3}) {
    MotionState m{plant.info().home, hil::robots::PoseVector::Zero(plant.info().dof)};
    const double e0 = robot.kinetic_energy(m.x, m.xd) + robot.potential_energy(m.x);
    const Eigen::Vector3d p0 = robot.tool_position(m.x);
    double work = 0.0;
    ActuatorVector q_before, q_after, force;
    hil::robots::PoseVector tau;
    const int steps = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < steps; ++k) {
      robot.wrench_to_operational(m.x, w, tau);
      computed_torque(robot, ref, k * dt, m.x, m.xd, tau, force);
      robot.inverse_kinematics(m.x, q_before);
      advance_rk4(robot, plant.drive(), DriveSource::Command, force, w, dt, 1, m);
      robot.inverse_kinematics(m.x, q_after);
      work += force.dot(q_after - q_before);
    }
    const double de = robot.kinetic_energy(m.x, m.xd) + robot.potential_energy(m.x) - e0;
    residues.push_back(std::abs(de - work - w.head<3>().dot(robot.tool_position(m.x) - p0)));
  }
  std::cout << "[ " << GetParam() << " ] energy residue over 1 s at dt = 4, 2, 1 ms: " << residues[0] << ", "
            << residues[1] << ", " << residues[2] << " J\n";
  for (std::size_t i = 1; i < residues.size(); ++i) {
    EXPECT_LT(residues[i], residues[i - 1] / 6.0) << "halving the step from " << 4e-3 / (1 << (i - 1))
                                                  << " s: residue " << residues[i - 1] << " → " << residues[i];
  }
}

// With Γ = 0 and no wrench, friction is the only non-conservative force: E must fall, by exactly
// the friction work, and without friction it must stay put.
TEST_P(PlantEnergy, FrictionDissipatesAndIsTheOnlyLossWithZeroCommand) {
  for (const bool friction : {true, false}) {
    const PlantSimulator plant(config_for(GetParam(), friction));
    hil::robots::PoseVector v0 = hil::robots::PoseVector::Zero(plant.info().dof);
    for (int i = 0; i < plant.info().dof; ++i) v0[i] = plant.info().pose_is_angle[i] ? 0.2 : 0.05;
    PlantState s = plant.initial_state(plant.info().home, v0);
    const ActuatorVector zero = ActuatorVector::Zero(plant.info().actuators);
    const double e0 = plant.mechanical_energy(s);
    double e_prev = e0;
    const int steps = static_cast<int>(std::lround(0.02 / plant.period_s()));
    for (int k = 0; k < steps; ++k) {
      ASSERT_TRUE(plant.apply_command(s, zero).accepted());
      plant.step(s);
      const double e = plant.mechanical_energy(s);
      if (friction) {
        EXPECT_LT(e, e_prev) << "step " << k << ": friction must dissipate";
      }
      e_prev = e;
    }
    ASSERT_EQ(s.mode, PlantMode::Commanded) << to_string(s.safe_stop_reason);
    const double de = plant.mechanical_energy(s) - e0;
    const double scale = std::abs(e0) + plant.robot().kinetic_energy(plant.info().home, v0);
    if (friction) {
      EXPECT_LT(s.friction_work, -1e-3);
      EXPECT_NEAR(de, s.friction_work, 1e-6 * std::abs(s.friction_work));
    } else {
      EXPECT_EQ(s.friction_work, 0.0);
      EXPECT_NEAR(de, 0.0, 1e-11 * scale) << "E0 = " << e0;
    }
  }
}

// The automatic sub-step count resolves the stiff drive terms (smoothed Coulomb friction): with
// friction on, its trajectory matches one with 8× as many sub-steps to a small fraction of an
// encoder count, through velocity reversals of every actuator; one sub-step to half a count.
TEST_P(PlantEnergy, AutomaticSubstepsMatchAFinerReferenceBelowOneEncoderCount) {
  PlantConfig c = config_for(GetParam(), /*friction=*/true);
  const PlantSimulator plant(c);
  c.substeps = 8 * plant.substeps();
  const PlantSimulator fine(c);
  c.substeps = 1;
  const PlantSimulator single(c);
  RecordProperty("auto_substeps", plant.substeps());
  RecordProperty("stiffness_rate_per_s", std::to_string(plant.stiffness_rate()));

  const auto ref = ReferenceMotion::around_home(plant.info());
  const auto run = [&](const PlantSimulator& p, std::vector<ActuatorVector>& q) {
    PlantState s = p.initial_state();
    ActuatorVector force;
    const int steps = static_cast<int>(std::lround(0.6 / p.period_s()));
    for (int k = 0; k < steps; ++k) {
      computed_torque(p.robot(), ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
      p.apply_command(s, force);
      p.step(s);
      q.push_back(s.joint_position);
    }
    EXPECT_EQ(s.mode, PlantMode::Commanded);
  };
  std::vector<ActuatorVector> q_auto, q_fine, q_single;
  run(plant, q_auto);
  run(fine, q_fine);
  run(single, q_single);
  const auto worst_counts = [&](const std::vector<ActuatorVector>& a) {
    double worst = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      for (int i = 0; i < plant.info().actuators; ++i) {
        const double d = std::abs(a[k][i] - q_fine[k][i]) / plant.config().encoder.resolution[i];
        worst = std::isfinite(d) ? std::max(worst, d) : 1e300;
      }
    }
    return worst;
  };
  const double auto_error = worst_counts(q_auto);
  const double single_error = worst_counts(q_single);
  RecordProperty("auto_error_counts", std::to_string(auto_error));
  RecordProperty("single_substep_error_counts", std::to_string(single_error));
  EXPECT_LT(auto_error, 0.05) << plant.substeps() << " sub-steps; one sub-step gives " << single_error;
  // One sub-step (plant.integrator_substeps: 1, the fast plant for sweeps) stays within half an
  // encoder count of the reference: below what the controllers can see.
  EXPECT_LT(single_error, 0.5) << "one sub-step";
  std::cout << "[ " << GetParam() << " ] auto sub-steps " << plant.substeps() << " (λ_max " << plant.stiffness_rate()
            << "/s): worst deviation from 8× finer " << auto_error << " counts; one sub-step: " << single_error
            << " counts\n";
}

// The first RK4 stage of a period takes the model's terms from the previous period's output
// evaluation (ModelTerms): the trajectory is bit for bit the one computed without them, through
// commands, a wrench, a velocity changed between two periods and a safe stop's brake law.
TEST_P(PlantEnergy, ReusedModelTermsChangeNoBitOfTheTrajectory) {
  const PlantSimulator plant(config_for(GetParam(), /*friction=*/true));
  const auto ref = ReferenceMotion::around_home(plant.info());
  const auto run = [&](bool reuse) {
    PlantState s = plant.initial_state();
    ActuatorVector force;
    std::vector<PoseVector> poses;
    const int steps = static_cast<int>(std::lround(0.4 / plant.period_s()));
    for (int k = 0; k < steps; ++k) {
      if (k == steps / 4) {
        Wrench w = Wrench::Zero();
        w.head<3>() << 15.0, -10.0, 25.0;
        plant.set_wrench(s, w);
      }
      // The state changed from outside between two periods (as a test or a rearm may): the
      // stored terms are not at this velocity any more and must not be taken.
      if (k == steps / 2) s.velocity *= 1.01;
      if (k == 3 * steps / 4) plant.request_safe_stop(s);
      computed_torque(plant.robot(), ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
      plant.apply_command(s, force);
      if (!reuse) s.model_terms.valid = false;
      plant.step(s);
      poses.push_back(s.pose);
      poses.push_back(s.velocity);
    }
    EXPECT_TRUE(s.safe_stop());
    return poses;
  };
  const auto reused = run(true);
  const auto computed = run(false);
  ASSERT_EQ(reused.size(), computed.size());
  for (std::size_t k = 0; k < reused.size(); ++k) {
    ASSERT_TRUE(reused[k] == computed[k]) << "sample " << k / 2 << (k % 2 ? " velocity" : " pose");
  }
}

INSTANTIATE_TEST_SUITE_P(BothRobots, PlantEnergy, testing::Values("arrow", "spider4"), param_name);

}  // namespace
}  // namespace hil::plant::test
