// SPIDER4 laws (Escorcia-Hernández et al. eq. 11-19, 55-56) against values worked out by hand on
// a robot shaped like SPIDER4 (4 positioning motors for 3 plate coordinates, 2 wrist motors)
// with a constant inverse Jacobian.
#include "hil/controller/spider4_laws.hpp"
#include "linear_test_robot.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hil::controller {
namespace {

using testing::LinearTestRobot;

constexpr double kTs = 4e-4;

Eigen::MatrixXd spider_like_jacobian() {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 5);
  J.block<4, 3>(0, 0) << 1.0, 0.2, -0.5, -1.0, 0.3, -0.5, 0.9, -0.1, 0.6, -0.8, -0.2, 0.4;
  J(4, 3) = 1.0;
  J(5, 4) = 1.0;
  return J;
}

LinearTestRobot make_robot(double limit = 1e9) {
  const Eigen::MatrixXd J = spider_like_jacobian();
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(5, 5) * 30.0;
  Eigen::VectorXd h(5);
  h << 0.0, 300.0, 0.0, 1.0, 2.0;
  return LinearTestRobot("spider4", J, M, h, kTs, limit);
}

Spider4Gains base_gains(Spider4Feedback fb, bool ff, bool adaptive) {
  Spider4Gains g;
  g.feedback = fb;
  g.feedforward = ff;
  g.adaptive = adaptive;
  for (int i = 0; i < 4; ++i) g.positioning[static_cast<size_t>(i)] = true;
  for (ActuatorVector* v : {&g.kp, &g.ki, &g.kd, &g.lambda1, &g.beta, &g.ks_bar, &g.ks_min, &g.lambda2_bar,
                            &g.lambda2_min, &g.wrist_kp, &g.wrist_kd}) {
    v->setZero(6);
  }
  g.wrist_kp.tail(2).setConstant(400.0);
  g.wrist_kd.tail(2).setConstant(8.0);
  g.velocity_filter_cutoff_hz = 0.0;
  return g;
}

Spider4Gains rise_gains(bool adaptive) {
  Spider4Gains g = base_gains(Spider4Feedback::rise, false, adaptive);
  g.lambda1.head(4).setConstant(110.0);
  g.beta.head(4).setConstant(0.5);
  if (adaptive) {
    g.ks_bar.head(4).setConstant(3500.0);
    g.lambda2_bar.head(4).setConstant(3500.0);
    g.ks_min.head(4).setConstant(33.0);
    g.lambda2_min.head(4).setConstant(1.0);
  } else {
    g.ks_min.head(4).setConstant(33.0);
    g.lambda2_min.head(4).setConstant(1.0);
  }
  return g;
}

Reference hold(const ActuatorVector& q_d) {
  Reference r;
  r.q = q_d;
  r.qd = ActuatorVector::Zero(6);
  r.qdd = ActuatorVector::Zero(6);
  r.x = PoseVector::Zero(5);
  r.xd = PoseVector::Zero(5);
  r.xdd = PoseVector::Zero(5);
  return r;
}

Measurement at(const ActuatorVector& q, double t) { return Measurement{t, q}; }

double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

TEST(Spider4Pid, StepMatchesHandValuesAndIsProjected) {
  const auto robot = make_robot();
  Spider4Gains g = base_gains(Spider4Feedback::pid, false, false);
  g.kp.head(4) << 160.0, 170.0, 180.0, 190.0;
  g.ki.head(4).setConstant(80.0);
  g.kd.head(4).setConstant(20.0);
  const Spider4Law law(robot, g, "pid");
  auto state = law.make_state();
  ActuatorVector step(6);
  step << 0.01, -0.02, 0.015, 0.005, 0.03, -0.01;
  const Eigen::MatrixXd R = testing::reference_projector(spider_like_jacobian());
  const ActuatorVector q0 = ActuatorVector::Zero(6);
  for (int k = 0; k < 3; ++k) {
    const Command c = law.step(*state, at(q0, k * kTs), hold(step));
    Eigen::VectorXd fb(6);
    for (int i = 0; i < 4; ++i) fb[i] = g.kp[i] * step[i] + g.ki[i] * kTs * (k + 1) * step[i];
    for (int i = 4; i < 6; ++i) fb[i] = g.wrist_kp[i] * step[i];  // wrist PD at rest
    const Eigen::VectorXd expected = R * fb;                       // eq. 56
    EXPECT_LT((c.force - expected).norm(), 1e-10 * expected.norm()) << k;
  }
}

