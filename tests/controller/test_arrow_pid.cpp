// ARROW laws (Saied et al. eq. 35-46) against values worked out by hand on a robot with a
// constant inverse Jacobian.
#include "hil/controller/arrow_pid.hpp"
#include "linear_test_robot.hpp"

#include <gtest/gtest.h>

namespace hil::controller {
namespace {

using testing::LinearTestRobot;

constexpr double kTs = 2e-4;

// Three actuators for two operational coordinates: the third moves with x0 + x1.
Eigen::MatrixXd redundant_jacobian() {
  Eigen::MatrixXd J(3, 2);
  J << 1.0, 0.0, 0.0, 1.0, 1.0, 1.0;
  return J;
}

LinearTestRobot make_robot(const Eigen::MatrixXd& J, double limit = 1e9) {
  const int m = static_cast<int>(J.cols());
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(m, m) * 4.0;
  M(0, 1) = M(1, 0) = 0.5;
  Eigen::VectorXd h = Eigen::VectorXd::LinSpaced(m, 3.0, 7.0);
  return LinearTestRobot("arrow", J, M, h, kTs, limit);
}

ArrowPidGains uniform_gains(int n, double kp, double ki, double kd, double k_awp, bool ff) {
  ArrowPidGains g;
  g.feedforward = ff;
  g.kp = ActuatorVector::Constant(n, kp);
  g.ki = ActuatorVector::Constant(n, ki);
  g.kd = ActuatorVector::Constant(n, kd);
  g.k_awp = ActuatorVector::Constant(n, k_awp);
  g.velocity_filter_cutoff_hz = 0.0;  // eq. 35's plain backward difference
  return g;
}

Reference hold(const ActuatorVector& q_d, int dof) {
  Reference r;
  r.q = q_d;
  r.qd = ActuatorVector::Zero(q_d.size());
  r.qdd = ActuatorVector::Zero(q_d.size());
  r.x = PoseVector::Zero(dof);
  r.xd = PoseVector::Zero(dof);
  r.xdd = PoseVector::Zero(dof);
  return r;
}

Measurement at(const ActuatorVector& q, double t) { return Measurement{t, q}; }

TEST(ArrowPid, StepInRangeMatchesEquation35) {
  const Eigen::MatrixXd J = redundant_jacobian();
  const auto robot = make_robot(J);
  const double kp = 5000.0, ki = 20000.0, kd = 80.0;
  const ArrowPidLaw law(robot, uniform_gains(3, kp, ki, kd, 0.0, false));
  auto state = law.make_state();
  // An error the mechanism can actually have: q̃ = J x̃ is left unchanged by R_m.
  const ActuatorVector step = J * Eigen::Vector2d(1e-3, 2e-3);
  const ActuatorVector q0 = ActuatorVector::Zero(3);
  // k = 0 and 1 at rest: Γ = K_P q̃ + K_I T_s (k+1) q̃ (derivative zero, eq. 35).
  for (int k = 0; k < 2; ++k) {
    const Command c = law.step(*state, at(q0, k * kTs), hold(step, 2));
    const ActuatorVector expected = kp * step + ki * kTs * (k + 1) * step;
    EXPECT_LT((c.force - expected).norm(), 1e-9 * expected.norm()) << "k = " << k;
  }
  // k = 2: the machine moved by Δq (in range): derivative −K_D Δq / T_s joins.
  const ActuatorVector dq = J * Eigen::Vector2d(1e-5, -3e-5);
  const Command c = law.step(*state, at(q0 + dq, 2 * kTs), hold(step, 2));
  const ActuatorVector e = step - dq;
  const ActuatorVector expected = kp * e + ki * kTs * (2.0 * step + e) - kd * dq / kTs;
  EXPECT_LT((c.force - expected).norm(), 1e-9 * expected.norm());
}

TEST(ArrowPid, RampMatchesClosedForm) {
  const Eigen::MatrixXd J = redundant_jacobian();
  const auto robot = make_robot(J);
  const double kp = 3000.0, ki = 10000.0, kd = 50.0;
  const ArrowPidLaw law(robot, uniform_gains(3, kp, ki, kd, 0.0, false));
  auto state = law.make_state();
  const ActuatorVector c = J * Eigen::Vector2d(0.02, -0.01);  // desired actuator velocity
  const ActuatorVector q0 = ActuatorVector::Zero(3);
  Command out;
  const int K = 40;
  for (int k = 0; k <= K; ++k) {
    Reference r = hold(c * (k * kTs), 2);
    r.qd = c;
    out = law.step(*state, at(q0, k * kTs), r);
  }
  // q̃(k) = c k T_s, q̃̇ = c, Γ_I(k) = K_I T_s Σ_{j≤k} c j T_s = K_I c T_s² k(k+1)/2.
  const ActuatorVector expected = kp * c * (K * kTs) + ki * c * kTs * kTs * K * (K + 1) / 2.0 + kd * c;
  EXPECT_LT((out.force - expected).norm(), 1e-9 * expected.norm());
}

TEST(ArrowPid, IntegralDoesNotGrowInTheNullSpace) {
  const Eigen::MatrixXd J = redundant_jacobian();
  const auto robot = make_robot(J);
  // Non-uniform gains so that R_m K ≠ K R_m: the regularisation must still hold (eq. 43).
  ArrowPidGains g = uniform_gains(3, 4000.0, 30000.0, 60.0, 0.0, false);
  g.ki << 10000.0, 30000.0, 50000.0;
  g.kp << 3000.0, 4000.0, 5000.0;
  const ArrowPidLaw law(robot, g);
  auto state = law.make_state();
  const Eigen::VectorXd n = testing::antagonistic_direction(J);
  const Eigen::MatrixXd R = testing::reference_projector(J);
  // An error partly antagonistic (a geometric error the actuators fight over) held for 2 s.
  const ActuatorVector error = 1e-3 * n + J * Eigen::Vector2d(2e-4, -1e-4);
  const ActuatorVector q0 = ActuatorVector::Zero(3);
  for (int k = 0; k < 10000; ++k) (void)law.step(*state, at(q0, k * kTs), hold(error, 2));
  const auto& s = static_cast<const ArrowPidLaw::State&>(*state);
  EXPECT_LT(std::abs(n.dot(s.integral)), 1e-9 * s.integral.norm());
  // The range part grows as T_s k R K_I R q̃ would (many steps: it is large).
  EXPECT_GT(s.integral.norm(), 1.0);
  EXPECT_LT((s.integral - R * s.integral).norm(), 1e-9 * s.integral.norm());

  // A purely antagonistic error yields no command at all, for as long as it lasts.
  auto antagonist = law.make_state();
  Command c;
  for (int k = 0; k < 10000; ++k) c = law.step(*antagonist, at(q0, k * kTs), hold(1e-3 * n, 2));
  EXPECT_LT(c.force.norm(), 1e-9);
  EXPECT_LT(static_cast<const ArrowPidLaw::State&>(*antagonist).integral.norm(), 1e-9);
}

TEST(ArrowPid, AntiWindupStopsTheIntegralUnderSaturation) {
  // Non-redundant 2×2 (R_m = I) so the fixed point can be written per actuator.
  const Eigen::MatrixXd J = Eigen::MatrixXd::Identity(2, 2);
  const double limit = 100.0;
  const auto robot = make_robot(J, limit);
  const double kp = 20000.0, ki = 50000.0, kd = 0.0, k_awp = 0.05;  // K_I T_s K_AWP = 0.5
  const ActuatorVector error = ActuatorVector::Constant(2, 0.01);  // K_P q̃ = 200 N > limit
  const ActuatorVector q0 = ActuatorVector::Zero(2);

  const ArrowPidLaw windup(robot, uniform_gains(2, kp, ki, kd, 0.0, false));
  const ArrowPidLaw guarded(robot, uniform_gains(2, kp, ki, kd, k_awp, false));
  auto sw = windup.make_state();
  auto sg = guarded.make_state();
  for (int k = 0; k < 5000; ++k) {
    const Command cw = windup.step(*sw, at(q0, k * kTs), hold(error, 2));
    const Command cg = guarded.step(*sg, at(q0, k * kTs), hold(error, 2));
    ASSERT_NEAR(cw.force[0], limit, 1e-9);
    ASSERT_NEAR(cg.force[0], limit, 1e-9);
  }
  const auto& iw = static_cast<const ArrowPidLaw::State&>(*sw).integral;
  const auto& ig = static_cast<const ArrowPidLaw::State&>(*sg).integral;
  // Without back-calculation: K_I T_s Σ q̃ = 50000 · 2e-4 · 5000 · 0.01 = 500 N and rising.
  EXPECT_NEAR(iw[0], ki * kTs * 5000 * 0.01, 1e-6);
  // With it (eq. 45): q̃ + K_AWP (L − K_P q̃ − Γ_I) = 0 at the fixed point.
  const double fixed_point = limit - kp * 0.01 + 0.01 / k_awp;
  EXPECT_NEAR(ig[0], fixed_point, 1e-6);
  const double before = ig[0];
  (void)guarded.step(*sg, at(q0, 5000 * kTs), hold(error, 2));
  EXPECT_NEAR(static_cast<const ArrowPidLaw::State&>(*sg).integral[0], before, 1e-9);
}

// K_AWP read per sample (Γ_I += K_I T_s q̃ + K_AWP ΔΓ): Table 2's 0.00166 takes back that share
// of the excess each sample, a tracking time of T_s / K_AWP = 0.12 s at 5 kHz.
TEST(ArrowPid, AntiWindupReadPerSampleHoldsTheIntegralWhereTheExcessBalancesTheError) {
  const Eigen::MatrixXd J = Eigen::MatrixXd::Identity(2, 2);
  const double limit = 100.0;
  const auto robot = make_robot(J, limit);
  const double kp = 20000.0, ki = 50000.0, k_awp = 0.00166;
  ArrowPidGains g = uniform_gains(2, kp, ki, 0.0, k_awp, false);
  g.k_awp_reading = ArrowPidGains::AntiWindupReading::per_sample;
  const ArrowPidLaw law(robot, g);
  const ActuatorVector error = ActuatorVector::Constant(2, 0.01);
  auto s = law.make_state();
  const auto integral = [&] { return static_cast<const ArrowPidLaw::State&>(*s).integral[0]; };
  (void)law.step(*s, at(ActuatorVector::Zero(2), 0.0), hold(error, 2));
  // First sample: no excess yet, the plain K_I T_s q̃.
  EXPECT_NEAR(integral(), ki * kTs * 0.01, 1e-12);
  // The fixed point: K_I T_s q̃ + K_AWP (L − K_P q̃ − Γ_I) = 0, approached as (1 − K_AWP)^k.
  const double fixed_point = limit - kp * 0.01 + ki * kTs * 0.01 / k_awp;
  for (int k = 1; k < 20000; ++k) (void)law.step(*s, at(ActuatorVector::Zero(2), k * kTs), hold(error, 2));
  EXPECT_NEAR(integral(), fixed_point, 1e-6 * std::abs(fixed_point));
  // Read through K_I T_s as printed, the same K_AWP is 6.78 per sample on Table 2's K_I: refused.
  g.k_awp_reading = ArrowPidGains::AntiWindupReading::through_integral_gain;
  g.ki = ActuatorVector::Constant(2, 20425584.8);
  EXPECT_THROW(ArrowPidLaw(robot, g), GainsError);
  g.k_awp_reading = ArrowPidGains::AntiWindupReading::per_sample;
  EXPECT_NO_THROW(ArrowPidLaw(robot, g));
  g.k_awp = ActuatorVector::Constant(2, 2.5);  // per sample past 2: diverges
  try {
    const ArrowPidLaw refused(robot, g, "per-sample.yaml");
    FAIL() << "accepted a diverging anti-windup loop";
  } catch (const GainsError& e) {
    EXPECT_NE(std::string(e.what()).find("K_AWP (read per sample) = 2.5"), std::string::npos) << e.what();
  }
}

TEST(ArrowPid, UnstableBackCalculationGainIsRejected) {
  const auto robot = make_robot(Eigen::MatrixXd::Identity(2, 2));
  // Table 2's parallel-module K_I and K_AWP: K_I T_s K_AWP = 20425584.8 · 2e-4 · 0.00166 = 6.78.
  const ArrowPidGains g = uniform_gains(2, 5860796.8, 20425584.8, 8070.24, 0.00166, false);
  try {
    const ArrowPidLaw law(robot, g, "table2.yaml");
    FAIL() << "accepted a diverging anti-windup loop";
  } catch (const GainsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("table2.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("k_awp"), std::string::npos) << what;
    EXPECT_NE(what.find("q1"), std::string::npos) << what;
  }
}

TEST(ArrowPid, FeedforwardIsMinimumNormInverseDynamicsAlongTheDesiredMotion) {
  const Eigen::MatrixXd J = redundant_jacobian();
  const auto robot = make_robot(J);
  const ArrowPidLaw law(robot, uniform_gains(3, 1000.0, 0.0, 0.0, 0.0, true));
  auto state = law.make_state();
  Reference r = hold(ActuatorVector::Zero(3), 2);
  r.xdd = PoseVector(2);
  r.xdd << 0.5, -2.0;
  const Command c = law.step(*state, at(ActuatorVector::Zero(3), 0.0), r);
  // Jᵀ Γ = M ẍ + h with the least-norm Γ (eq. 22 and 46): Γ = (Jᵀ)⁺ (M ẍ + h).
  Eigen::MatrixXd M(2, 2);
  M << 4.0, 0.5, 0.5, 4.0;
  const Eigen::Vector2d wrench = M * Eigen::Vector2d(0.5, -2.0) + Eigen::Vector2d(3.0, 7.0);
  const Eigen::VectorXd expected = J.transpose().completeOrthogonalDecomposition().pseudoInverse() * wrench;
  EXPECT_LT((c.force - expected).norm(), 1e-9 * expected.norm());
  EXPECT_LT((J.transpose() * c.force - wrench).norm(), 1e-9);
}

TEST(ArrowPid, OutputIsSaturatedAtTheForceLimit) {
  const auto robot = make_robot(Eigen::MatrixXd::Identity(2, 2), 50.0);
  const ArrowPidLaw law(robot, uniform_gains(2, 1e6, 0.0, 0.0, 0.0, false));
  auto state = law.make_state();
  ActuatorVector e(2);
  e << 1.0, -1.0;
  const Command c = law.step(*state, at(ActuatorVector::Zero(2), 0.0), hold(e, 2));
  EXPECT_EQ(c.saturated_actuators, 2);
  EXPECT_DOUBLE_EQ(c.force[0], 50.0);
  EXPECT_DOUBLE_EQ(c.force[1], -50.0);
}

TEST(VelocityEstimator, FilteredBackwardDifference) {
  const double cutoff = 100.0;
  const VelocityEstimator est(kTs, cutoff);
  const double tau = 1.0 / (2.0 * 3.141592653589793 * cutoff);
  const double a = tau / (tau + kTs);
  EXPECT_NEAR(est.smoothing(), a, 1e-15);
  VelocityEstimator::State s;
  ActuatorVector q = ActuatorVector::Zero(1);
  EXPECT_EQ(est.update(s, q)[0], 0.0);
  // A ramp of slope 1: v(k) = (1 − a^k) · 1.
  for (int k = 1; k <= 50; ++k) {
    q[0] = k * kTs;
    const double v = est.update(s, q)[0];
    EXPECT_NEAR(v, 1.0 - std::pow(a, k), 1e-9) << k;
  }
}

}  // namespace
}  // namespace hil::controller
