#pragma once
// Forward kinematics of a parallel robot from its actuator readings, as a machine's own software
// has it: both papers compute their tracking errors from the encoders through the nominal
// kinematics (ARROW eq. 55-58, SPIDER4 eq. 57-60), since the true pose is not measurable there.
//
// Neither robot has a closed-form FKM: the pose is the least-squares solution of IKM(x) = q,
// by Gauss-Newton on the inverse Jacobian (q̇ = J ẋ),  x ← x + (JᵀJ)⁻¹ Jᵀ (q − IKM(x)).
// With more actuators than coordinates (ARROW 8 for 5, SPIDER4 6 for 5), quantized or noisy
// readings are not exactly consistent: the least-squares pose is the one that explains them best.
// A good start (the previous estimate, or the desired pose) makes it converge in 1-3 iterations.

#include "hil/robots/robot.hpp"

namespace hil::robots {

struct ForwardKinematicsResult {
  int iterations = 0;
  double residual = 0.0;  // |q − IKM(x)| at the solution (actuator units: m, rad)
  bool converged = false;
};

struct ForwardKinematicsOptions {
  double step_tolerance = 1e-13;  // stop once the pose moves less than this (m, rad)
  int max_iterations = 20;
};

// x: in, the starting pose; out, the solution (left at the last iterate when not converged).
ForwardKinematicsResult forward_kinematics(const Robot& robot, const ActuatorVector& q, PoseVector& x,
                                           const ForwardKinematicsOptions& options = {});

}  // namespace hil::robots