TEST(Spider4Rise, StepGrowsTheRiseIntegralLinearly) {
  const auto robot = make_robot();
  const Spider4Law law(robot, rise_gains(false), "rise");
  auto state = law.make_state();
  ActuatorVector step = ActuatorVector::Zero(6);
  step.head(4) << 1e-3, -2e-3, 5e-4, 0.0;
  const Eigen::MatrixXd R = testing::reference_projector(spider_like_jacobian());
  const int K = 25;
  Command c;
  for (int k = 0; k <= K; ++k) c = law.step(*state, at(ActuatorVector::Zero(6), k * kTs), hold(step));
  // e2 = Λ1 e1 constant, so (K_s+1)(e2 − e2(0)) = 0 and ν(K) = (K+1) T_s [(K_s+1) Λ2 e2 + β sgn e2].
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(6);
  for (int i = 0; i < 4; ++i) {
    const double e2 = 110.0 * step[i];
    nu[i] = (K + 1) * kTs * ((33.0 + 1.0) * 1.0 * e2 + 0.5 * sgn(e2));
  }
  const auto& s = static_cast<const Spider4Law::State&>(*state);
  EXPECT_LT((s.integral.head(4) - nu.head(4)).norm(), 1e-12);
  EXPECT_LT((c.force - R * nu).norm(), 1e-10 * nu.norm());
}

TEST(Spider4Rise, RampMatchesClosedForm) {
  const auto robot = make_robot();
  const Spider4Law law(robot, rise_gains(false), "rise");
  auto state = law.make_state();
  ActuatorVector slope = ActuatorVector::Zero(6);
  slope.head(4) << 0.1, -0.05, 0.02, 0.08;  // rad/s
  const int K = 30;
  for (int k = 0; k <= K; ++k) {
    Reference r = hold(slope * (k * kTs));
    r.qd = slope;
    (void)law.step(*state, at(ActuatorVector::Zero(6), k * kTs), r);
  }
  // e1(k) = c k T_s, ė1 = c, e2(k) = c (1 + Λ1 k T_s), e2(0) = c:
  //   Γ_fb = (K_s+1) Λ1 c K T_s + T_s [(K_s+1) Λ2 c ((K+1) + Λ1 T_s K(K+1)/2) + β (K+1)].
  const auto& s = static_cast<const Spider4Law::State&>(*state);
  for (int i = 0; i < 4; ++i) {
    const double c = slope[i];
    const double nu = kTs * (34.0 * 1.0 * c * ((K + 1) + 110.0 * kTs * K * (K + 1) / 2.0) + 0.5 * (K + 1) * sgn(c));
    EXPECT_NEAR(s.integral[i], nu, 1e-12) << i;
    EXPECT_NEAR(s.e2[i], c * (1.0 + 110.0 * K * kTs), 1e-12) << i;
    // eq. 13 with ė2 = Λ1 c: r = Λ1 c + Λ2 e2.
    EXPECT_NEAR(s.r[i], 110.0 * c + 1.0 * s.e2[i], 1e-9) << i;
  }
}

TEST(Spider4Rise, AdaptiveGainsFollowEquation19) {
  const auto robot = make_robot();
  const Spider4Law law(robot, rise_gains(true), "rise_ff_ag");
  auto state = law.make_state();
  ActuatorVector step = ActuatorVector::Zero(6);
  step.head(4) << 2e-5, -1e-5, 0.0, 4e-5;
  const auto& s = static_cast<const Spider4Law::State&>(*state);
  double nu_expected[4] = {0, 0, 0, 0};
  const int K = 25000;  // 10 s: η settles on tanh(e2) with a 1 s time constant
  for (int k = 0; k < K; ++k) {
    (void)law.step(*state, at(ActuatorVector::Zero(6), k * kTs), hold(step));
    for (int i = 0; i < 4; ++i) {
      const double e2 = 110.0 * step[i];
      // η(k) = tanh(e2) (1 − (1 − T_s)^{k+1}) solves η(k) = η(k−1) + T_s (tanh e2 − η(k−1)), η(−1) = 0.
      const double eta = std::tanh(e2) * (1.0 - std::pow(1.0 - kTs, k + 1));
      const double ks = 3500.0 * std::abs(eta) + 33.0;     // eq. 17
      const double lambda2 = 3500.0 * std::abs(eta) + 1.0;  // eq. 18
      nu_expected[i] += kTs * ((ks + 1.0) * lambda2 * e2 + 0.5 * sgn(e2));
      if (k == 100 || k == K - 1) {
        ASSERT_NEAR(s.eta[i], eta, 1e-12) << i << " at " << k;
        ASSERT_NEAR(s.ks[i], ks, 1e-8);
        ASSERT_NEAR(s.lambda2[i], lambda2, 1e-8);
      }
    }
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.eta[i], std::tanh(110.0 * step[i]), 1e-4 * std::abs(std::tanh(110.0 * step[i])) + 1e-15);
    EXPECT_NEAR(s.integral[i], nu_expected[i], 1e-9 * (std::abs(nu_expected[i]) + 1.0));
  }
  // The gains never fall below K_2 and K_3 (paper, Fig. 12-13).
  EXPECT_GE(s.ks.head(4).minCoeff(), 33.0);
  EXPECT_GE(s.lambda2.head(4).minCoeff(), 1.0);
}

