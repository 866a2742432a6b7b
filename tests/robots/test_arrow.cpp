// ARROW model against independent evidence: the closure equations of eq. 4-6, finite
// differences, the paper's eq. 22 and 24 written out, Lagrange's equations and the energy balance.

#include "hil/robots/arrow.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>

namespace hil::robots {
namespace {

constexpr double kPi = 3.14159265358979323846;

ArrowParameters shipped() { return load_arrow_parameters(default_parameter_dir() + "/arrow/arrow.yaml"); }

// Uniform draws from mt19937_64's bits (portable, unlike std::uniform_real_distribution).
class Uniform {
 public:
  explicit Uniform(std::uint64_t seed) : engine_(seed) {}
  double operator()(double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) * 0x1.0p-53); }

 private:
  std::mt19937_64 engine_;
};

PoseVector random_pose(const ArrowRobot& robot, Uniform& u, double shrink = 1.0) {
  const auto& ws = robot.info().workspace;
  PoseVector x(kArrowDof);
  for (int k = 0; k < kArrowDof; ++k) {
    const double mid = 0.5 * (ws[k].min + ws[k].max);
    const double half = 0.5 * (ws[k].max - ws[k].min) * shrink;
    x[k] = u(mid - half, mid + half);
  }
  return x;
}

PoseVector random_velocity(Uniform& u) {
  PoseVector v(kArrowDof);
  v << u(-0.5, 0.5), u(-0.5, 0.5), u(-0.5, 0.5), u(-1.0, 1.0), u(-1.0, 1.0);
  return v;
}

