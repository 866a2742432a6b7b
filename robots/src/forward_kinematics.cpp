#include "hil/robots/forward_kinematics.hpp"

#include <Eigen/Cholesky>

namespace hil::robots {

ForwardKinematicsResult forward_kinematics(const Robot& robot, const ActuatorVector& q, PoseVector& x,
                                           const ForwardKinematicsOptions& options) {
  ForwardKinematicsResult r;
  ActuatorVector q_of_x(q.size());
  InverseJacobian J;
  for (r.iterations = 0; r.iterations < options.max_iterations; ++r.iterations) {
    robot.inverse_kinematics(x, q_of_x);
    const ActuatorVector residual = q - q_of_x;
    robot.inverse_jacobian(x, J);
    // The normal equations: J has full column rank away from singularities (both robots'
    // workspaces are chosen that way), and JᵀJ is at most 6×6.
    const OperationalMatrix normal = J.transpose() * J;
    const PoseVector step = normal.ldlt().solve(J.transpose() * residual);
    if (!step.allFinite()) break;
    x += step;
    if (step.cwiseAbs().maxCoeff() < options.step_tolerance) {
      r.converged = true;
      ++r.iterations;
      break;
    }
  }
  robot.inverse_kinematics(x, q_of_x);
  r.residual = (q - q_of_x).norm();
  return r;
}

}  // namespace hil::robots