TEST(Spider4Rise, AntagonisticErrorProducesNoTorque) {
  const auto robot = make_robot();
  const Eigen::MatrixXd J = spider_like_jacobian();
  const Eigen::VectorXd n = testing::antagonistic_direction(J);
  ASSERT_LT(n.tail(2).norm(), 1e-12);  // the internal-force pattern lives in the delta motors
  const Spider4Law law(robot, rise_gains(false), "rise");
  auto state = law.make_state();
  // A linear law with uniform gains maps an antagonistic error to an antagonistic torque; β sgn
  // does not, so switch it off to isolate eq. 56.
  Spider4Gains g = rise_gains(false);
  g.beta.setZero();
  const Spider4Law linear(robot, g, "rise");
  auto ls = linear.make_state();
  Command c;
  for (int k = 0; k < 2000; ++k) c = linear.step(*ls, at(ActuatorVector::Zero(6), k * kTs), hold(1e-3 * n));
  EXPECT_LT(c.force.norm(), 1e-9);
  // With β the unprojected integral is not antagonistic, yet R_H leaves no internal force.
  for (int k = 0; k < 2000; ++k) c = law.step(*state, at(ActuatorVector::Zero(6), k * kTs), hold(1e-3 * n));
  EXPECT_LT(std::abs(n.dot(c.force)), 1e-9 * (c.force.norm() + 1.0));
}

TEST(Spider4Laws, FeedforwardIsTheNominalInverseDynamics) {
  const auto robot = make_robot();
  Spider4Gains g = rise_gains(false);
  g.feedforward = true;
  const Spider4Law law(robot, g, "rise_ff");
  auto state = law.make_state();
  Reference r = hold(ActuatorVector::Zero(6));
  r.xdd << 0.2, -0.1, 0.3, 1.0, -2.0;
  const Command c = law.step(*state, at(ActuatorVector::Zero(6), 0.0), r);
  const Eigen::MatrixXd J = spider_like_jacobian();
  Eigen::VectorXd h(5);
  h << 0.0, 300.0, 0.0, 1.0, 2.0;
  const Eigen::VectorXd wrench = 30.0 * Eigen::VectorXd(r.xdd) + h;
  // At zero error the whole output is eq. 15 (projected: the least-norm distribution).
  EXPECT_LT((J.transpose() * c.force - wrench).norm(), 1e-9 * wrench.norm());
  const Eigen::VectorXd least_norm = J.transpose().completeOrthogonalDecomposition().pseudoInverse() * wrench;
  EXPECT_LT((c.force - least_norm).norm(), 1e-9 * least_norm.norm());
}

TEST(Spider4Laws, WristIsAPdOutsideTheStudy) {
  const auto robot = make_robot();
  const Spider4Law law(robot, rise_gains(false), "rise");
  auto state = law.make_state();
  ActuatorVector step = ActuatorVector::Zero(6);
  step.tail(2) << 0.01, -0.02;
  (void)law.step(*state, at(ActuatorVector::Zero(6), 0.0), hold(step));
  ActuatorVector moved = ActuatorVector::Zero(6);
  moved.tail(2) << 1e-4, 2e-4;
  const Command c = law.step(*state, at(moved, kTs), hold(step));
  for (int i = 4; i < 6; ++i) {
    EXPECT_NEAR(c.force[i], 400.0 * (step[i] - moved[i]) - 8.0 * moved[i] / kTs, 1e-9) << i;
  }
}

}  // namespace
}  // namespace hil::controller
