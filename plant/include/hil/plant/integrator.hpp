#pragma once
// The plant's equations of motion in operational coordinates and their fixed-step RK4
// integration. Real-time safe: no function here allocates or throws.
//
//   M(x) ẍ + h(x, ẋ) = Jᵀ (Γ + Γ_f(q̇)) + τ_ext(x, w),   q̇ = J(x) ẋ
//
// M, h: the robot's dynamic model (ARROW: Saied et al. eq. 16-24; SPIDER4: Escorcia-Hernández
// et al. eq. 2-9), Γ the actuator forces (the held command, or the brake law), Γ_f the actuator
// friction the papers neglect, τ_ext the tool wrench mapped by robot.wrench_to_operational.
// The works done by Γ, Γ_f and the wrench are integrated with the motion, so the energy
// balance can be read off the state.
//
// With compliant gearheads (config.hpp GearheadConfig) each geared actuator gains a motor
// coordinate θ_i on the far side of a torsional spring with backlash:
//
//   I_r,i θ̈_i = Γ_i + Γ_f,i(θ̇_i) − τ_g,i,     M_l(x) ẍ + h_l(x, ẋ) = Jᵀ τ_g + τ_ext,
//   M_l = M − Jᵀ diag(I_r) J,   h_l = h − Jᵀ diag(I_r) J̇ ẋ,
//
// I_r = Robot::rotor_inertia (the rotor leaves the link's inertia for the motor side) and
// τ_g,i = Γ_i + Γ_f,i(q̇_i) on the actuators that stay rigid, so that with every stiffness zero the
// equations are the rigid ones above. The spring's energy and the work of its damping join the
// balance: d/dt (T_l + ½ θ̇ᵀ I_r θ̇ + V + ½ Σ k dz²) = Γᵀ v_m + Γ_fᵀ v_m + τ_extᵀ ẋ − Σ c (θ̇ − q̇)²,
// v_m the motor speeds (θ̇ where compliant, q̇ where rigid).

#include "hil/robots/robot.hpp"