Eigen::Matrix3d rot_z(double t) {
  return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

TEST(Arrow, ShippedParametersCarryTable1AndTheInterface) {
  const ArrowParameters p = shipped();
  EXPECT_DOUBLE_EQ(p.simple_cart_mass_kg, 11.1);
  EXPECT_DOUBLE_EQ(p.parallelogram_cart_mass_kg, 11.34);
  EXPECT_DOUBLE_EQ(p.simple_arm_length_m, 0.96);
  EXPECT_DOUBLE_EQ(p.parallelogram_arm_length_m, 0.61);
  EXPECT_DOUBLE_EQ(p.platform_mass_kg, 10.2);
  EXPECT_DOUBLE_EQ(p.turntable_total_inertia_kgm2, 1.204);
  ASSERT_GT(p.track_spacing_z_m, p.platform_joint_z_m);  // eq. 1

  const ArrowRobot robot(p);
  const RobotInfo& ri = robot.info();
  EXPECT_EQ(ri.name, "arrow");
  EXPECT_EQ(ri.dof, 5);
  EXPECT_EQ(ri.actuators, 8);
  EXPECT_DOUBLE_EQ(ri.period_s, 0.0002);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(ri.force_limit[i], 2500.0);
  EXPECT_DOUBLE_EQ(ri.force_limit[6], 127.0);
  EXPECT_DOUBLE_EQ(ri.force_limit[7], 127.0);
  ASSERT_EQ(ri.workspace.size(), 5U);
  EXPECT_NEAR(ri.workspace[1].max - ri.workspace[1].min, 0.30, 1e-12);
  EXPECT_NEAR(ri.workspace[2].min, -0.15, 1e-12);
  EXPECT_NEAR(ri.workspace[3].max, kPi / 4, 1e-12);
  EXPECT_NEAR(ri.workspace[4].min, -kPi / 4, 1e-12);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(ri.home[k], 0.5 * (ri.workspace[k].min + ri.workspace[k].max), 1e-12);
  EXPECT_TRUE(robot.workspace_violation(ri.home).empty());

  // Eq. 18: m_P = platform + half of the six arms; eq. 16: carts + the other halves.
  const double arms = 4 * 1.744 * 0.96 + 2 * 3.488 * 0.61;
  EXPECT_NEAR(robot.platform_cluster_mass(), 10.2 + 0.5 * arms, 1e-12);
  std::printf("[arrow] x interval of the workspace: [%.4f, %.4f] m, m_P = %.4f kg, b = (%.4f, %.4f) m, "
              "I_pzz = %.4f kg m^2\n",
              ri.workspace[0].min, ri.workspace[0].max, robot.platform_cluster_mass(), robot.platform_cluster_com().x(),
              robot.platform_cluster_com().y(), robot.platform_cluster_inertia());
}

// The x interval exposed for eq. 25: every q_i stays within the stroke over the whole box, and
// the interval cannot grow by more than a few mm without some q_i leaving it.
TEST(Arrow, WorkspaceXIntervalKeepsActuatorsInTheirStroke) {
  const ArrowRobot robot(shipped());
  const auto& ws = robot.info().workspace;
  Uniform u(7);
  ActuatorVector q;
  double worst = 0.0;
  for (int n = 0; n < 20000; ++n) {
    PoseVector x = random_pose(robot, u);
    if (n % 4 == 0) x[0] = ws[0].min;
    if (n % 4 == 1) x[0] = ws[0].max;
    if (n % 3 == 0) x[3] = (n % 2 == 0) ? ws[3].min : ws[3].max;
    robot.inverse_kinematics(x, q);
    for (int i = 0; i < 6; ++i) {
      ASSERT_LE(std::abs(q[i]), 1.5) << "q" << (i + 1) << " at x = " << x.transpose();
      worst = std::max(worst, std::abs(q[i]));
    }
  }
  EXPECT_GT(worst, 1.5 - 3e-3) << "the x interval is needlessly narrow";
}

// Eq. 4-6 checked on the points themselves: A_i from the IKM's q_i, D_i from eq. 3 written here.
TEST(Arrow, InverseKinematicsSatisfiesTheClosureEquations) {
  const ArrowParameters p = shipped();
  const ArrowRobot robot(p);
  Uniform u(11);
  ActuatorVector q;
  ArrowChainStates st;
  for (int n = 0; n < 500; ++n) {
    const PoseVector x = random_pose(robot, u);
    robot.inverse_kinematics(x, q);
    robot.chain_states(x, st);
    EXPECT_DOUBLE_EQ(q[6], x[4]);  // eq. 8
    EXPECT_DOUBLE_EQ(q[7], -x[4]);
    for (int i = 0; i < 6; ++i) {
      const ArrowChain& ch = p.chains[static_cast<std::size_t>(i)];
      const ArrowChainState& c = st[static_cast<std::size_t>(i)];
      const Eigen::Vector3d A(q[i], ch.track_y_m, ch.track_z_m);
      const Eigen::Vector3d D = x.head<3>() + rot_z(x[3]) * ch.platform_point_m;  // eq. 3
      const Eigen::Vector3d A_dagger(A.x(), A.y(), D.z());
      ASSERT_LT((c.A - A).norm(), 1e-12);
      ASSERT_LT((c.D - D).norm(), 1e-12);
      EXPECT_NEAR((c.B - A).norm(), ch.arm_length_m, 1e-12) << "arm length, chain " << i + 1;
      EXPECT_NEAR((c.C - c.B).norm(), ch.r_m, 1e-12);
      EXPECT_NEAR((D - c.C).norm(), ch.r_prime_m, 1e-12);
      EXPECT_NEAR(c.B.z(), D.z(), 1e-12);  // B, C, D in one horizontal plane
      EXPECT_NEAR(c.C.z(), D.z(), 1e-12);
      // A†, B, C collinear with B between A† and C (eq. 5).
      const Eigen::Vector3d AB = c.B - A_dagger;
      const Eigen::Vector3d AC = c.C - A_dagger;
      EXPECT_LT(AB.cross(AC).norm(), 1e-12);
      EXPECT_GT(AB.dot(AC), 0.0);
      EXPECT_NEAR(AC.norm(), AB.norm() + ch.r_m, 1e-12);
      // Right angle at C (eq. 4).
      EXPECT_NEAR((D - c.C).dot(AC), 0.0, 1e-12);
      // Assembly mode of eq. 2.
      if (i % 2 == 0) {
        EXPECT_LE(q[i], D.x());
      } else {
        EXPECT_GE(q[i], D.x());
      }
    }
  }
}

// J and the eq. 13 factorisation against central differences of the IKM.
TEST(Arrow, InverseJacobianMatchesFiniteDifferencesOfTheIkm) {
  const ArrowRobot robot(shipped());
  Uniform u(13);
  InverseJacobian J;
  ActuatorVector qp, qm;
  ArrowPmForces Jq;
  ArrowJm Jx, Jm;
  double worst = 0.0;
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(robot, u);
    robot.inverse_jacobian(x, J);
    ASSERT_EQ(J.rows(), 8);
    ASSERT_EQ(J.cols(), 5);
    for (int k = 0; k < 5; ++k) {
      const double eps = 1e-6;
      PoseVector xp = x, xm = x;
      xp[k] += eps;
      xm[k] -= eps;
      robot.inverse_kinematics(xp, qp);
      robot.inverse_kinematics(xm, qm);
      const ActuatorVector fd = (qp - qm) / (2 * eps);
      for (int i = 0; i < 8; ++i) {
        EXPECT_NEAR(J(i, k), fd[i], 1e-7 * (1 + std::abs(fd[i]))) << "J(" << i << "," << k << ") at " << x.transpose();
        worst = std::max(worst, std::abs(J(i, k) - fd[i]));
      }
    }
    robot.parallel_module_jacobian_factors(x, Jq, Jx);
    robot.parallel_module_jacobian(x, Jm);
    const ArrowJm from_factors = Jq.cwiseInverse().asDiagonal() * Jx;  // J_m = J_q⁻¹ J_X
    EXPECT_LT((from_factors - Jm).norm(), 1e-12 * (1 + Jm.norm()));
  }
  std::printf("[arrow] worst |J - FD(IKM)| = %.3g\n", worst);
}

