// Forward kinematics from actuator readings: checked against the inverse kinematics it inverts,
// and, for readings no pose explains exactly, against the least-squares optimality condition.

#include "hil/robots/forward_kinematics.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace hil::robots {
namespace {

class ForwardKinematics : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { robot_ = make_robot(GetParam()); }

  // Poses spread over the workspace: the home pose moved by ±60 % of the distance to each bound,
  // coordinate by coordinate and all together.
  [[nodiscard]] std::vector<PoseVector> poses() const {
    const RobotInfo& info = robot_->info();
    std::vector<PoseVector> out{info.home};
    for (const double f : {-0.6, -0.3, 0.3, 0.6}) {
      PoseVector all = info.home;
      for (int i = 0; i < info.dof; ++i) {
        const double bound = f < 0 ? info.workspace[i].min : info.workspace[i].max;
        PoseVector one = info.home;
        one[i] += std::abs(f) * (bound - info.home[i]);
        all[i] += std::abs(f) * (bound - info.home[i]);
        out.push_back(one);
      }
      out.push_back(all);
    }
    return out;
  }

  std::unique_ptr<Robot> robot_;
};

TEST_P(ForwardKinematics, RecoversThePoseWhoseActuatorPositionsItIsGiven) {
  const RobotInfo& info = robot_->info();
  for (const PoseVector& truth : poses()) {
    ASSERT_EQ(robot_->workspace_violation(truth), "");
    ActuatorVector q(info.actuators);
    robot_->inverse_kinematics(truth, q);
    // From the home pose (the farthest start here) and from one period's worth of motion away.
    for (const bool from_home : {true, false}) {
      PoseVector x = from_home ? info.home : PoseVector(truth + PoseVector::Constant(info.dof, 1e-4));
      const ForwardKinematicsResult r = forward_kinematics(*robot_, q, x);
      EXPECT_TRUE(r.converged) << GetParam() << " from " << (from_home ? "home" : "nearby") << ", pose "
                               << truth.transpose();
      EXPECT_LT((x - truth).cwiseAbs().maxCoeff(), 1e-12) << truth.transpose();
      EXPECT_LT(r.residual, 1e-12);
      if (!from_home) {
        EXPECT_LE(r.iterations, 4) << "a nearby start must converge in a few iterations";
      }
    }
  }
}

// Readings that no pose explains (each actuator off by up to 10 µm or µrad, as quantization and
// noise leave them): the solution minimizes |q − IKM(x)|, so the residual is orthogonal to the
// columns of the inverse Jacobian there (Jᵀ r = 0), and no small move of x lowers it.
TEST_P(ForwardKinematics, InconsistentReadingsGiveTheLeastSquaresPose) {
  const RobotInfo& info = robot_->info();
  for (const PoseVector& truth : poses()) {
    ActuatorVector q(info.actuators);
    robot_->inverse_kinematics(truth, q);
    for (int i = 0; i < info.actuators; ++i) q[i] += 1e-5 * ((i % 3) - 1.0) * (i % 2 ? 1.0 : -0.7);
    PoseVector x = truth;
    const ForwardKinematicsResult r = forward_kinematics(*robot_, q, x);
    ASSERT_TRUE(r.converged) << truth.transpose();
    ActuatorVector q_of_x(info.actuators);
    robot_->inverse_kinematics(x, q_of_x);
    InverseJacobian J;
    robot_->inverse_jacobian(x, J);
    const ActuatorVector residual = q - q_of_x;
    EXPECT_GT(residual.norm(), 1e-7) << "the perturbation must leave readings no pose explains";
    const PoseVector gradient = J.transpose() * residual;
    EXPECT_LT(gradient.norm(), 1e-12 * J.norm()) << truth.transpose();
    for (int i = 0; i < info.dof; ++i) {
      for (const double h : {-1e-6, 1e-6}) {
        PoseVector moved = x;
        moved[i] += h;
        robot_->inverse_kinematics(moved, q_of_x);
        EXPECT_GE((q - q_of_x).squaredNorm(), residual.squaredNorm() * (1 - 1e-9)) << "coordinate " << i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ForwardKinematics, ::testing::Values("arrow", "spider4"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace hil::robots
