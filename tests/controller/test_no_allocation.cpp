// step() and track() of every law perform no heap allocation, counted at malloc
// (tests/support/malloc_limiter.hpp), where Eigen's allocations are seen too.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/law.hpp"
#include "hil/controller/spider4_laws.hpp"
#include "linear_test_robot.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

namespace hil::controller {
namespace {

using testing::LinearTestRobot;

// Runs many owned steps and standby samples and returns the allocations they made.
long allocations_during(const ControlLaw& law, const Eigen::MatrixXd& J, int samples) {
  auto state = law.make_state();
  const int m = static_cast<int>(J.cols());
  Reference r;
  r.x = PoseVector::Zero(m);
  r.xd = PoseVector::Zero(m);
  r.xdd = PoseVector::Zero(m);
  Measurement meas;
  ActuatorVector applied = ActuatorVector::Zero(J.rows());
  const hil::test::MallocLimiter limiter;
  for (int k = 0; k < samples; ++k) {
    const double t = k * law.sample_period();
    for (int j = 0; j < m; ++j) {
      r.x[j] = 0.01 * std::sin(3.0 * t + j);
      r.xd[j] = 0.03 * std::cos(3.0 * t + j);
      r.xdd[j] = -0.09 * std::sin(3.0 * t + j);
    }
    r.q.noalias() = J * r.x;
    r.qd.noalias() = J * r.xd;
    r.qdd.noalias() = J * r.xdd;
    meas.time_s = t;
    meas.q = r.q;
    meas.q.array() += 1e-4 * std::cos(5.0 * t);
    if (k % 2 == 0) {
      applied = law.step(*state, meas, r).force;
    } else {
      law.track(*state, meas, r, applied);
    }
  }
  law.reset(*state);
  return limiter.count();
}

// The limiter sees operator new and an Eigen heap temporary (Eigen calls malloc, not new).
TEST(NoAllocation, CounterSeesAllocations) {
  long after_new = 0, after_eigen = 0;
  Eigen::VectorXd temporary;
  {
    const hil::test::MallocLimiter limiter;
    double* volatile p = new double[16];  // volatile: the pair cannot be elided
    delete[] p;
    after_new = limiter.count();
    temporary = Eigen::VectorXd::Ones(32) * 2.0;
    after_eigen = limiter.count();
  }
  EXPECT_EQ(after_new, 1);
  EXPECT_EQ(after_eigen, 2);
  EXPECT_EQ(temporary.sum(), 64.0);
}

TEST(NoAllocation, ArrowLaws) {
  Eigen::MatrixXd J(8, 5);
  J.setRandom();
  const LinearTestRobot robot("arrow", J, Eigen::MatrixXd::Identity(5, 5) * 10.0, Eigen::VectorXd::Ones(5), 2e-4, 2500.0);
  ArrowPidGains g;
  g.kp = ActuatorVector::Constant(8, 1e5);
  g.ki = ActuatorVector::Constant(8, 1e5);
  g.kd = ActuatorVector::Constant(8, 100.0);
  g.k_awp = ActuatorVector::Constant(8, 1e-3);
  g.velocity_filter_cutoff_hz = 500.0;
  for (bool ff : {false, true}) {
    g.feedforward = ff;
    const ArrowPidLaw law(robot, g);
    EXPECT_EQ(allocations_during(law, J, 20000), 0) << law.name();
  }
}

TEST(NoAllocation, Spider4Laws) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 5);
  J.block<4, 3>(0, 0).setRandom();
  J(4, 3) = J(5, 4) = 1.0;
  const LinearTestRobot robot("spider4", J, Eigen::MatrixXd::Identity(5, 5) * 30.0, Eigen::VectorXd::Ones(5), 4e-4, 3100.0);
  for (const char* name : {"pid", "pid_ff", "rise", "rise_ff", "rise_ff_ag"}) {
    Spider4Gains g;
    const std::string law_name = name;
    g.feedback = law_name.starts_with("rise") ? Spider4Feedback::rise : Spider4Feedback::pid;
    g.feedforward = law_name.find("ff") != std::string::npos;
    g.adaptive = law_name == "rise_ff_ag";
    for (int i = 0; i < 4; ++i) g.positioning[static_cast<size_t>(i)] = true;
    for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.lambda1, &g.beta, &g.ks_bar, &g.ks_min, &g.lambda2_bar,
                              &g.lambda2_min, &g.wrist_kp, &g.wrist_kd}) {
      v->setConstant(6, 1.0);
    }
    const Spider4Law law(robot, g, law_name);
    EXPECT_EQ(allocations_during(law, J, 20000), 0) << name;
  }
}

// The same on the real models with the shipped gains: the models' kinematics and dynamics,
// which the feedforward and the projections call every sample, must not allocate either.
TEST(NoAllocation, RealModelsAndShippedGains) {
  for (const char* robot_name : {"arrow", "spider4"}) {
    const auto robot = robots::make_robot(robot_name);
    for (const std::string& name : law_names(robot_name)) {
      const auto law = make_law(robot_name, name, "", *robot);
      auto state = law->make_state();
      Reference r;
      r.x = robot->info().home;
      r.xd = PoseVector::Zero(r.x.size());
      r.xdd = PoseVector::Zero(r.x.size());
      r.xd[0] = 0.02;
      r.xdd[1] = 0.1;
      robots::actuator_motion(*robot, r.x, r.xd, r.xdd, r.q, r.qd, r.qdd);
      Measurement m{0.0, r.q};
      ActuatorVector applied = ActuatorVector::Zero(r.q.size());
      long allocations = 0;
      {
        const hil::test::MallocLimiter limiter;
        for (int k = 0; k < 5000; ++k) {
          m.time_s = k * law->sample_period();
          m.q[0] = r.q[0] + 1e-6 * (k % 5);
          if (k % 2 == 0) {
            applied = law->step(*state, m, r).force;
          } else {
            law->track(*state, m, r, applied);
          }
        }
        allocations = limiter.count();
      }
      EXPECT_EQ(allocations, 0) << robot_name << " " << name;
    }
  }
}

}  // namespace
}  // namespace hil::controller
