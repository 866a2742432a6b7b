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

void evaluate_motion(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                     const Wrench& wrench, const PoseVector& x, const PoseVector& xd, Evaluation& out) noexcept {
  InverseJacobian J;
  OperationalDynamics dyn;
  robot.inverse_jacobian(x, J);
  robot.dynamics(x, xd, dyn);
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

namespace {

struct Derivative {
  PoseVector xd;
  PoseVector xdd;
  double actuator_power = 0.0;
  double friction_power = 0.0;
  double wrench_power = 0.0;
};

void derivative(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                const Wrench& wrench, const PoseVector& x, const PoseVector& xd, Evaluation& scratch,
                Derivative& d) noexcept {
  evaluate_motion(robot, drive, source, command, wrench, x, xd, scratch);
  d.xd = xd;
  d.xdd = scratch.xdd;
  d.actuator_power = scratch.actuator_power;
  d.friction_power = scratch.friction_power;
  d.wrench_power = scratch.wrench_power;
}

}  // namespace

void advance_rk4(const Robot& robot, const DriveModel& drive, DriveSource source, const ActuatorVector& command,
                 const Wrench& wrench, double dt, int substeps, MotionState& s) noexcept {
  const double h = dt / substeps;
  Evaluation scratch;
  Derivative k1, k2, k3, k4;
  PoseVector x_stage, xd_stage;
  for (int n = 0; n < substeps; ++n) {
    derivative(robot, drive, source, command, wrench, s.x, s.xd, scratch, k1);
    x_stage = s.x + 0.5 * h * k1.xd;
    xd_stage = s.xd + 0.5 * h * k1.xdd;
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, scratch, k2);
    x_stage = s.x + 0.5 * h * k2.xd;
    xd_stage = s.xd + 0.5 * h * k2.xdd;
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, scratch, k3);
    x_stage = s.x + h * k3.xd;
    xd_stage = s.xd + h * k3.xdd;
    derivative(robot, drive, source, command, wrench, x_stage, xd_stage, scratch, k4);

    const double w = h / 6.0;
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
