// Compliant gearheads with backlash (PlantConfig::gearhead) against independent evidence:
// the work-energy theorem with the work computed from the motor angles at the period boundaries,
// the rigid machine as the limit of stiff springs, the analytic preload twist of a machine at
// rest, and the dead zone's torque law.

#include "hil/plant/plant.hpp"
#include "plant_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hil::plant::test {
namespace {

using hil::robots::InverseJacobian;
using hil::robots::Wrench;

constexpr double kRadPerArcmin = std::numbers::pi / (180.0 * 60.0);

// The WITTENSTEIN TP050 MA at ratio 22 (plant/README.md, "Gearheads"): 220 N·m/arcmin, ≤ 1 arcmin.
PlantConfig spider4_with_gearheads(double stiffness_nm_per_rad, double backlash_rad, double damping_ratio,
                                   bool friction) {
  PlantConfig c;
  c.robot = "spider4";
  c.friction.enabled = friction;
  c.mismatch.mass_scale = 1.08;
  c.mismatch.inertia_scale = 0.93;
  c.mismatch.geometry_offset_m = 1e-6;
  c.mismatch.seed = 11;
  c.gearhead.stiffness = {stiffness_nm_per_rad, stiffness_nm_per_rad, stiffness_nm_per_rad, stiffness_nm_per_rad,
                          0.0, 0.0};
  c.gearhead.backlash = {backlash_rad, backlash_rad, backlash_rad, backlash_rad, 0.0, 0.0};
  c.gearhead.damping_ratio = damping_ratio;
  return c;
}

// Tracks the reference around home for `duration_s` by computed torque on the true link state,
// against a constant tool force along x; returns the state at the end.
struct TrackedRun {
  PlantState state;
  double energy_change = 0.0;
  double work_at_motors = 0.0;  // Σ Γ_k · (θ(t_k+1) − θ(t_k)): exact for a held command
  double work_scale = 0.0;
  double tool_work = 0.0;       // F · Δp_tool
};

// How the test closes the loop. On the links' true state (computed torque) suits stiff springs
// only: across a soft spring that loop is non-collocated and goes unstable, as on a real machine.
// Real drives close it at the motor: a PD on θ about the reference's q, plus its inverse dynamics.
enum class Loop { LinkComputedTorque, MotorPd };

void motor_pd(const PlantSimulator& plant, const ReferenceMotion& ref, const PlantState& s, ActuatorVector& force) {
  const Robot& robot = plant.robot();
  PoseVector xr, xdr, xddr;
  ref.at(s.time_s, xr, xdr, xddr);
  ActuatorVector qr, qdr, qddr;
  hil::robots::actuator_motion(robot, xr, xdr, xddr, qr, qdr, qddr);
  hil::robots::inverse_dynamics(robot, xr, xdr, xddr, s.wrench_operational, force);
  for (int i = 0; i < plant.info().actuators; ++i) {
    const bool chain = i < 4;
    const double kp = chain ? 4e4 : 1e3;
    const double kd = chain ? 600.0 : 30.0;
    force[i] += kp * (qr[i] - s.motor_position[i]) + kd * (qdr[i] - s.motor_velocity[i]);
  }
}

TrackedRun track(const PlantSimulator& plant, double duration_s, Loop loop = Loop::MotorPd, double frequency_hz = 0.75,
                 int* periods_in_play = nullptr) {
  const Robot& robot = plant.robot();
  TrackedRun r;
  r.state = plant.initial_state();
  PlantState& s = r.state;
  Wrench w = Wrench::Zero();
  w[0] = 20.0;
  EXPECT_TRUE(plant.set_wrench(s, w));
  auto ref = ReferenceMotion::around_home(plant.info()).translations_only();
  ref.frequency_hz = frequency_hz;
  const double e0 = plant.mechanical_energy(s);
  const Eigen::Vector3d p0 = robot.tool_position(s.pose);
  ActuatorVector force;
  const int steps = static_cast<int>(std::lround(duration_s / plant.period_s()));
  for (int k = 0; k < steps; ++k) {
    if (loop == Loop::MotorPd) {
      motor_pd(plant, ref, s, force);
    } else {
      computed_torque(robot, ref, s.time_s, s.pose, s.velocity, s.wrench_operational, force);
    }
    EXPECT_TRUE(plant.apply_command(s, force).accepted());
    const ActuatorVector applied = s.commanded_force;
    const ActuatorVector motor_before = s.motor_position;
    plant.step(s);
    const double dw = applied.dot(s.motor_position - motor_before);
    if (periods_in_play != nullptr) {
      for (int i = 0; i < 4; ++i) {
        if (std::abs(s.motor_position[i] - s.joint_position[i]) < plant.drive().gear_half_play[i]) {
          ++*periods_in_play;
          break;
        }
      }
    }
    r.work_at_motors += dw;
    r.work_scale += std::abs(dw);
  }
  EXPECT_EQ(s.mode, PlantMode::Commanded) << to_string(s.safe_stop_reason);
  r.energy_change = plant.mechanical_energy(s) - e0;
  r.tool_work = w.head<3>().dot(robot.tool_position(s.pose) - p0);
  return r;
}

TEST(Gearhead, TorqueIsZeroInThePlayAndTheSpringBeyondItContinuousAtTheEdge) {
  DriveModel d;
  d.gear_stiffness = ActuatorVector::Constant(1, 1000.0);
  d.gear_half_play = ActuatorVector::Constant(1, 0.01);
  d.gear_damping = ActuatorVector::Constant(1, 5.0);
  EXPECT_EQ(gear_torque(d, 0, 0.0, 3.0), 0.0);     // in the play no damping either: the teeth do not touch
  EXPECT_EQ(gear_torque(d, 0, 0.0099, 3.0), 0.0);
  EXPECT_EQ(gear_torque(d, 0, -0.0099, -3.0), 0.0);
  EXPECT_NEAR(gear_torque(d, 0, 0.03, 0.0), 1000.0 * 0.02, 1e-12);
  EXPECT_NEAR(gear_torque(d, 0, -0.03, 0.0), -1000.0 * 0.02, 1e-12);
  EXPECT_NEAR(gear_torque(d, 0, 0.03, 2.0), 1000.0 * 0.02 + 5.0 * 2.0, 1e-12);
  EXPECT_NEAR(gear_torque(d, 0, 0.010001, 0.0), 1000.0 * 1e-6, 1e-9);  // the spring starts from 0
  EXPECT_NEAR(gear_spring_energy(d, 0, 0.03), 0.5 * 1000.0 * 0.02 * 0.02, 1e-12);
  EXPECT_EQ(gear_spring_energy(d, 0, 0.005), 0.0);
}

// Friction and damping off: the only work is the motors' and the tool force's. Each motor's work
// over a period is Γ·Δθ exactly (Γ held), read off the motor angles the integrator produced; the
// change of T_links + ½ θ̇ᵀ I_r θ̇ + V + ½ Σ k dz² must equal it.
TEST(Gearhead, EnergyChangesByTheWorkAtTheMotorsWithAndWithoutBacklash) {
  const double k = 220.0 / kRadPerArcmin;
  for (const double play : {0.0, 1.0 * kRadPerArcmin}) {
    const PlantSimulator plant(spider4_with_gearheads(k, play, 0.0, /*friction=*/false));
    const TrackedRun r = track(plant, 1.0);
    EXPECT_GT(r.work_scale, 1.0);
    EXPECT_GT(std::abs(r.tool_work), 0.01);
    const double residue = r.energy_change - r.work_at_motors - r.tool_work;
    std::cout << "[ play " << play / kRadPerArcmin << " arcmin ] ΔE = " << r.energy_change << " J, residue "
              << residue << " J over Σ|dW| = " << r.work_scale << " J, " << plant.substeps() << " sub-steps\n";
    // The dead zone's kink costs RK4 its order where the teeth meet; without play it is smooth.
    EXPECT_LT(std::abs(residue), (play > 0.0 ? 1e-6 : 1e-9) * r.work_scale) << "play " << play;
    EXPECT_NEAR(r.state.actuator_work, r.work_at_motors, 1e-6 * r.work_scale);
    EXPECT_EQ(r.state.gear_work, 0.0);
  }
}

// Fast enough that inertia outweighs gravity and the chains' torques change sign: the teeth part,
// cross the play and meet again, and the balance still holds to the order the kinks allow.
TEST(Gearhead, EnergyBalanceHoldsWhereTheTeethCrossThePlay) {
  const double play = 1.0 * kRadPerArcmin;
  const PlantSimulator plant(spider4_with_gearheads(220.0 / kRadPerArcmin, play, 0.0, /*friction=*/false));
  int in_play = 0;
  const TrackedRun r = track(plant, 1.0, Loop::MotorPd, 4.0, &in_play);
  EXPECT_GT(in_play, 20) << "no chain's torque crossed zero: the test does not reach the play";
  const double residue = r.energy_change - r.work_at_motors - r.tool_work;
  std::cout << "[ 4 Hz ] " << in_play << " periods with a chain in its play; residue " << residue << " J over Σ|dW| = "
            << r.work_scale << " J\n";
  EXPECT_LT(std::abs(residue), 1e-6 * r.work_scale);
}

// With damping the springs' losses are the plant's gear_work, and they close the balance.
TEST(Gearhead, DampingDissipatesWhatTheBalanceMisses) {
  const PlantSimulator plant(spider4_with_gearheads(220.0 / kRadPerArcmin, 0.0, 0.05, /*friction=*/false));
  const TrackedRun r = track(plant, 1.0);
  EXPECT_LT(r.state.gear_work, 0.0);
  const double residue = r.energy_change - r.work_at_motors - r.tool_work - r.state.gear_work;
  EXPECT_LT(std::abs(residue), 1e-8 * r.work_scale) << "gear work " << r.state.gear_work;
}

// The rigid model is the limit of stiff gearheads (the rotors moved to the motor side and back
// must give M and h again). Same sub-steps for all, so that only the model differs.
TEST(Gearhead, StiffGearheadsConvergeToTheRigidMachine) {
  const auto with = [](double k) {
    PlantConfig c = spider4_with_gearheads(k, 0.0, 0.3, /*friction=*/true);
    c.substeps = 60;
    return c;
  };
  const TrackedRun reference = track(PlantSimulator(with(0.0)), 0.5, Loop::LinkComputedTorque);
  double previous = 0.0;
  for (const double k : {1e7, 1e9}) {
    const TrackedRun r = track(PlantSimulator(with(k)), 0.5, Loop::LinkComputedTorque);
    const double gap = (r.state.pose - reference.state.pose).norm();
    std::cout << "[ k = " << k << " N·m/rad ] |x − x_rigid| = " << gap << " m after 0.5 s\n";
    // Twists are about Γ/k ≈ 300/k rad, a few 1e-5 m/k·1e5 at the plate; the paths stay far closer.
    EXPECT_LT(gap, 1e-8);
    if (previous > 0.0) {
      EXPECT_LT(gap, previous / 10.0) << "the gap does not fall with the stiffness";
    }
    previous = gap;
  }
}

// At rest under the holding law each gearhead carries its share of the weight: twisted by
// Γ_hold/k plus half the play, which the encoder (on the motor) sees and the link does not.
TEST(Gearhead, AMachineAtRestHangsInItsGearheadsAndStaysThere) {
  const double k = 220.0 / kRadPerArcmin;
  const double play = 1.0 * kRadPerArcmin;
  const PlantSimulator plant(spider4_with_gearheads(k, play, 0.05, /*friction=*/true));
  PlantState s = plant.initial_state();
  InverseJacobian J;
  plant.robot().inverse_jacobian(s.pose, J);
  ActuatorVector hold;
  gravity_hold(plant.robot(), s.pose, J, hold);
  const double resolution = plant.config().encoder.resolution[0];
  for (int i = 0; i < 4; ++i) {
    const double twist = hold[i] / k + std::copysign(play / 2.0, hold[i]);
    EXPECT_GT(std::abs(hold[i]), 100.0);
    EXPECT_NEAR(s.motor_position[i] - s.joint_position[i], twist, 1e-12) << "chain " << i;
    EXPECT_NEAR(s.encoder_position[i] - s.joint_position[i], twist, resolution) << "chain " << i;
  }
  for (int i = 4; i < 6; ++i) EXPECT_EQ(s.motor_position[i], s.joint_position[i]) << "the wrist stays rigid";
  const PoseVector start = s.pose;
  for (int k_step = 0; k_step < 2500; ++k_step) plant.step(s);
  EXPECT_EQ(s.mode, PlantMode::Holding);
  EXPECT_LT((s.pose - start).norm(), 1e-9) << "the preload is not an equilibrium";
}

TEST(Gearhead, AGearheadNeedsARotorAndBacklashNeedsASpring) {
  PlantConfig arrow;
  arrow.robot = "arrow";
  arrow.gearhead.stiffness = {1e6};
  try {
    const PlantSimulator plant(arrow);
    FAIL() << "ARROW's direct drives took a gearhead";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gearhead.stiffness[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no rotor inertia"), std::string::npos) << e.what();
  }
  PlantConfig loose = spider4_with_gearheads(0.0, 1e-4, 0.05, true);
  try {
    const PlantSimulator plant(loose);
    FAIL() << "backlash without a spring was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gearhead.backlash[0]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_plant_config("robot: spider4\ngearhead: {stiffness: 1e6, damping_ratio: -1}\n"),
               std::invalid_argument);
  const PlantConfig parsed = parse_plant_config("robot: spider4\ngearhead: {stiffness: [1e6, 1e6, 1e6, 1e6, 0, 0]}\n");
  EXPECT_TRUE(parsed.gearhead.compliant());
}

// Rigid gearheads given explicitly change nothing, to the last bit.
TEST(Gearhead, ZeroStiffnessIsTheRigidPlantExactly) {
  PlantConfig plain;
  plain.robot = "spider4";
  PlantConfig zeros = plain;
  zeros.gearhead.stiffness.assign(6, 0.0);
  const TrackedRun a = track(PlantSimulator(plain), 0.3);
  const TrackedRun b = track(PlantSimulator(zeros), 0.3);
  EXPECT_EQ(a.state.pose, b.state.pose);
  EXPECT_EQ(a.state.encoder_count, b.state.encoder_count);
}

}  // namespace
}  // namespace hil::plant::test
