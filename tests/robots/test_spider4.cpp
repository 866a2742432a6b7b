// SPIDER4 model against independent evidence: the loop closure of each chain, finite differences
// of the IKM, the Lagrangian built from T and V, energy balance under RK4 integration, and the
// paper's eq. 3-9 assembled term by term.

#include "hil/robots/spider4.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include <unistd.h>

namespace hil::robots {
namespace {

std::string shipped_yaml() { return default_parameter_dir() + "/spider4/spider4.yaml"; }

class Spider4Test : public ::testing::Test {
 protected:
  Spider4Test() : params_(load_spider4_parameters(shipped_yaml())), robot_(params_, ParameterMismatch{}) {}

  // Uniform pose inside the workspace box.
  PoseVector random_pose(std::mt19937_64& rng) const {
    PoseVector x(5);
    for (int k = 0; k < 5; ++k) {
      const Interval& b = robot_.info().workspace[k];
      x[k] = std::uniform_real_distribution<double>(b.min, b.max)(rng);
    }
    return x;
  }
  static PoseVector random_vector(std::mt19937_64& rng, double scale, int n = 5) {
    PoseVector v(n);
    for (int k = 0; k < n; ++k) v[k] = std::uniform_real_distribution<double>(-scale, scale)(rng);
    return v;
  }

  Spider4Parameters params_;
  Spider4 robot_;
};

// --- Kinematics ------------------------------------------------------------------------------

TEST_F(Spider4Test, IkmClosesEveryChainWithForearmLength) {
  std::mt19937_64 rng(11);
  for (int mismatch_case = 0; mismatch_case < 2; ++mismatch_case) {
    ParameterMismatch mm;
    if (mismatch_case == 1) {
      mm.geometry_offset_m = 0.003;
      mm.seed = 7;
    }
    const Spider4 robot(params_, mm);
    for (int n = 0; n < 500; ++n) {
      const PoseVector x = random_pose(rng);
      ActuatorVector q;
      robot.inverse_kinematics(x, q);
      ASSERT_EQ(q.size(), 6);
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d B = robot.elbow_position(i, q[i]);
        const Eigen::Vector3d C = robot.plate_joint_position(i, x.head<3>());
        EXPECT_NEAR((C - B).norm(), params_.forearm_length, 1e-12) << "chain " << i;
        EXPECT_NEAR((B - robot.base_pivot(i)).norm(), params_.rear_arm_length, 1e-12);
      }
      EXPECT_EQ(q[4], x[3]);
      EXPECT_EQ(q[5], x[4]);
    }
  }
}

TEST_F(Spider4Test, IkmTakesTheKneeOutBranchContinuously) {
  // The two roots of E cos q + D sin q + F = 0 are atan2(D, E) ∓ acos(−F/ρ); the knee-out root is
  // the one with the smaller angle, whose elbow lies radially outside the base pivot.
  std::mt19937_64 rng(12);
  const double L = params_.rear_arm_length, l = params_.forearm_length;
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(rng);
    ActuatorVector q;
    robot_.inverse_kinematics(x, q);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d d = robot_.plate_joint_position(i, x.head<3>()) - robot_.base_pivot(i);
      const double D = 2 * L * d.z(), E = 2 * L * d.dot(robot_.chain_direction(i));
      const double F = l * l - L * L - d.squaredNorm();
      const double rho = std::hypot(D, E);
      const double knee_out = std::atan2(D, E) - std::acos(-F / rho);
      const double knee_in = std::atan2(D, E) + std::acos(-F / rho);
      EXPECT_NEAR(std::remainder(q[i] - knee_out, 2 * std::numbers::pi), 0.0, 1e-10);
      EXPECT_GT(std::abs(std::remainder(knee_in - knee_out, 2 * std::numbers::pi)), 0.5);
      const Eigen::Vector3d B = robot_.elbow_position(i, q[i]);
      EXPECT_GT((B - robot_.base_pivot(i)).dot(robot_.chain_direction(i)), 0.0) << "knee folded inwards";
    }
  }
  // Continuity along a diagonal of the box: no branch switch, small steps give small joint steps.
  const auto& ws = robot_.info().workspace;
  ActuatorVector previous;
  for (int k = 0; k <= 2000; ++k) {
    const double s = k / 2000.0;
    PoseVector x(5);
    for (int c = 0; c < 5; ++c) x[c] = ws[c].min + s * (ws[c].max - ws[c].min);
    ActuatorVector q;
    robot_.inverse_kinematics(x, q);
    if (k > 0) {
      EXPECT_LT((q - previous).head<4>().cwiseAbs().maxCoeff(), 1e-3);
    }
    previous = q;
  }
}

