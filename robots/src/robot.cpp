#include "hil/robots/robot.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include <cmath>
#include <sstream>

namespace hil::robots {

std::string Robot::workspace_violation(const PoseVector& x) const {
  const RobotInfo& ri = info();
  if (x.size() != ri.dof) {
    std::ostringstream os;
    os << ri.name << ": pose has " << x.size() << " coordinates, expected " << ri.dof;
    return os.str();
  }
  for (int i = 0; i < ri.dof; ++i) {
    if (!std::isfinite(x[i]) || !ri.workspace[i].contains(x[i])) {
      std::ostringstream os;
      os << ri.name << ": " << ri.pose_names[i] << " = " << x[i] << " is outside the workspace ["
         << ri.workspace[i].min << ", " << ri.workspace[i].max << "]";
      return os.str();
    }
  }
  return {};
}

void Robot::rotor_inertia(ActuatorVector& rotor) const { rotor = ActuatorVector::Zero(info().actuators); }

void Robot::jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                                  OperationalDynamics& out) const {
  inverse_jacobian(x, J);
  dynamics(x, xd, out);
}

void forward_dynamics(const Robot& robot, const PoseVector& x, const PoseVector& xd, const ActuatorVector& force,
                      const PoseVector& tau_ext, PoseVector& xdd) {
  OperationalDynamics dyn;
  InverseJacobian J;
  robot.dynamics(x, xd, dyn);
  robot.inverse_jacobian(x, J);
  const PoseVector rhs = J.transpose() * force + tau_ext - dyn.bias;
  xdd = dyn.mass.llt().solve(rhs);
}

void inverse_dynamics(const Robot& robot, const PoseVector& x, const PoseVector& xd, const PoseVector& xdd,
                      const PoseVector& tau_ext, ActuatorVector& force) {
  OperationalDynamics dyn;
  InverseJacobian J;
  robot.dynamics(x, xd, dyn);
  robot.inverse_jacobian(x, J);
  const PoseVector wrench = dyn.mass * xdd + dyn.bias - tau_ext;
  // Minimum-norm solution of Jᵀ Γ = wrench: Γ = J (Jᵀ J)⁻¹ wrench (J has full column rank
  // inside the singularity-free workspace).
  const OperationalMatrix JtJ = J.transpose() * J;
  force = J * JtJ.ldlt().solve(wrench);
}

void actuator_motion(const Robot& robot, const PoseVector& x, const PoseVector& xd, const PoseVector& xdd,
                     ActuatorVector& q, ActuatorVector& qd, ActuatorVector& qdd) {
  InverseJacobian J;
  InverseJacobian Jd;
  robot.inverse_kinematics(x, q);
  robot.inverse_jacobian(x, J);
  robot.inverse_jacobian_derivative(x, xd, Jd);
  qd = J * xd;
  qdd = J * xdd + Jd * xd;
}

}  // namespace hil::robots
