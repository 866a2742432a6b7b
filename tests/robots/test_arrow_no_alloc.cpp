// The ARROW evaluations a plant or controller step calls make no heap allocation, counted at
// malloc (tests/support/malloc_limiter.hpp), where Eigen's allocations are seen too.

#include "hil/robots/arrow.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>

namespace hil::robots {
namespace {

TEST(ArrowNoAlloc, CountingSeesAnAllocation) {
  // The counter itself must work, or the test below proves nothing.
  long allocations = 0;
  Eigen::MatrixXd m;
  {
    const test::MallocLimiter limiter;
    m = Eigen::MatrixXd::Ones(20, 20);
    allocations = limiter.count();
  }
  EXPECT_GT(allocations, 0);
  EXPECT_EQ(m.sum(), 400.0);
}

TEST(ArrowNoAlloc, KinematicsDynamicsAndForceDistributionDoNotAllocate) {
  const auto robot_ptr = make_robot("arrow");
  const auto& robot = dynamic_cast<const ArrowRobot&>(*robot_ptr);
  PoseVector x = robot.info().home;
  PoseVector xd(kArrowDof), xdd(kArrowDof), tau(kArrowDof), back(kArrowDof);
  ActuatorVector q, qd, qdd, force;
  InverseJacobian J, Jd;
  OperationalDynamics dyn;
  ArrowParallelModuleDynamics pm;
  ArrowJmPinv star;
  Wrench w;
  w << 10, 20, 30, 1, 2, 3;
  double sink = 0.0;
  long allocations = 0;
  {
    const test::MallocLimiter limiter;
    for (int k = 0; k < 1000; ++k) {
      const double t = 2e-4 * k;
      x[0] = 0.2 * std::sin(t);
      x[3] = 0.3 * std::sin(2 * t);
      xd << 0.1, 0.2, -0.1, 0.5, 0.3;
      xdd << 1, -2, 3, 4, 5;
      robot.inverse_kinematics(x, q);
      robot.inverse_jacobian(x, J);
      robot.inverse_jacobian_derivative(x, xd, Jd);
      robot.dynamics(x, xd, dyn);
      robot.wrench_to_operational(x, w, tau);
      forward_dynamics(robot, x, xd, q, tau, back);
      inverse_dynamics(robot, x, xd, xdd, tau, force);
      actuator_motion(robot, x, xd, xdd, q, qd, qdd);
      robot.parallel_module_dynamics(x, xd, pm);
      robot.parallel_module_jacobian_pinv(x, star);
      sink += robot.kinetic_energy(x, xd) + robot.potential_energy(x) + robot.tool_position(x).sum() +
              robot.turntable_torques(1.0)[0] + robot.singularity_margins(x).min() + force.sum() + back.sum();
    }
    allocations = limiter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace hil::robots