TEST(Arrow, InverseJacobianDerivativeMatchesFiniteDifferences) {
  const ArrowRobot robot(shipped());
  Uniform u(17);
  InverseJacobian Jd, Jp, Jm;
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(robot, u, 0.98);
    const PoseVector v = random_velocity(u);
    robot.inverse_jacobian_derivative(x, v, Jd);
    const double eps = 1e-6;
    robot.inverse_jacobian(x + eps * v, Jp);
    robot.inverse_jacobian(x - eps * v, Jm);
    const InverseJacobian fd = (Jp - Jm) / (2 * eps);
    ASSERT_LT((Jd - fd).cwiseAbs().maxCoeff(), 1e-7 * (1 + fd.cwiseAbs().maxCoeff())) << "at " << x.transpose();
  }
}

TEST(Arrow, PseudoInverseIsEq14) {
  const ArrowRobot robot(shipped());
  Uniform u(19);
  ArrowJm Jm;
  ArrowJmPinv star;
  for (int n = 0; n < 100; ++n) {
    const PoseVector x = random_pose(robot, u);
    robot.parallel_module_jacobian(x, Jm);
    robot.parallel_module_jacobian_pinv(x, star);
    const Eigen::Matrix<double, 4, 6> svd_pinv = Eigen::CompleteOrthogonalDecomposition<ArrowJm>(Jm).pseudoInverse();
    EXPECT_LT((star - svd_pinv).norm(), 1e-10 * svd_pinv.norm());
    EXPECT_LT((star * Jm - Eigen::Matrix4d::Identity()).norm(), 1e-10);
  }
}

// h must be Lagrange's Ṁẋ − ∂T/∂x + ∂V/∂x of the model's own T and V (finite differences here),
// and T = ½ ẋᵀ M ẋ.
TEST(Arrow, BiasIsLagrangianOfTheKineticAndPotentialEnergy) {
  ArrowParameters p = shipped();
  const ArrowRobot robot(p, ParameterMismatch{1.1, 0.9, 2e-3, 5});
  Uniform u(23);
  OperationalDynamics dyn, dp, dm;
  for (int n = 0; n < 200; ++n) {
    const PoseVector x = random_pose(robot, u, 0.98);
    const PoseVector v = random_velocity(u);
    robot.dynamics(x, v, dyn);
    ASSERT_LT((dyn.mass - dyn.mass.transpose()).norm(), 1e-12 * dyn.mass.norm());
    ASSERT_EQ(Eigen::LLT<Eigen::MatrixXd>(dyn.mass).info(), Eigen::Success);
    EXPECT_NEAR(robot.kinetic_energy(x, v), 0.5 * v.dot(dyn.mass * v), 1e-12 * (1 + robot.kinetic_energy(x, v)));
    const double eps = 1e-6;
    robot.dynamics(x + eps * v, v, dp);
    robot.dynamics(x - eps * v, v, dm);
    const PoseVector Mdot_v = (dp.mass - dm.mass) / (2 * eps) * v;
    PoseVector dT(kArrowDof), dV(kArrowDof);
    for (int k = 0; k < kArrowDof; ++k) {
      PoseVector xp = x, xm = x;
      xp[k] += eps;
      xm[k] -= eps;
      dT[k] = (robot.kinetic_energy(xp, v) - robot.kinetic_energy(xm, v)) / (2 * eps);
      dV[k] = (robot.potential_energy(xp) - robot.potential_energy(xm)) / (2 * eps);
    }
    const PoseVector lagrange = Mdot_v - dT + dV;
    EXPECT_LT((dyn.bias - lagrange).norm(), 1e-6 * (1 + lagrange.norm())) << "at " << x.transpose();
  }
}