namespace hil::plant {

// What acts at the actuators besides the controller's command. Per-actuator, actuator units.
struct DriveModel {
  bool friction = true;
  hil::robots::ActuatorVector viscous;
  hil::robots::ActuatorVector coulomb;
  hil::robots::ActuatorVector velocity_scale;
  hil::robots::ActuatorVector brake_damping;
  hil::robots::ActuatorVector force_limit;
  // Gearheads, resolved per actuator; every entry zero on a rigid actuator.
  bool compliant = false;  // some actuator has a gearhead spring
  hil::robots::ActuatorVector rotor_inertia;   // I_r, moved from the link to the motor side
  hil::robots::ActuatorVector gear_stiffness;  // k
  hil::robots::ActuatorVector gear_half_play;  // b/2
  hil::robots::ActuatorVector gear_damping;    // c
};

enum class DriveSource : unsigned char {
  Command,  // the held command, constant over the period (zero-order hold, as a DAC)
  Brake,    // the braking law, evaluated continuously (the drive's own inner loop)
};

struct MotionState {
  hil::robots::PoseVector x;
  hil::robots::PoseVector xd;
  double actuator_work = 0.0;  // ∫ Γᵀ q̇ dt
  double friction_work = 0.0;  // ∫ Γ_fᵀ q̇ dt  (<= 0)
  double wrench_work = 0.0;    // ∫ τ_extᵀ ẋ dt
  // Compliant gearheads only (empty otherwise): the motor angles θ and speeds θ̇ at q's scale
  // (the rotor's angle over the ratio), and the work of the gearhead damping (<= 0).
  hil::robots::ActuatorVector motor{};
  hil::robots::ActuatorVector motor_d{};
  double gear_work = 0.0;
};

struct Evaluation {
  hil::robots::PoseVector xdd;
  hil::robots::ActuatorVector qd;
  hil::robots::ActuatorVector actuator_force;
  hil::robots::ActuatorVector friction_force;
  hil::robots::PoseVector tau_ext;
  double actuator_power = 0.0;
  double friction_power = 0.0;
  double wrench_power = 0.0;
  // Compliant gearheads only.
  hil::robots::ActuatorVector motor_velocity;  // v_m: θ̇ where compliant, q̇ where rigid
  hil::robots::ActuatorVector motor_dd;        // θ̈ (0 where rigid)
  hil::robots::ActuatorVector gear_torque;     // τ_g, what reaches the links
  double gear_power = 0.0;                     // −Σ c (θ̇ − q̇)² while the teeth touch
};

// The model's terms at one state (x, ẋ): the plant's output evaluation at the end of a period
// and the first RK4 stage of the next one are at the same state, so the second takes them from
// the first (rigid drives only). Used only where both x and ẋ equal the stored ones, bit for bit.
struct ModelTerms {
  hil::robots::PoseVector x;
  hil::robots::PoseVector xd;
  hil::robots::InverseJacobian J;
  hil::robots::OperationalDynamics dynamics;
  bool valid = false;
  [[nodiscard]] bool at(const hil::robots::PoseVector& x_now, const hil::robots::PoseVector& xd_now) const noexcept {
    return valid && x.size() == x_now.size() && x == x_now && xd == xd_now;
  }
};

// The torque a gearhead passes on at twist θ − q and twist rate θ̇ − q̇:
// k·dz(twist) + c·rate while the teeth touch (|twist| > b/2), else 0.
[[nodiscard]] double gear_torque(const DriveModel& drive, int actuator, double twist, double rate) noexcept;
// Its spring energy ½ k dz(twist)².
[[nodiscard]] double gear_spring_energy(const DriveModel& drive, int actuator, double twist) noexcept;

// Γ_f,i = −(b_i q̇_i + Γc_i tanh(q̇_i / v_s,i)).
void actuator_friction(const DriveModel& drive, const hil::robots::ActuatorVector& qd,
                       hil::robots::ActuatorVector& friction) noexcept;

// Γ_hold = J (JᵀJ)⁻¹ h(x, 0): the minimum-norm actuator forces that balance gravity at rest.
void gravity_hold(const hil::robots::Robot& robot, const hil::robots::PoseVector& x,
                  const hil::robots::InverseJacobian& J, hil::robots::ActuatorVector& hold) noexcept;

// Γ_brake = clamp(Γ_hold(x) − D q̇, ±limit).
void brake_force(const hil::robots::Robot& robot, const DriveModel& drive, const hil::robots::PoseVector& x,
                 const hil::robots::InverseJacobian& J, const hil::robots::ActuatorVector& qd,
                 hil::robots::ActuatorVector& force) noexcept;

// Right-hand side of the equations of motion at (x, ẋ) and, with compliant gearheads, (θ, θ̇).
// With `terms`: the model's terms are taken from it when it holds this (x, ẋ), else computed and
// kept in it.
void evaluate_motion(const hil::robots::Robot& robot, const DriveModel& drive, DriveSource source,
                     const hil::robots::ActuatorVector& command, const hil::robots::Wrench& wrench,
                     const hil::robots::PoseVector& x, const hil::robots::PoseVector& xd,
                     const hil::robots::ActuatorVector& motor, const hil::robots::ActuatorVector& motor_d,
                     Evaluation& out, ModelTerms* terms = nullptr) noexcept;

// Advances `state` by `substeps` classical RK4 steps of dt / substeps each, command and wrench
// held over the interval. `terms` (may be null): the model's terms at the start state, if known.
void advance_rk4(const hil::robots::Robot& robot, const DriveModel& drive, DriveSource source,
                 const hil::robots::ActuatorVector& command, const hil::robots::Wrench& wrench, double dt,
                 int substeps, MotionState& state, ModelTerms* terms = nullptr) noexcept;

}  // namespace hil::plant
