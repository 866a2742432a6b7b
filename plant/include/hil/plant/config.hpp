#pragma once
// Configuration of the simulated machine: everything that makes the plant more than the
// controller's nominal model (friction, parameter mismatch, encoders, saturation, watchdog).
//
// A config is plain data. Per-actuator vectors left empty take the robot's defaults
// (default_plant_config); resolve_plant_config fills them and validates every field against
// the robot, throwing std::invalid_argument with the field name and the expected value.
// Not real-time safe: construction only.

#include "hil/robots/robot.hpp"

#include <optional>
#include <string>
#include <vector>

namespace hil::plant {

// Actuator friction, per actuator, in actuator units (N or N·m, at the actuator coordinate
// q: the output side of a gearhead). The papers neglect it (Saied et al. sec. 2.4, hypothesis 1;
// Escorcia-Hernández et al. sec. II); the real machine does not:
//   Γ_f,i = −(viscous_i q̇_i + coulomb_i tanh(q̇_i / velocity_scale_i)).
// tanh smooths the Coulomb sign so the integrator sees a Lipschitz right-hand side; below
// velocity_scale the machine creeps instead of sticking (creep speed v_s·atanh(Γ/Γ_c)).
struct FrictionConfig {
  bool enabled = true;
  std::vector<double> viscous;         // N·s/m or N·m·s/rad
  std::vector<double> coulomb;         // N or N·m
  std::vector<double> velocity_scale;  // m/s or rad/s
};

// Encoders: what the controller sees. The true q is rounded to the nearest multiple of the
// resolution after optional Gaussian noise (σ in counts) is added, so a reading is always an
// exact multiple of the resolution, as an encoder count is.
struct EncoderConfig {
  std::vector<double> resolution;     // m or rad per count, at the actuator coordinate
  std::vector<double> noise_counts;   // standard deviation of the noise, in counts (0 = none)
  unsigned long long seed = 1;
};

// Braking law of the safe stop (and of holding before the first command): per actuator
//   Γ_brake = sat(Γ_hold(x) − damping ⊙ q̇),  Γ_hold = J (JᵀJ)⁻¹ G(x),  G(x) = h(x, 0),
// i.e. actuator-space damping on top of a minimum-norm gravity hold, clamped to the force
// limits. IEC 60204-1 stop category 2: the drives stay powered and hold the stopped machine.
struct BrakeConfig {
  std::vector<double> damping;  // N·s/m or N·m·s/rad
};

// Gearhead compliance and backlash (the papers' model has neither: its joints are rigid). Per
// actuator, at q. Between a geared actuator's rotor (Robot::rotor_inertia, where the motor's
// torque, the friction and the encoder act: SPIDER4's encoders are on the motors, sec. IV-A) and
// its link, the gearhead passes on
//   τ_g = k·dz(θ − q) + c·(θ̇ − q̇)   while the teeth touch (|θ − q| > b/2), else 0,
// dz the dead zone of the total play b, c = 2ζ·√(k·I_rotor). Sources of the values:
// plant/README.md, "Gearheads".
struct GearheadConfig {
  std::vector<double> stiffness;  // N·m/rad (N/m); 0 = rigid. Empty: rigid everywhere
  std::vector<double> backlash;   // rad (m), total play; needs stiffness > 0 on that actuator
  double damping_ratio = 0.05;
  [[nodiscard]] bool compliant() const noexcept {
    for (double k : stiffness) {
      if (k > 0.0) return true;
    }
    return false;
  }
};

struct PlantConfig {
  std::string robot = "arrow";            // "arrow" or "spider4"
  std::string parameter_file;             // empty: the shipped robots/<robot>/<robot>.yaml
  hil::robots::ParameterMismatch mismatch;  // true machine vs nominal model
  FrictionConfig friction;
  EncoderConfig encoder;
  BrakeConfig brake;
  GearheadConfig gearhead;
  // Sub-steps of the RK4 integrator per control period. 0 = automatic: the smallest n with
  // (period/n)·λ_max <= rk4_stiffness_target, λ_max being the fastest friction/brake decay rate
  // of the mechanism at its home pose (largest eigenvalue of M⁻¹ Jᵀ C J, C the linearized
  // actuator damping). The smoothed Coulomb term is the stiff part: Γ_c / v_s acts as a damper.
  // With the defaults: ARROW λ_max ≈ 1700/s → 2 sub-steps of 0.1 ms; SPIDER4 λ_max ≈ 3300/s →
  // 5 sub-steps of 0.08 ms. test_plant_energy checks them against 8× finer integration: the joint
  // positions agree to 0.04 (ARROW) and 0.0003 (SPIDER4) encoder counts over 0.6 s of tracking.
  int substeps = 0;
  double rk4_stiffness_target = 0.3;
  // Safe stop after this many consecutive periods without a command (LinuxCNC hostmot2 rule:
  // a timeout shorter than 1.5 periods is warned about, since one late sample would trip it).
  // 5 periods = 1 ms on ARROW, 2 ms on SPIDER4. Only accepted commands feed the watchdog, and it
  // runs only once a first command has been accepted (before that the plant holds the machine).
  // The plant process's default in real time is longer (kRealtimeWatchdogS).
  int watchdog_periods = 5;
  // The machine is reported at rest when every |q̇_i| is below this many encoder counts per period.
  double rest_counts_per_period = 0.5;
  // Start pose (operational coordinates); empty = the robot's home.
  std::vector<double> start_pose;
};

// Defaults for a robot, with every per-actuator vector filled (see config.cpp for the sources).
// Throws std::invalid_argument for a robot it does not know.
// The plant process's watchdog in real time when none is given: a time, not a count, sized to
// what a shared machine does. Measured on this 2-core VM with the launcher's SCHED_FIFO 20
// (./hil bench realtime, 4 s per case, two rounds, every vendor pairing): the longest run of
// periods without a fresh command was 3-24 periods (at most 9.6 ms) on SPIDER4 and 5-20 periods
// (at most 4 ms) on ARROW, except ARROW with Fast DDS on both sides at 5 kHz, which overloads the
// machine (53-293 periods: the kernel's real-time throttling stalls for 50 ms). The 5 periods
// of lockstep would have tripped in all but two of those cases.
inline constexpr double kRealtimeWatchdogS = 0.025;
// Lockstep: watchdog_periods' default (5); real time: the periods that make kRealtimeWatchdogS.
int default_watchdog_periods(double period_s, bool realtime);

PlantConfig default_plant_config(const hil::robots::RobotInfo& info);

// Fills empty per-actuator vectors with the robot's defaults and checks every field.
// Throws std::invalid_argument naming the field and what was expected.
PlantConfig resolve_plant_config(const PlantConfig& config, const hil::robots::RobotInfo& info);

// Reads a plant config from YAML. Unknown keys are errors (a typo must not silently fall back to
// a default). Per-actuator fields accept a list or one number for all actuators. Errors name the
// file, the line and the field. Sizes are checked later, by resolve_plant_config.
PlantConfig load_plant_config(const std::string& yaml_file);
PlantConfig parse_plant_config(const std::string& yaml_text, const std::string& source_name = "<string>");

}  // namespace hil::plant