// The plate's Coriolis/centrifugal force must carry no power beyond ½ ẊᵀṀ_PẊ (Lagrange). The
// code's Λ_c does; eq. 17's Λ_c as printed (ours without the θ̇z factor) does not.
TEST(Arrow, PrintedCoriolisIsNotEnergyConsistent) {
  const ArrowRobot robot(shipped());
  Uniform u(41);
  ArrowParallelModuleDynamics pm, pp, pn;
  for (int n = 0; n < 50; ++n) {
    const PoseVector x = random_pose(robot, u);
    PoseVector v = random_velocity(u);
    v[3] = u(0.5, 3.0) * (n % 2 == 0 ? 1 : -1);
    robot.parallel_module_dynamics(x, v, pm);
    const double eps = 1e-6;
    robot.parallel_module_dynamics(x + eps * v, v, pp);
    robot.parallel_module_dynamics(x - eps * v, v, pn);
    const Eigen::Matrix4d Mdot = (pp.platform_mass - pn.platform_mass) / (2 * eps);
    const Eigen::Vector4d X = v.head<4>();
    const double lagrange_power = 0.5 * X.dot(Mdot * X);
    EXPECT_NEAR(X.dot(pm.coriolis * X), lagrange_power, 1e-7 * (1 + std::abs(lagrange_power)));
    const Eigen::Matrix4d printed = pm.coriolis / v[3];
    if (std::abs(lagrange_power) > 1e-3 && std::abs(std::abs(v[3]) - 1.0) > 0.2) {
      EXPECT_GT(std::abs(X.dot(printed * X) - lagrange_power), 0.1 * std::abs(lagrange_power));
    }
  }
}

TEST(Arrow, ForwardDynamicsReturnsTheMotionTheInverseDynamicsWasAskedFor) {
  const ArrowRobot robot(shipped());
  Uniform u(29);
  ActuatorVector force;
  PoseVector xdd_back;
  Wrench w;
  for (int n = 0; n < 200; ++n) {
    const PoseVector x = random_pose(robot, u);
    const PoseVector v = random_velocity(u);
    PoseVector a(kArrowDof);
    a << u(-20, 20), u(-20, 20), u(-20, 20), u(-50, 50), u(-10, 10);
    for (int k = 0; k < 6; ++k) w[k] = u(-200, 200);
    PoseVector tau;
    robot.wrench_to_operational(x, w, tau);
    inverse_dynamics(robot, x, v, a, tau, force);
    forward_dynamics(robot, x, v, force, tau, xdd_back);
    EXPECT_LT((xdd_back - a).norm(), 1e-9 * (1 + a.norm()));
  }
}

// Eq. 20-22 and 24 written out from the paper's matrices (M_a, M_P, Λ_c, J_m, J̇_m) with an SVD
// pseudo-inverse, against the generic minimum-norm inverse dynamics of the interface.
TEST(Arrow, MinimumNormForcesAreEq22AndEq24) {
  const ArrowRobot robot(shipped());
  Uniform u(31);
  ArrowParallelModuleDynamics pm;
  ActuatorVector force;
  for (int n = 0; n < 200; ++n) {
    const PoseVector x = random_pose(robot, u);
    const PoseVector v = random_velocity(u);
    PoseVector a(kArrowDof);
    a << u(-20, 20), u(-20, 20), u(-20, 20), u(-50, 50), u(-10, 10);
    robot.parallel_module_dynamics(x, v, pm);

    const Eigen::Matrix<double, 6, 6> Ma = pm.actuator_masses.asDiagonal();
    const Eigen::Matrix4d M = pm.platform_mass + pm.Jm.transpose() * Ma * pm.Jm;
    const Eigen::Matrix4d Minv = M.inverse();
    const Eigen::Matrix<double, 4, 6> H = Minv * pm.Jm.transpose();                   // eq. 21
    const Eigen::Matrix4d Lambda = H * Ma * pm.Jm_dot + Minv * pm.coriolis;          // eq. 21
    const Eigen::Vector4d A_G = Minv * pm.gravity_force;                              // eq. 21
    const Eigen::Matrix<double, 6, 4> H_star =
        H.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(Eigen::Matrix4d::Identity());
    const Eigen::Vector4d Xdd = a.head<4>();
    const Eigen::Vector4d Xd = v.head<4>();
    const ArrowPmForces gamma_pm = H_star * (Xdd + Lambda * Xd - A_G);               // eq. 22

    EXPECT_LT((pm.H - H).norm(), 1e-10 * H.norm());
    EXPECT_LT((pm.Lambda - Lambda).norm(), 1e-9 * (1 + Lambda.norm()));
    EXPECT_LT((pm.A_G - A_G).norm(), 1e-10 * A_G.norm());
    // Eq. 17's M_P with the paper's b (here the cluster CoM x) in the θz = 0 frame.
    const double b = robot.platform_cluster_com().x(), by = robot.platform_cluster_com().y();
    const double mP = robot.platform_cluster_mass();
    EXPECT_NEAR(pm.platform_mass(0, 3), -mP * (b * std::sin(x[3]) + by * std::cos(x[3])), 1e-12);
    EXPECT_NEAR(pm.platform_mass(1, 3), mP * (b * std::cos(x[3]) - by * std::sin(x[3])), 1e-12);

    inverse_dynamics(robot, x, v, a, PoseVector::Zero(kArrowDof), force);
    EXPECT_LT((force.head<6>() - gamma_pm).norm(), 1e-8 * (1 + gamma_pm.norm())) << "at " << x.transpose();
    // Eq. 24.
    const double I_T = 1.204;
    EXPECT_NEAR(force[6], I_T * a[4] / 2, 1e-10);
    EXPECT_NEAR(force[7], -I_T * a[4] / 2, 1e-10);
    const Eigen::Vector2d tt = robot.turntable_torques(a[4]);
    EXPECT_NEAR(tt[0], I_T * a[4] / 2, 1e-12);
    EXPECT_NEAR(tt[1], -tt[0], 1e-12);
  }
}

