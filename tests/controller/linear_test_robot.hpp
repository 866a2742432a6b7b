#pragma once
// A redundantly actuated robot with a constant inverse Jacobian, for unit tests whose expected
// values are worked out by hand: q = J x, M constant, h constant (a "gravity" load). It is a
// legitimate Robot (the laws cannot tell it from ARROW or SPIDER4) whose every quantity is
// known in closed form.

#include "hil/robots/robot.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>

#include <string>
#include <utility>

namespace hil::controller::testing {

class LinearTestRobot final : public robots::Robot {
 public:
  LinearTestRobot(std::string name, const Eigen::MatrixXd& J, const Eigen::MatrixXd& mass, const Eigen::VectorXd& bias,
                  double period_s, double force_limit)
      : J_(J), mass_(mass), bias_(bias) {
    info_.name = std::move(name);
    info_.actuators = static_cast<int>(J.rows());
    info_.dof = static_cast<int>(J.cols());
    info_.period_s = period_s;
    for (int i = 0; i < info_.dof; ++i) {
      info_.pose_names.push_back("x" + std::to_string(i));
      info_.pose_is_angle.push_back(false);
      info_.workspace.push_back({-10.0, 10.0});
    }
    for (int i = 0; i < info_.actuators; ++i) {
      info_.actuator_names.push_back("q" + std::to_string(i + 1));
      info_.actuator_is_angle.push_back(false);
    }
    info_.force_limit = robots::ActuatorVector::Constant(info_.actuators, force_limit);
    info_.home = robots::PoseVector::Zero(info_.dof);
  }

  [[nodiscard]] const robots::RobotInfo& info() const override { return info_; }
  void inverse_kinematics(const robots::PoseVector& x, robots::ActuatorVector& q) const override { q = J_ * x; }
  void inverse_jacobian(const robots::PoseVector&, robots::InverseJacobian& J) const override { J = J_; }
  void inverse_jacobian_derivative(const robots::PoseVector&, const robots::PoseVector&,
                                   robots::InverseJacobian& Jd) const override {
    Jd.setZero(J_.rows(), J_.cols());
  }
  void dynamics(const robots::PoseVector&, const robots::PoseVector&, robots::OperationalDynamics& out) const override {
    out.mass = mass_;
    out.bias = bias_;
  }
  void wrench_to_operational(const robots::PoseVector&, const robots::Wrench&, robots::PoseVector& tau) const override {
    tau.setZero(info_.dof);
  }
  [[nodiscard]] Eigen::Vector3d tool_position(const robots::PoseVector& x) const override {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int i = 0; i < std::min(3, info_.dof); ++i) p[i] = x[i];
    return p;
  }
  void pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d&, robots::PoseVector& x) const override {
    x.setZero(info_.dof);
    for (int i = 0; i < std::min(3, info_.dof); ++i) x[i] = p[i];
  }
  [[nodiscard]] double kinetic_energy(const robots::PoseVector&, const robots::PoseVector& xd) const override {
    return 0.5 * xd.dot(mass_ * xd);
  }
  [[nodiscard]] double potential_energy(const robots::PoseVector& x) const override { return bias_.dot(x); }

 private:
  robots::InverseJacobian J_;
  robots::OperationalMatrix mass_;
  robots::PoseVector bias_;
  robots::RobotInfo info_;
};

// Null-space direction of Jᵀ for a J with one redundant actuator (unit norm).
inline Eigen::VectorXd antagonistic_direction(const Eigen::MatrixXd& J) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J.transpose(), Eigen::ComputeFullV);
  return svd.matrixV().col(J.rows() - 1);
}

// Projector onto range(J) computed independently of the library (SVD pseudo-inverse).
inline Eigen::MatrixXd reference_projector(const Eigen::MatrixXd& J) {
  return J * J.completeOrthogonalDecomposition().pseudoInverse();
}

}  // namespace hil::controller::testing
