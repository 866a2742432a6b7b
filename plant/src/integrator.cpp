#include "hil/plant/integrator.hpp"

#include <Eigen/Cholesky>

#include <cmath>

namespace hil::plant {

using hil::robots::ActuatorVector;
using hil::robots::InverseJacobian;
using hil::robots::OperationalDynamics;
using hil::robots::OperationalMatrix;
using hil::robots::PoseVector;
using hil::robots::Robot;
using hil::robots::Wrench;

void actuator_friction(const DriveModel& drive, const ActuatorVector& qd, ActuatorVector& friction) noexcept {
  friction.resize(qd.size());
  if (!drive.friction) {
    friction.setZero();
    return;
  }
  for (Eigen::Index i = 0; i < qd.size(); ++i) {
    friction[i] = -(drive.viscous[i] * qd[i] + drive.coulomb[i] * std::tanh(qd[i] / drive.velocity_scale[i]));
  }
}

void gravity_hold(const Robot& robot, const PoseVector& x, const InverseJacobian& J, ActuatorVector& hold) noexcept {
  OperationalDynamics at_rest;
  const PoseVector zero = PoseVector::Zero(x.size());
  robot.dynamics(x, zero, at_rest);  // h(x, 0) = G(x): the velocity terms vanish at rest
  // Minimum-norm solution of Jᵀ Γ = G, as in the inverse dynamics (Saied et al. eq. 22).
  const OperationalMatrix JtJ = J.transpose() * J;
  const PoseVector y = JtJ.ldlt().solve(at_rest.bias);
  hold.noalias() = J * y;
}

void brake_force(const Robot& robot, const DriveModel& drive, const PoseVector& x, const InverseJacobian& J,
                 const ActuatorVector& qd, ActuatorVector& force) noexcept {
  gravity_hold(robot, x, J, force);
  for (Eigen::Index i = 0; i < force.size(); ++i) {
    const double f = force[i] - drive.brake_damping[i] * qd[i];
    force[i] = std::clamp(f, -drive.force_limit[i], drive.force_limit[i]);
  }
}

namespace {

// dz(twist): the twist beyond the play, 0 while the teeth do not touch.
double engaged_twist(const DriveModel& drive, int i, double twist) noexcept {
  const double b = drive.gear_half_play[i];
  return twist > b ? twist - b : (twist < -b ? twist + b : 0.0);
}

}  // namespace

double gear_torque(const DriveModel& drive, int i, double twist, double rate) noexcept {
  const double engaged = engaged_twist(drive, i, twist);
  if (engaged == 0.0) return 0.0;
  return drive.gear_stiffness[i] * engaged + drive.gear_damping[i] * rate;
}

double gear_spring_energy(const DriveModel& drive, int i, double twist) noexcept {
  const double engaged = engaged_twist(drive, i, twist);
  return 0.5 * drive.gear_stiffness[i] * engaged * engaged;
}

namespace {

void evaluate_rigid(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                    const Wrench& wrench, const PoseVector& x, const PoseVector& xd, Evaluation& out,
                    ModelTerms* terms) noexcept {
  InverseJacobian computed_J;
  OperationalDynamics computed_dyn;
  const bool known = terms != nullptr && terms->at(x, xd);
  if (!known) {
    robot.jacobian_and_dynamics(x, xd, computed_J, computed_dyn);
    if (terms != nullptr) {
      terms->x = x;
      terms->xd = xd;
      terms->J = computed_J;
      terms->dynamics = computed_dyn;
      terms->valid = true;
    }
  }
  const InverseJacobian& J = known ? terms->J : computed_J;
  const OperationalDynamics& dyn = known ? terms->dynamics : computed_dyn;
  robot.wrench_to_operational(x, wrench, out.tau_ext);

  out.qd.noalias() = J * xd;
  actuator_friction(drive, out.qd, out.friction_force);
  if (source == DriveSource::Brake) {
    brake_force(robot, drive, x, J, out.qd, out.actuator_force);
  } else {
    out.actuator_force = command;
  }

  const PoseVector rhs = J.transpose() * (out.actuator_force + out.friction_force) + out.tau_ext - dyn.bias;
  Eigen::LLT<OperationalMatrix> llt(dyn.mass);
  out.xdd = llt.solve(rhs);

  out.actuator_power = out.actuator_force.dot(out.qd);
  out.friction_power = out.friction_force.dot(out.qd);
  out.wrench_power = out.tau_ext.dot(xd);
}

void evaluate_compliant(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                        const Wrench& wrench, const PoseVector& x, const PoseVector& xd, const ActuatorVector& motor,
                        const ActuatorVector& motor_d, Evaluation& out) noexcept {
  InverseJacobian J;
  InverseJacobian Jd;
  OperationalDynamics dyn;
  ActuatorVector q;
  robot.inverse_kinematics(x, q);
  robot.inverse_jacobian(x, J);
  robot.inverse_jacobian_derivative(x, xd, Jd);
  robot.dynamics(x, xd, dyn);
  robot.wrench_to_operational(x, wrench, out.tau_ext);

  out.qd.noalias() = J * xd;
  const int n = static_cast<int>(out.qd.size());
  out.motor_velocity = out.qd;
  for (int i = 0; i < n; ++i) {
    if (drive.gear_stiffness[i] > 0.0) out.motor_velocity[i] = motor_d[i];
  }
  // Motor bearings and gear meshing: the friction turns with the motor, before the spring.
  actuator_friction(drive, out.motor_velocity, out.friction_force);
  if (source == DriveSource::Brake) {
    brake_force(robot, drive, x, J, out.motor_velocity, out.actuator_force);
  } else {
    out.actuator_force = command;
  }

  out.gear_torque.resize(n);
  out.motor_dd.resize(n);
  out.gear_power = 0.0;
  for (int i = 0; i < n; ++i) {
    if (drive.gear_stiffness[i] > 0.0) {
      const double rate = motor_d[i] - out.qd[i];
      const double tau = gear_torque(drive, i, motor[i] - q[i], rate);
      if (tau != 0.0) out.gear_power -= drive.gear_damping[i] * rate * rate;
      out.gear_torque[i] = tau;
      out.motor_dd[i] = (out.actuator_force[i] + out.friction_force[i] - tau) / drive.rotor_inertia[i];
    } else {
      out.gear_torque[i] = out.actuator_force[i] + out.friction_force[i];
      out.motor_dd[i] = 0.0;
    }
  }

  // The links without the rotors, which now sit behind the springs.
  OperationalMatrix link_mass = dyn.mass;
  link_mass.noalias() -= J.transpose() * drive.rotor_inertia.asDiagonal() * J;
  const ActuatorVector rotor_bias = drive.rotor_inertia.cwiseProduct(Jd * xd);
  const PoseVector rhs = J.transpose() * (out.gear_torque + rotor_bias) + out.tau_ext - dyn.bias;  // −h_l
  Eigen::LLT<OperationalMatrix> llt(link_mass);
  out.xdd = llt.solve(rhs);

  out.actuator_power = out.actuator_force.dot(out.motor_velocity);
  out.friction_power = out.friction_force.dot(out.motor_velocity);
  out.wrench_power = out.tau_ext.dot(xd);
}

}  // namespace

void evaluate_motion(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                     const Wrench& wrench, const PoseVector& x, const PoseVector& xd, const ActuatorVector& motor,
                     const ActuatorVector& motor_d, Evaluation& out, ModelTerms* terms) noexcept {
  if (drive.compliant) {
    evaluate_compliant(robot, drive, source, command, wrench, x, xd, motor, motor_d, out);
  } else {
    evaluate_rigid(robot, drive, source, command, wrench, x, xd, out, terms);
  }
}

namespace {

struct Derivative {
  PoseVector xd;
  PoseVector xdd;
  ActuatorVector motor_d;
  ActuatorVector motor_dd;
  double actuator_power = 0.0;
  double friction_power = 0.0;
  double wrench_power = 0.0;
  double gear_power = 0.0;
};

void derivative(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                const Wrench& wrench, const PoseVector& x, const PoseVector& xd, const ActuatorVector& motor,
                const ActuatorVector& motor_d, Evaluation& scratch, Derivative& d,
                ModelTerms* terms = nullptr) noexcept {
  evaluate_motion(robot, drive, source, command, wrench, x, xd, motor, motor_d, scratch, terms);
  d.xd = xd;
  d.xdd = scratch.xdd;
  d.actuator_power = scratch.actuator_power;
  d.friction_power = scratch.friction_power;
  d.wrench_power = scratch.wrench_power;
  if (drive.compliant) {
    d.motor_d = motor_d;
    d.motor_dd = scratch.motor_dd;
    d.gear_power = scratch.gear_power;
  }
}

}  // namespace

void advance_rk4(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                 const Wrench& wrench, double dt, int substeps, MotionState& s, ModelTerms* terms) noexcept {
  const double h = dt / substeps;
  Evaluation scratch;
  Derivative k1, k2, k3, k4;
  PoseVector x_stage, xd_stage;
  ActuatorVector m_stage, md_stage;  // stay empty on a rigid drive
  const auto stage = [&](double f, const Derivative& k) {
    x_stage = s.x + f * h * k.xd;
    xd_stage = s.xd + f * h * k.xdd;
    if (drive.compliant) {
      m_stage = s.motor + f * h * k.motor_d;
      md_stage = s.motor_d + f * h * k.motor_dd;
    }
  };
  for (int n = 0; n < substeps; ++n) {
    derivative(robot, drive, source, command, wrench, s.x, s.xd, s.motor, s.motor_d, scratch, k1,
               n == 0 ? terms : nullptr);
    stage(0.5, k1);
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, m_stage, md_stage, scratch, k2);
    stage(0.5, k2);
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, m_stage, md_stage, scratch, k3);
    stage(1.0, k3);
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, m_stage, md_stage, scratch, k4);

    const double w = h / 6.0;
    if (drive.compliant) {
      s.motor += w * (k1.motor_d + 2.0 * k2.motor_d + 2.0 * k3.motor_d + k4.motor_d);
      s.motor_d += w * (k1.motor_dd + 2.0 * k2.motor_dd + 2.0 * k3.motor_dd + k4.motor_dd);
      s.gear_work += w * (k1.gear_power + 2.0 * k2.gear_power + 2.0 * k3.gear_power + k4.gear_power);
    }
    s.x += w * (k1.xd + 2.0 * k2.xd + 2.0 * k3.xd + k4.xd);
    s.xd += w * (k1.xdd + 2.0 * k2.xdd + 2.0 * k3.xdd + k4.xdd);
    s.actuator_work +=
        w * (k1.actuator_power + 2.0 * k2.actuator_power + 2.0 * k3.actuator_power + k4.actuator_power);
    s.friction_work +=
        w * (k1.friction_power + 2.0 * k2.friction_power + 2.0 * k3.friction_power + k4.friction_power);
    s.wrench_work += w * (k1.wrench_power + 2.0 * k2.wrench_power + 2.0 * k3.wrench_power + k4.wrench_power);
  }
}

}  // namespace hil::plant