// Integrates M ẍ + h = JᵀΓ + τ_ext with RK4 for 1 s; the work of Γ and τ_ext is integrated
// alongside (and the integral of |power|, to size the error against).
struct EnergyRun {
  double imbalance = 0.0;      // |ΔT + ΔV − W|
  double work = 0.0;           // W = ∫ Γᵀq̇ + τ_extᵀẋ dt
  double gross_work = 0.0;     // ∫ |Γᵀq̇ + τ_extᵀẋ| dt
  double energy_change = 0.0;  // ΔT + ΔV
};

enum class Drive { none, gravity_hold, driven };

EnergyRun integrate_energy(const ArrowRobot& robot, double step, Drive drive) {
  const PoseVector home = robot.info().home;
  ActuatorVector q_home, gamma_gravity;
  robot.inverse_kinematics(home, q_home);
  inverse_dynamics(robot, home, PoseVector::Zero(kArrowDof), PoseVector::Zero(kArrowDof),
                   PoseVector::Zero(kArrowDof), gamma_gravity);
  // Γ(t, x, ẋ): nothing; a constant gravity hold; or the hold plus a joint-space spring-damper
  // towards home, a sinusoidal drive and a tool wrench.
  const auto forces = [&](double t, const PoseVector& x, const PoseVector& v, ActuatorVector& gamma, PoseVector& tau) {
    gamma.setZero(kArrowActuators);
    tau.setZero(kArrowDof);
    if (drive == Drive::none) return;
    gamma = gamma_gravity;
    if (drive == Drive::gravity_hold) return;
    ActuatorVector q, qd, qdd;
    actuator_motion(robot, x, v, PoseVector::Zero(kArrowDof), q, qd, qdd);
    for (int i = 0; i < 8; ++i) {
      const double kp = i < 6 ? 2e4 : 200.0;
      const double kd = i < 6 ? 50.0 : 2.0;
      gamma[i] += kp * (q_home[i] - q[i]) - kd * qd[i] + (i < 6 ? 40.0 : 2.0) * std::sin(3.0 * t + i);
    }
    Wrench w;
    w << 30 * std::sin(5 * t), 20 * std::cos(4 * t), 15 * std::sin(2 * t), 2 * std::cos(3 * t), std::sin(t), 3 * std::sin(6 * t);
    robot.wrench_to_operational(x, w, tau);
  };
  using State = Eigen::Matrix<double, 12, 1>;
  const auto deriv = [&](double t, const State& s) {
    const PoseVector x = s.segment<5>(0);
    const PoseVector v = s.segment<5>(5);
    ActuatorVector gamma;
    PoseVector tau, xdd;
    forces(t, x, v, gamma, tau);
    forward_dynamics(robot, x, v, gamma, tau, xdd);
    InverseJacobian J;
    robot.inverse_jacobian(x, J);
    State ds;
    ds.segment<5>(0) = v;
    ds.segment<5>(5) = xdd;
    ds[10] = gamma.dot(J * v) + tau.dot(v);  // actuator power + wrench power
    ds[11] = std::abs(ds[10]);
    return ds;
  };
  State s = State::Zero();
  s.segment<5>(0) = home;
  s.segment<5>(5) << 0.05, -0.04, 0.03, 0.2, -0.3;
  const auto energy = [&](const State& st) {
    const PoseVector x = st.segment<5>(0), v = st.segment<5>(5);
    return robot.kinetic_energy(x, v) + robot.potential_energy(x);
  };
  const double e0 = energy(s);
  const int steps = static_cast<int>(std::lround(1.0 / step));
  for (int k = 0; k < steps; ++k) {
    const double t = k * step;
    const State k1 = deriv(t, s);
    const State k2 = deriv(t + step / 2, s + step / 2 * k1);
    const State k3 = deriv(t + step / 2, s + step / 2 * k2);
    const State k4 = deriv(t + step, s + step * k3);
    s += step / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_TRUE(robot.workspace_violation(s.segment<5>(0)).empty()) << "the run left the workspace";
  EnergyRun run;
  run.energy_change = energy(s) - e0;
  run.work = s[10];
  run.gross_work = s[11];
  run.imbalance = std::abs(run.energy_change - run.work);
  return run;
}

TEST(Arrow, EnergyChangesByTheWorkOfActuatorsAndWrench) {
  ArrowParameters weightless = shipped();
  weightless.gravity_mps2 = 0.0;  // so that the unforced machine stays in its workspace for 1 s
  const ParameterMismatch mismatch{1.05, 1.1, 1e-3, 3};
  const ArrowRobot free_robot(weightless, mismatch);
  const ArrowRobot robot(shipped(), mismatch);
  const std::pair<const ArrowRobot*, Drive> cases[] = {
      {&free_robot, Drive::none}, {&robot, Drive::gravity_hold}, {&robot, Drive::driven}};
  const char* names[] = {"free, g = 0, Γ = 0", "constant gravity hold", "driven + wrench"};
  int c = 0;
  for (const auto& [model, drive] : cases) {
    const EnergyRun coarse = integrate_energy(*model, 4e-3, drive);
    const EnergyRun fine = integrate_energy(*model, 2e-3, drive);
    std::printf("[arrow] energy (%s): dE = %.6f J, W = %.6f J, int|P| = %.4f J; |dE - W| = %.3g J (h = 4 ms), "
                "%.3g J (h = 2 ms)\n",
                names[c++], fine.energy_change, fine.work, fine.gross_work, coarse.imbalance, fine.imbalance);
    EXPECT_LT(fine.imbalance, 1e-7 * (1 + fine.gross_work));
    if (drive == Drive::driven) {
      EXPECT_GT(fine.gross_work, 1.0) << "the drive should do real work";
      EXPECT_LT(fine.imbalance, coarse.imbalance / 6) << "RK4: the error must shrink like h^4";
    }
  }
}

// Sec. 2.3 over a grid of the whole eq. 25 box: no singularity condition is met, J has full
// column rank and a bounded condition number.
TEST(Arrow, WorkspaceIsSingularityFree) {
  const ArrowRobot robot(shipped());
  const auto& ws = robot.info().workspace;
  constexpr int n = 9;
  double worst_margin = 1.0, worst_cond_pm = 0.0, worst_cond_full = 0.0;
  PoseVector worst_pose(kArrowDof), x(kArrowDof);
  ArrowJm Jm;
  InverseJacobian J;
  const auto at = [&](int k, int i) { return ws[k].min + (ws[k].max - ws[k].min) * i / (n - 1); };
  for (int ix = 0; ix < n; ++ix)
    for (int iy = 0; iy < n; ++iy)
      for (int iz = 0; iz < n; ++iz)
        for (int it = 0; it < 2 * n - 1; ++it)
          for (int ia = 0; ia < 3; ++ia) {
            x << at(0, ix), at(1, iy), at(2, iz), ws[3].min + (ws[3].max - ws[3].min) * it / (2 * n - 2),
                ws[4].min + (ws[4].max - ws[4].min) * ia / 2;
            const ArrowSingularityMargins m = robot.singularity_margins(x);
            if (m.min() < worst_margin) {
              worst_margin = m.min();
              worst_pose = x;
            }
            robot.parallel_module_jacobian(x, Jm);
            const Eigen::JacobiSVD<ArrowJm> svd(Jm);
            const double cond = svd.singularValues()[0] / svd.singularValues()[3];
            robot.inverse_jacobian(x, J);
            const Eigen::JacobiSVD<Eigen::MatrixXd> svd_full(J);
            const double cond_full = svd_full.singularValues()[0] / svd_full.singularValues()[4];
            ASSERT_GT(svd.singularValues()[3], 0.05) << "J_m nearly rank deficient at " << x.transpose();
            worst_cond_pm = std::max(worst_cond_pm, cond);
            worst_cond_full = std::max(worst_cond_full, cond_full);
          }
  std::printf("[arrow] grid %d^3 x %d x 3: worst singularity margin %.3f at (%.3f, %.3f, %.3f, %.1f deg); "
              "worst cond(J_m) = %.2f, worst cond(J) = %.2f\n",
              n, 2 * n - 1, worst_margin, worst_pose[0], worst_pose[1], worst_pose[2], worst_pose[3] * 180 / kPi,
              worst_cond_pm, worst_cond_full);
  EXPECT_GT(worst_margin, 0.05);
  EXPECT_LT(worst_cond_pm, 50.0);
  EXPECT_LT(worst_cond_full, 50.0);
}

// τ_extᵀẋ must equal the power of the wrench on the platform plus that of its reaction on the
// workpiece, with the velocities obtained here by differentiating positions numerically.
TEST(Arrow, WrenchPowerIsPlatformPlusWorkpiece) {
  ArrowParameters p = shipped();
  p.spindle_offset_m = Eigen::Vector3d(0.02, 0.12, -0.03);  // a tool that is not at P
  const ArrowRobot robot(p);
  Uniform u(37);
  const Eigen::Vector3d P0(0.0, p.workspace_center_y_m, 0.0);
  for (int n = 0; n < 100; ++n) {
    const PoseVector x = random_pose(robot, u);
    const PoseVector v = random_velocity(u);
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = u(-100, 100);
    PoseVector tau;
    robot.wrench_to_operational(x, w, tau);
    const double eps = 1e-6;
    const Eigen::Vector3d tip_velocity = (robot.tool_position(x + eps * v) - robot.tool_position(x - eps * v)) / (2 * eps);
    // The workpiece point under the tool turns about the axis through P0 along e_x.
    const Eigen::Vector3d tip = robot.tool_position(x);
    const Eigen::Vector3d work_point_velocity =
        (Eigen::AngleAxisd(eps * v[4], Eigen::Vector3d::UnitX()) * (tip - P0) -
         Eigen::AngleAxisd(-eps * v[4], Eigen::Vector3d::UnitX()) * (tip - P0)) / (2 * eps);
    const double platform_power = w.head<3>().dot(tip_velocity) + w[5] * v[3];
    const double workpiece_power = -w.head<3>().dot(work_point_velocity) - w[3] * v[4];
    EXPECT_NEAR(tau.dot(v), platform_power + workpiece_power, 1e-6 * (1 + std::abs(tau.dot(v))));

    // tool_position and pose_for_tool invert each other.
    PoseVector back;
    robot.pose_for_tool(tip, Eigen::Vector2d(x[3], x[4]), back);
    EXPECT_LT((back - x).norm(), 1e-12);
    EXPECT_LT((tip - (x.head<3>() + rot_z(x[3]) * p.spindle_offset_m)).norm(), 1e-12);
  }
}

TEST(Arrow, MismatchScalesMassesAndMovesAttachmentPointsDeterministically) {
  const ArrowParameters p = shipped();
  const ArrowRobot nominal(p);
  const ArrowRobot same(p, ParameterMismatch{});
  const ArrowRobot heavy(p, ParameterMismatch{1.2, 1.5, 0.0, 0});
  const ArrowRobot bent_a(p, ParameterMismatch{1.0, 1.0, 2e-3, 42});
  const ArrowRobot bent_b(p, ParameterMismatch{1.0, 1.0, 2e-3, 42});
  const ArrowRobot bent_c(p, ParameterMismatch{1.0, 1.0, 2e-3, 43});
  EXPECT_NEAR(heavy.platform_cluster_mass(), 1.2 * nominal.platform_cluster_mass(), 1e-12);
  EXPECT_NEAR(heavy.turntable_inertia(), 1.5 * nominal.turntable_inertia(), 1e-12);
  const PoseVector x = nominal.info().home;
  OperationalDynamics dn, dh;
  const PoseVector v = PoseVector::Zero(kArrowDof);
  nominal.dynamics(x, v, dn);
  heavy.dynamics(x, v, dh);
  EXPECT_NEAR(dh.bias[2], 1.2 * dn.bias[2], 1e-9);  // gravity on the heavier platform
  ActuatorVector qn, qs, qa, qb, qc;
  nominal.inverse_kinematics(x, qn);
  same.inverse_kinematics(x, qs);
  bent_a.inverse_kinematics(x, qa);
  bent_b.inverse_kinematics(x, qb);
  bent_c.inverse_kinematics(x, qc);
  EXPECT_EQ(qn, qs);
  EXPECT_EQ(qa, qb);
  const double moved = (qa - qn).cwiseAbs().maxCoeff();
  EXPECT_GT(moved, 1e-4);
  EXPECT_LT(moved, 3e-2);
  EXPECT_GT((qa - qc).cwiseAbs().maxCoeff(), 1e-4);
  // Offsets are Gaussian with the requested spread: check over many seeds.
  double sum2 = 0.0;
  int count = 0;
  for (unsigned long seed = 0; seed < 50; ++seed) {
    const ArrowRobot r(p, ParameterMismatch{1.0, 1.0, 1e-3, seed});
    for (int i = 0; i < 6; ++i) {
      const auto& c = r.parameters().chains[static_cast<std::size_t>(i)];
      const auto& c0 = p.chains[static_cast<std::size_t>(i)];
      sum2 += (c.platform_point_m - c0.platform_point_m).squaredNorm() + std::pow(c.track_y_m - c0.track_y_m, 2) +
              std::pow(c.track_z_m - c0.track_z_m, 2);
      count += 5;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / count), 1e-3, 1.5e-4);
  EXPECT_THROW(ArrowRobot(p, ParameterMismatch{-1.0, 1.0, 0.0, 0}), std::invalid_argument);
}

TEST(Arrow, FactoryBuildsArrowFromTheShippedFile) {
  const auto robot = make_robot("arrow");
  ASSERT_NE(robot, nullptr);
  EXPECT_EQ(robot->info().name, "arrow");
  ActuatorVector q;
  robot->inverse_kinematics(robot->info().home, q);
  EXPECT_EQ(q.size(), 8);
  EXPECT_TRUE(q.allFinite());
}

// ---- loader errors name the file and the field ----

class ArrowYaml : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::function<void(std::string&)>& edit) {
    std::ifstream in(default_parameter_dir() + "/arrow/arrow.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    edit(text);
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
  }
  static void replace(std::string& text, const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
  }
  static std::string error_of(const std::string& path) {
    try {
      (void)load_arrow_parameters(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no error)";
  }
};

TEST_F(ArrowYaml, MissingFieldIsNamed) {
  const std::string path = write("arrow_missing.yaml", [](std::string& t) { replace(t, "  r_prime_m: 0.04", ""); });
  const std::string e = error_of(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("geometry.r_prime_m"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST_F(ArrowYaml, NonNumberIsNamedWithItsLine) {
  const std::string path =
      write("arrow_nan.yaml", [](std::string& t) { replace(t, "platform_mass_kg: 10.2", "platform_mass_kg: heavy"); });
  const std::string e = error_of(path);
  EXPECT_NE(e.find(path + ":"), std::string::npos) << e;
  EXPECT_NE(e.find("table1.platform_mass_kg"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number > 0 in kg, got 'heavy'"), std::string::npos) << e;
}

TEST_F(ArrowYaml, NegativeMassUnknownFieldAndEq1AreRejected) {
  const std::string neg = write("arrow_neg.yaml", [](std::string& t) { replace(t, "mass_kg: 11.1", "mass_kg: -11.1"); });
  EXPECT_NE(error_of(neg).find("table1.simple_cart_mass_kg"), std::string::npos) << error_of(neg);
  const std::string typo = write("arrow_typo.yaml", [](std::string& t) { replace(t, "r_m: 0.06", "rr_m: 0.06"); });
  EXPECT_NE(error_of(typo).find("geometry.rr_m"), std::string::npos) << error_of(typo);
  const std::string eq1 = write("arrow_eq1.yaml", [](std::string& t) {
    replace(t, "platform_joint_z_m: 0.25", "platform_joint_z_m: 0.5");
  });
  EXPECT_NE(error_of(eq1).find("eq. 1"), std::string::npos) << error_of(eq1);
  const std::string far = write("arrow_far.yaml", [](std::string& t) {
    replace(t, "workspace_center_y_m: 0.55", "workspace_center_y_m: 1.2");
  });
  const std::string e = error_of(far);
  EXPECT_NE(e.find(far), std::string::npos) << e;
  EXPECT_NE(e.find("cannot reach"), std::string::npos) << e;
}

TEST_F(ArrowYaml, MissingFileAndSyntaxErrorsNameTheFile) {
  const std::string none = ::testing::TempDir() + "does_not_exist.yaml";
  EXPECT_NE(error_of(none).find(none), std::string::npos);
  const std::string bad = write("arrow_syntax.yaml", [](std::string& t) { replace(t, "limits:", "limits: [oops"); });
  const std::string e = error_of(bad);
  EXPECT_NE(e.find(bad + ":"), std::string::npos) << e;
}

}  // namespace
}  // namespace hil::robots
