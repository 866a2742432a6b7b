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
};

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

// Right-hand side of the equations of motion at (x, ẋ).
void evaluate_motion(const hil::robots::Robot& robot, const DriveModel& drive, DriveSource source,
                     const hil::robots::ActuatorVector& command, const hil::robots::Wrench& wrench,
                     const hil::robots::PoseVector& x, const hil::robots::PoseVector& xd,
                     Evaluation& out) noexcept;

// Advances `state` by `substeps` classical RK4 steps of dt / substeps each, command and wrench
// held over the interval.
void advance_rk4(const hil::robots::Robot& robot, const DriveModel& drive, DriveSource source,
                 const hil::robots::ActuatorVector& command, const hil::robots::Wrench& wrench, double dt,
                 int substeps, MotionState& state) noexcept;

}  // namespace hil::plant