TEST_F(Spider4Test, InverseJacobianMatchesCentralDifferencesOfIkm) {
  std::mt19937_64 rng(13);
  const double h = 1e-6;
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(rng);
    InverseJacobian J;
    robot_.inverse_jacobian(x, J);
    ASSERT_EQ(J.rows(), 6);
    ASSERT_EQ(J.cols(), 5);
    for (int c = 0; c < 5; ++c) {
      PoseVector xp = x, xm = x;
      xp[c] += h;
      xm[c] -= h;
      ActuatorVector qp, qm;
      robot_.inverse_kinematics(xp, qp);
      robot_.inverse_kinematics(xm, qm);
      const ActuatorVector fd = (qp - qm) / (2 * h);
      for (int r = 0; r < 6; ++r) EXPECT_NEAR(J(r, c), fd[r], 1e-7) << "row " << r << " col " << c;
    }
  }
}

TEST_F(Spider4Test, InverseJacobianDerivativeMatchesCentralDifferences) {
  std::mt19937_64 rng(14);
  const double h = 1e-6;
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(rng);
    const PoseVector xd = random_vector(rng, 0.5);
    InverseJacobian Jd, Jp, Jm;
    robot_.inverse_jacobian_derivative(x, xd, Jd);
    robot_.inverse_jacobian(x + h * xd, Jp);
    robot_.inverse_jacobian(x - h * xd, Jm);
    const InverseJacobian fd = (Jp - Jm) / (2 * h);
    EXPECT_LT((Jd - fd).cwiseAbs().maxCoeff(), 1e-7);
    // Pseudo-inverse H (eq. 3, 8): H J_p = I, and Ḣ against differences.
    Spider4PseudoInverseJacobian H, Hd, Hp, Hm;
    Spider4ParallelJacobian Jpar;
    robot_.pseudo_inverse_jacobian(x.head<3>(), H);
    robot_.parallel_inverse_jacobian(x.head<3>(), Jpar);
    EXPECT_LT((H * Jpar - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    robot_.pseudo_inverse_jacobian_derivative(x.head<3>(), xd.head<3>(), Hd);
    robot_.pseudo_inverse_jacobian((x + h * xd).head<3>(), Hp);
    robot_.pseudo_inverse_jacobian((x - h * xd).head<3>(), Hm);
    EXPECT_LT((Hd - (Hp - Hm) / (2 * h)).cwiseAbs().maxCoeff(), 1e-8);
    // Eq. 8: N̈ = H q̈ + Ḣ q̇ along a consistent motion.
    const PoseVector xdd = random_vector(rng, 2.0);
    ActuatorVector q, qd, qdd;
    actuator_motion(robot_, x, xd, xdd, q, qd, qdd);
    EXPECT_LT((H * qdd.head<4>() + Hd * qd.head<4>() - xdd.head<3>()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST_F(Spider4Test, WorkspaceBoxIsSingularityFree) {
  const auto& ws = robot_.info().workspace;
  const int n = 15;
  double worst_full = 0.0, worst_parallel = 0.0, smallest_sigma = 1e300;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        for (int w = 0; w < 3; ++w) {
          PoseVector x(5);
          x[0] = ws[0].min + (ws[0].max - ws[0].min) * i / (n - 1);
          x[1] = ws[1].min + (ws[1].max - ws[1].min) * j / (n - 1);
          x[2] = ws[2].min + (ws[2].max - ws[2].min) * k / (n - 1);
          x[3] = ws[3].min + (ws[3].max - ws[3].min) * w / 2.0;
          x[4] = ws[4].min + (ws[4].max - ws[4].min) * (2 - w) / 2.0;
          InverseJacobian J;
          robot_.inverse_jacobian(x, J);
          ASSERT_TRUE(J.allFinite()) << "unreachable pose in the box: " << x.transpose();
          const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
          const auto& s = svd.singularValues();
          ASSERT_GT(s[4], 0.1) << "near-singular at " << x.transpose();
          worst_full = std::max(worst_full, s[0] / s[4]);
          smallest_sigma = std::min(smallest_sigma, s[4]);
          const Eigen::JacobiSVD<Eigen::MatrixXd> svdp(J.topLeftCorner(4, 3));
          worst_parallel = std::max(worst_parallel, svdp.singularValues()[0] / svdp.singularValues()[2]);
        }
      }
    }
  }
  std::printf("worst condition number over the box (%d^3 x 3 grid): J (6x5) %.4f, J_p (4x3) %.4f, min sigma %.4f\n",
              n, worst_full, worst_parallel, smallest_sigma);
  RecordProperty("worst_condition_J", std::to_string(worst_full));
  RecordProperty("worst_condition_Jp", std::to_string(worst_parallel));
  EXPECT_LT(worst_parallel, 10.0);
}

TEST_F(Spider4Test, ToolPoseRoundTripsAndWrenchIsToolJacobianTranspose) {
  std::mt19937_64 rng(15);
  const double h = 1e-6;
  const auto tool_rotation = [](const PoseVector& x) {
    return (Eigen::AngleAxisd(x[3], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(x[4], Eigen::Vector3d::UnitY()))
        .toRotationMatrix();
  };
  for (int n = 0; n < 200; ++n) {
    const PoseVector x = random_pose(rng);
    const Eigen::Vector3d p = robot_.tool_position(x);
    // The tool sits A_offset + S_offset ahead of the plate when ψ = 0.
    const Eigen::Vector3d tool_axis = tool_rotation(x) * Eigen::Vector3d::UnitZ();
    EXPECT_LT((p - x.head<3>() - params_.wrist_offset * Eigen::Vector3d::UnitZ() - params_.spindle_offset * tool_axis)
                  .norm(),
              1e-12);
    PoseVector back;
    robot_.pose_for_tool(p, x.tail<2>(), back);
    EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-12);

    // Virtual power: τ_extᵀ ẋ = fᵀ v_tool + mᵀ ω_tool, with v and ω from differences.
    const PoseVector xd = random_vector(rng, 1.0);
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = std::uniform_real_distribution<double>(-100, 100)(rng);
    PoseVector tau;
    robot_.wrench_to_operational(x, w, tau);
    const Eigen::Vector3d v = (robot_.tool_position(x + h * xd) - robot_.tool_position(x - h * xd)) / (2 * h);
    const Eigen::Matrix3d Rdot = (tool_rotation(x + h * xd) - tool_rotation(x - h * xd)) / (2 * h);
    const Eigen::Matrix3d Omega = Rdot * tool_rotation(x).transpose();
    const Eigen::Vector3d omega(Omega(2, 1), Omega(0, 2), Omega(1, 0));
    EXPECT_NEAR(tau.dot(xd), w.head<3>().dot(v) + w.tail<3>().dot(omega), 1e-6);
  }
}

// --- Dynamics --------------------------------------------------------------------------------

TEST_F(Spider4Test, MassAndBiasFollowFromKineticAndPotentialEnergy) {
  // Lagrange: M ẍ + h = Q with h = Ṁ ẋ − ∂T/∂x + ∂V/∂x; check h against differences of T, V, M.
  std::mt19937_64 rng(16);
  const double h = 1e-6;
  for (int n = 0; n < 200; ++n) {
    const PoseVector x = random_pose(rng);
    const PoseVector xd = random_vector(rng, 0.8);
    OperationalDynamics dyn;
    robot_.dynamics(x, xd, dyn);
    EXPECT_NEAR(robot_.kinetic_energy(x, xd), 0.5 * xd.dot(dyn.mass * xd), 1e-10);
    EXPECT_LT((dyn.mass - dyn.mass.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dyn.mass).eigenvalues()[0], 0.0);

    OperationalDynamics plus, minus;
    robot_.dynamics(x + h * xd, xd, plus);
    robot_.dynamics(x - h * xd, xd, minus);
    const PoseVector Mdot_xd = (plus.mass - minus.mass) / (2 * h) * xd;
    PoseVector dT(5), dV(5);
    for (int c = 0; c < 5; ++c) {
      PoseVector xp = x, xm = x;
      xp[c] += h;
      xm[c] -= h;
      dT[c] = (robot_.kinetic_energy(xp, xd) - robot_.kinetic_energy(xm, xd)) / (2 * h);
      dV[c] = (robot_.potential_energy(xp) - robot_.potential_energy(xm)) / (2 * h);
    }
    const PoseVector expected = Mdot_xd - dT + dV;
    EXPECT_LT((dyn.bias - expected).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + expected.cwiseAbs().maxCoeff()))
        << "h = " << dyn.bias.transpose() << "\nexpected " << expected.transpose();
  }
}

TEST_F(Spider4Test, ForwardAndInverseDynamicsAgree) {
  std::mt19937_64 rng(17);
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(rng);
    const PoseVector xd = random_vector(rng, 0.5);
    const PoseVector xdd = random_vector(rng, 5.0);
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = std::uniform_real_distribution<double>(-200, 200)(rng);
    PoseVector tau;
    robot_.wrench_to_operational(x, w, tau);
    ActuatorVector force;
    inverse_dynamics(robot_, x, xd, xdd, tau, force);
    PoseVector back;
    forward_dynamics(robot_, x, xd, force, tau, back);
    EXPECT_LT((back - xdd).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST_F(Spider4Test, JointSpaceIdmOfEq9MatchesOperationalForm) {
  std::mt19937_64 rng(18);
  for (int n = 0; n < 300; ++n) {
    const PoseVector x = random_pose(rng);
    const PoseVector xd = random_vector(rng, 0.5);
    PoseVector xdd = random_vector(rng, 5.0);
    xdd[3] = xdd[4] = 0.0;
    const Eigen::Vector3d N = x.head<3>(), Nd = xd.head<3>(), Ndd = xdd.head<3>();

    // The paper's eq. 2-7 assembled by hand from H and the Table I parameters.
    ActuatorVector q, qd, qdd;
    actuator_motion(robot_, x, xd, xdd, q, qd, qdd);
    Spider4PseudoInverseJacobian H;
    robot_.pseudo_inverse_jacobian(N, H);
    const double g = params_.gravity;
    const double Mp = params_.plate_mass + params_.phi_motor_mass + params_.psi_motor_mass +
                      params_.spindle_motor_mass + 4 * params_.forearm_mass / 2;  // eq. 4
    const Eigen::Vector3d gravity(0, g, 0);
    const Eigen::Vector4d gamma_na = H.transpose() * (Mp * (Ndd + gravity));  // eq. 3
    const double I_rfa = params_.rear_arm_inertia + params_.rear_arm_length * params_.rear_arm_length *
                                                        params_.forearm_mass / 2;
    Eigen::Vector4d gamma_rfa, gamma_act;
    for (int i = 0; i < 4; ++i) {
      const double m_rfa = (params_.rear_arm_mass * params_.rear_arm_com_distance +
                            params_.forearm_mass * params_.rear_arm_length / 2) *
                           std::sin(params_.chain_angles[i]);  // eq. 6
      // Eq. 5 with the gravity term of our angle convention (−sin q, see README).
      gamma_rfa[i] = I_rfa * qdd[i] - g * m_rfa * std::sin(q[i]);
      gamma_act[i] = params_.actuator_inertia * params_.gear_ratio * params_.gear_ratio * qdd[i];  // eq. 7
    }
    const Eigen::Vector4d gamma_paper = gamma_na + gamma_rfa + gamma_act;  // eq. 2

    Spider4ChainVector gamma_eq9;
    robot_.joint_space_torque(N, Nd, Ndd, gamma_eq9);
    EXPECT_LT((gamma_eq9 - gamma_paper).cwiseAbs().maxCoeff(), 1e-9 * (1 + gamma_paper.cwiseAbs().maxCoeff()));

    // M q̈ + C q̇ + G with the exposed terms.
    Spider4JointDynamics jd;
    robot_.joint_space_dynamics(N, Nd, jd);
    const Eigen::Vector4d from_terms = jd.mass * qdd.head<4>() + jd.coriolis * qd.head<4>() + jd.gravity;
    EXPECT_LT((from_terms - gamma_paper).cwiseAbs().maxCoeff(), 1e-9 * (1 + gamma_paper.cwiseAbs().maxCoeff()));

    // Same motion through the operational form: min-norm Γ = R_H Γ_eq9 (eq. 55-56), and
    // J_pᵀ Γ_eq9 reproduces the plate's generalized force.
    ActuatorVector gamma_op;
    inverse_dynamics(robot_, x, xd, xdd, PoseVector::Zero(5), gamma_op);
    Spider4ChainMatrix R_H;
    robot_.null_space_projector(N, R_H);
    EXPECT_LT((R_H * gamma_eq9 - gamma_op.head<4>()).cwiseAbs().maxCoeff(), 1e-9 * (1 + gamma_op.norm()));
    OperationalDynamics dyn;
    robot_.dynamics(x, xd, dyn);
    Spider4ParallelJacobian Jp;
    robot_.parallel_inverse_jacobian(N, Jp);
    const Eigen::Vector3d generalized = (dyn.mass * xdd + dyn.bias).head<3>();
    EXPECT_LT((Jp.transpose() * gamma_eq9 - generalized).cwiseAbs().maxCoeff(), 1e-9 * (1 + generalized.norm()));
    // The wrist rows: I_ϕ ϕ̈ and I_ψ ψ̈ only.
    EXPECT_NEAR(gamma_op[4], 0.0, 1e-12);
    EXPECT_NEAR(gamma_op[5], 0.0, 1e-12);
  }
}

TEST_F(Spider4Test, NullSpaceProjectorRemovesOnlyInternalTorques) {
  std::mt19937_64 rng(19);
  for (int n = 0; n < 100; ++n) {
    const PoseVector x = random_pose(rng);
    Spider4ChainMatrix R_H;
    robot_.null_space_projector(x.head<3>(), R_H);
    EXPECT_LT((R_H * R_H - R_H).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((R_H - R_H.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    Spider4ParallelJacobian Jp;
    robot_.parallel_inverse_jacobian(x.head<3>(), Jp);
    // Internal torques: the one-dimensional null space of J_pᵀ.
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(Jp.transpose(), Eigen::ComputeFullV);
    const Eigen::Vector4d internal = svd.matrixV().col(3);
    EXPECT_LT((Jp.transpose() * internal).norm(), 1e-12);
    EXPECT_LT((R_H * internal).norm(), 1e-12);
    const Eigen::Vector4d moving = Jp * Eigen::Vector3d(1.0, -2.0, 0.5);
    EXPECT_LT((R_H * moving - moving).norm(), 1e-12);
  }
}

TEST_F(Spider4Test, StaticTorquesHaveThePapersSigns) {
  // Sec. IV-F: gravity loads motors 1, 2 (lower chains) positively and 3, 4 negatively, with
  // magnitudes of a few hundred N·m during the slow milling runs.
  ActuatorVector force;
  const PoseVector zero = PoseVector::Zero(5);
  inverse_dynamics(robot_, robot_.info().home, zero, zero, zero, force);
  std::printf("static min-norm torques at home: %.2f %.2f %.2f %.2f N*m\n", force[0], force[1], force[2], force[3]);
  EXPECT_GT(force[0], 100.0);
  EXPECT_GT(force[1], 100.0);
  EXPECT_LT(force[2], -100.0);
  EXPECT_LT(force[3], -100.0);
  EXPECT_LT(force.head<4>().cwiseAbs().maxCoeff(), 400.0);
}

// Kinetic + potential energy changes by the work of the actuators and the tool wrench.
struct EnergyRun {
  double energy_change = 0.0;
  double work = 0.0;
  bool stayed_in_workspace = true;
  std::string violation;
};

EnergyRun integrate_energy(const Spider4& robot, double dt, double duration) {
  const int steps = static_cast<int>(std::lround(duration / dt));
  // State: x (5), ẋ (5), work (1).
  using State = Eigen::Matrix<double, 11, 1>;
  ActuatorVector q_home;
  robot.inverse_kinematics(robot.info().home, q_home);
  const auto inputs = [&](double t, const PoseVector& x, const PoseVector& xd, ActuatorVector& force,
                          PoseVector& tau) {
    // Holds the plate against gravity (min-norm static torques at the current pose), pulls it
    // softly towards home so the run stays in the box, damps the motion a little and excites
    // every actuator and the tool with smooth signals.
    const PoseVector zero = PoseVector::Zero(5);
    inverse_dynamics(robot, x, zero, zero, zero, force);
    InverseJacobian J;
    robot.inverse_jacobian(x, J);
    const ActuatorVector qd = J * xd;
    ActuatorVector q;
    robot.inverse_kinematics(x, q);
    for (int i = 0; i < 6; ++i) {
      const double amplitude = i < 4 ? 40.0 : 1.0;
      const double stiffness = i < 4 ? 1500.0 : 60.0;
      force[i] += amplitude * std::sin(2.0 * std::numbers::pi * (0.7 + 0.3 * i) * t + i) - 5.0 * qd[i] -
                  stiffness * (q[i] - q_home[i]);
    }
    Wrench w;
    w << 8.0 * std::sin(3.0 * t), -6.0 + 3.0 * std::cos(2.0 * t), 25.0 * std::sin(1.7 * t + 0.4),
        2.0 * std::cos(t), 1.5 * std::sin(2.3 * t), 1.0;
    robot.wrench_to_operational(x, w, tau);
  };
  const auto derivative = [&](double t, const State& s) {
    const PoseVector x = s.segment<5>(0);
    const PoseVector xd = s.segment<5>(5);
    ActuatorVector force;
    PoseVector tau;
    inputs(t, x, xd, force, tau);
    PoseVector xdd;
    forward_dynamics(robot, x, xd, force, tau, xdd);
    InverseJacobian J;
    robot.inverse_jacobian(x, J);
    State ds;
    ds.segment<5>(0) = xd;
    ds.segment<5>(5) = xdd;
    ds[10] = force.dot(J * xd) + tau.dot(xd);  // actuator and wrench power
    return ds;
  };
  EnergyRun run;
  State s = State::Zero();
  s.segment<5>(0) = robot.info().home;
  s.segment<5>(5) << 0.08, -0.05, 0.06, 0.4, -0.3;
  const double e0 = robot.kinetic_energy(s.segment<5>(0), s.segment<5>(5)) + robot.potential_energy(s.segment<5>(0));
  double t = 0.0;
  for (int k = 0; k < steps; ++k) {
    const State k1 = derivative(t, s);
    const State k2 = derivative(t + dt / 2, s + dt / 2 * k1);
    const State k3 = derivative(t + dt / 2, s + dt / 2 * k2);
    const State k4 = derivative(t + dt, s + dt * k3);
    s += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += dt;
    if (run.stayed_in_workspace && !robot.workspace_violation(s.segment<5>(0)).empty()) {
      run.stayed_in_workspace = false;
      run.violation = robot.workspace_violation(s.segment<5>(0));
    }
  }
  run.energy_change =
      robot.kinetic_energy(s.segment<5>(0), s.segment<5>(5)) + robot.potential_energy(s.segment<5>(0)) - e0;
  run.work = s[10];
  return run;
}

TEST_F(Spider4Test, EnergyBalanceUnderRk4ConvergesWithStep) {
  for (const bool mismatched : {false, true}) {
    ParameterMismatch mm;
    if (mismatched) {
      mm.mass_scale = 1.2;
      mm.inertia_scale = 0.8;
      mm.geometry_offset_m = 0.002;
      mm.seed = 3;
    }
    const Spider4 robot(params_, mm);
    const EnergyRun coarse = integrate_energy(robot, 2e-3, 1.0);
    const EnergyRun fine = integrate_energy(robot, 1e-3, 1.0);
    const double err_coarse = std::abs(coarse.energy_change - coarse.work);
    const double err_fine = std::abs(fine.energy_change - fine.work);
    std::printf("energy (%s): dE = %.6f J, W = %.6f J, |dE-W| = %.3e (dt 2 ms), %.3e (dt 1 ms), ratio %.1f\n",
                mismatched ? "mismatched" : "nominal", fine.energy_change, fine.work, err_coarse, err_fine,
                err_coarse / err_fine);
    EXPECT_TRUE(fine.stayed_in_workspace) << fine.violation;
    EXPECT_GT(std::abs(fine.work), 1.0);  // the run does exchange energy
    EXPECT_LT(err_fine, 1e-6 * (1.0 + std::abs(fine.work)));
    EXPECT_GT(err_coarse / err_fine, 8.0);  // fourth order: ~16
  }
}

// --- Parameters, info, mismatch --------------------------------------------------------------

TEST_F(Spider4Test, ShippedFileHoldsTableIAndTheHeaderDefaults) {
  const Spider4Parameters defaults;
  EXPECT_EQ(params_.rear_arm_length, 0.535);
  EXPECT_EQ(params_.forearm_length, 1.100);
  EXPECT_EQ(params_.base_radius, 0.4);
  EXPECT_EQ(params_.plate_radius, 0.260);
  EXPECT_EQ(params_.spindle_offset, 1.135);
  EXPECT_EQ(params_.wrist_offset, 0.198375);
  EXPECT_EQ(params_.plate_mass, 22.76);
  EXPECT_EQ(params_.rear_arm_mass, 17.6);
  EXPECT_EQ(params_.forearm_mass, 4.64);
  EXPECT_EQ(params_.rear_arm_inertia, 1.69);
  EXPECT_EQ(params_.actuator_inertia, 0.00223);
  EXPECT_EQ(params_.spindle_motor_mass, 3.2);
  EXPECT_EQ(params_.psi_motor_mass, 5.1);
  EXPECT_EQ(params_.phi_motor_mass, 11.2);
  EXPECT_EQ(params_.gear_ratio, defaults.gear_ratio);
  EXPECT_EQ(params_.rear_arm_com_distance, defaults.rear_arm_com_distance);
  EXPECT_EQ(params_.phi_axis_inertia, defaults.phi_axis_inertia);
  EXPECT_EQ(params_.psi_axis_inertia, defaults.psi_axis_inertia);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(params_.chain_angles[i], defaults.chain_angles[i], 1e-15);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(params_.workspace[k].min, defaults.workspace[k].min, 1e-15);
    EXPECT_NEAR(params_.workspace[k].max, defaults.workspace[k].max, 1e-15);
  }
  // Eq. 4: M_p = 22.76 + 11.2 + 5.1 + 3.2 + 2·4.64.
  EXPECT_NEAR(robot_.plate_equivalent_mass(), 51.54, 1e-12);
}

TEST_F(Spider4Test, InfoStatesPeriodLimitsAndHome) {
  const RobotInfo& ri = robot_.info();
  EXPECT_EQ(ri.name, "spider4");
  EXPECT_EQ(ri.dof, 5);
  EXPECT_EQ(ri.actuators, 6);
  EXPECT_DOUBLE_EQ(ri.period_s, 0.0004);
  ASSERT_EQ(ri.force_limit.size(), 6);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ri.force_limit[i], 3100.0);
  EXPECT_EQ(ri.force_limit[4], 200.0);
  EXPECT_EQ(ri.force_limit[5], 27.0);
  ASSERT_EQ(ri.workspace.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(ri.home[k], 0.5 * (ri.workspace[k].min + ri.workspace[k].max), 1e-15);
  EXPECT_TRUE(robot_.workspace_violation(ri.home).empty());
  PoseVector out = ri.home;
  out[2] = 2.0;
  EXPECT_NE(robot_.workspace_violation(out).find("z"), std::string::npos);
  const auto via_factory = make_robot("spider4");
  EXPECT_EQ(via_factory->info().name, "spider4");
}

TEST_F(Spider4Test, MismatchScalesMassesAndOffsetsAttachmentsReproducibly) {
  ParameterMismatch mm;
  mm.mass_scale = 1.3;
  mm.inertia_scale = 0.7;
  mm.geometry_offset_m = 0.001;
  mm.seed = 42;
  const Spider4 a(params_, mm), b(params_, mm);
  mm.seed = 43;
  const Spider4 c(params_, mm);
  EXPECT_NEAR(a.plate_equivalent_mass(), 1.3 * 51.54, 1e-12);
  const double L = params_.rear_arm_length;
  EXPECT_NEAR(a.chain_inertia(), 0.7 * (params_.actuator_inertia * 22 * 22 + params_.rear_arm_inertia) +
                                     1.3 * L * L * params_.forearm_mass / 2,
              1e-12);
  double moved = 0.0, differs = 0.0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a.base_pivot(i), b.base_pivot(i));
    EXPECT_EQ(a.plate_joint_offset(i), b.plate_joint_offset(i));
    moved = std::max(moved, (a.base_pivot(i) - robot_.base_pivot(i)).norm());
    differs = std::max(differs, (a.base_pivot(i) - c.base_pivot(i)).norm());
  }
  EXPECT_GT(moved, 1e-5);
  EXPECT_LT(moved, 0.01);
  EXPECT_GT(differs, 1e-5);
  EXPECT_THROW(Spider4(params_, ParameterMismatch{.mass_scale = 0.0}), std::invalid_argument);
}

// --- Loader errors ---------------------------------------------------------------------------

class Spider4YamlErrors : public ::testing::Test {
 protected:
  // Writes the shipped file with one line replaced and returns the loader's message.
  std::string load_with(const std::string& from, const std::string& to) {
    std::ifstream in(shipped_yaml());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    path_ = (std::filesystem::temp_directory_path() / ("spider4_bad_" + std::to_string(::getpid()) + ".yaml")).string();
    std::ofstream(path_) << text;
    try {
      load_spider4_parameters(path_);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for " << to;
    return {};
  }
  ~Spider4YamlErrors() override {
    if (!path_.empty()) std::filesystem::remove(path_);
  }
  std::string path_;
};

TEST_F(Spider4YamlErrors, NameFileAndField) {
  struct Case {
    std::string from, to, field;
  };
  const Case cases[] = {
      {"  forearm_length: 1.100", "  forearm_lenght: 1.100", "table_I.forearm_lenght"},
      {"  plate_mass: 22.76", "  plate_mass: heavy", "table_I.plate_mass"},
      {"  rear_arm_mass: 17.6", "  rear_arm_mass: -17.6", "table_I.rear_arm_mass"},
      {"chain_angles_deg: [-135, -45, 45, 135]", "chain_angles_deg: [-135, -45, 45]", "geometry.chain_angles_deg"},
      {"  z: [1.05, 1.40]", "  z: [1.40, 1.05]", "workspace.z"},
      {"  period_s: 0.0004", "  period: 0.0004", "control.period"},
      {"gravity: 9.81", "gravity: 0", "gravity"},
  };
  for (const Case& c : cases) {
    const std::string message = load_with(c.from, c.to);
    EXPECT_NE(message.find(path_), std::string::npos) << message;
    EXPECT_NE(message.find("'" + c.field + "'"), std::string::npos) << message;
  }
  // The line of the offending value is reported.
  std::ifstream in(shipped_yaml());
  std::string line;
  int plate_mass_line = 0;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.rfind("  plate_mass:", 0) == 0) plate_mass_line = n;
  }
  ASSERT_GT(plate_mass_line, 0);
  const std::string message = load_with("  plate_mass: 22.76", "  plate_mass: heavy");
  EXPECT_NE(message.find(path_ + ":" + std::to_string(plate_mass_line) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find("heavy"), std::string::npos) << message;
  // A missing field, and a missing file.
  const std::string missing = load_with("  rear_arm_inertia: 1.69", "");
  EXPECT_NE(missing.find("'table_I.rear_arm_inertia'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("missing"), std::string::npos) << missing;
  try {
    load_spider4_parameters("/nonexistent/spider4.yaml");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/spider4.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace hil::robots
