#pragma once
// ARROW: the redundantly actuated 5-dof machining PKM of Saied et al. (2019), "A Redundant
// Parallel Robotic Machining Tool: Design, Control and Real-Time Experiments".
//
//   operational x = [x, y, z, θz, θx]        (m, m, m, rad, rad)
//   actuators   q = [q1 .. q6, qT1, qT2]      (six linear motors in m, two turntable motors in rad)
//
// The parallel module (x, y, z, θz) follows eq. 3-22, the turntable (θx) eq. 8, 15, 23-24.
// Every quantity is analytic. Geometry the paper leaves out is chosen in robots/arrow/arrow.yaml
// and explained in robots/arrow/README.md.
//
// Real-time safety: every method of ArrowRobot taking a pose is noexcept in effect (no throw,
// no heap allocation); outside the reachable set the square roots of eq. 5/7 give NaN, so check
// workspace_violation() first. The constructor and the loader validate and throw.

#include "hil/robots/robot.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <memory>
#include <string>

namespace hil::robots {

inline constexpr int kArrowDof = 5;
inline constexpr int kArrowActuators = 8;
inline constexpr int kArrowChains = 6;

// One kinematic chain i of the parallel module (Fig. 9): slider at A_i = (q_i, y_i, z_i),
// arm A_iB_i of length L_i, link B_iC_iD_i turning about e_z at the platform joint D_i.
struct ArrowChain {
  double arm_length_m = 0.0;         // L_i: L_s for i = 1, 2, 5, 6; L_p for i = 3, 4
  double arm_mass_kg = 0.0;          // linear mass × L_i (split in halves by assumption 2)
  double track_y_m = 0.0;            // y_i of A_i
  double track_z_m = 0.0;            // z_i of A_i
  Eigen::Vector3d platform_point_m = Eigen::Vector3d::Zero();  // PD_i^plat (eq. 3), platform frame
  double r_m = 0.0;                  // r_i  = |B_i C_i| (eq. 5), along the arm's vertical plane
  double r_prime_m = 0.0;            // r'_i = |C_i D_i| (eq. 4), perpendicular to it
  // Side of A_i†C_i on which D_i lies (C_iD_i = side · r'_i · e_z × u_i, u_i the unit vector
  // from A_i† to C_i). Eq. 4-7 do not depend on it; it places B_i, C_i for eq. 13 and 27-34.
  double offset_side = 1.0;
  // (−1)^i of eq. 7: −1 for i = 1, 3, 5 (q_i ≤ x_di), +1 for i = 2, 4, 6 (eq. 2).
  double branch = -1.0;
};

struct ArrowParameters {
  // ---- Table 1 (Saied et al.) ----
  double simple_cart_mass_kg = 11.1;
  double parallelogram_cart_mass_kg = 11.34;
  double simple_arm_linear_mass_kg_per_m = 1.744;
  double parallelogram_arm_linear_mass_kg_per_m = 3.488;
  double simple_arm_length_m = 0.96;         // L_s
  double parallelogram_arm_length_m = 0.61;  // L_p
  double platform_mass_kg = 10.2;
  double platform_inertia_kgm2 = 0.414;      // I_platform of eq. 19: about e_z through the TCP
  double turntable_actuator_inertia_kgm2 = 0.004;  // I_act of eq. 23
  double turntable_total_inertia_kgm2 = 1.204;     // I_T of eq. 23 ("total inertia of the turntable")

  // ---- Geometry the paper omits (values and reasons in robots/arrow/arrow.yaml, README.md) ----
  double track_spacing_z_m = 0.0;      // L_z: vertical distance A_i → A_{i+2} (Fig. 7), eq. 1
  double platform_joint_z_m = 0.0;     // a: |z| of D_i (i = 1, 2, 5, 6) in the platform frame, eq. 1
  double track_y_m = 0.0;              // y_i of the three tracks (one vertical plane)
  double outer_joint_y_m = 0.0;        // y of D_1 ≡ D_2 and D_5 ≡ D_6 in the platform frame
  double middle_joint_y_m = 0.0;       // y of D_3 ≡ D_4 in the platform frame
  double r_m = 0.0;                    // r_i, all chains
  double r_prime_m = 0.0;              // r'_i, all chains
  // Centre of mass of the platform body (with spindle) in the platform frame, x and y. The
  // cluster's b of eq. 17 then follows from it and the half arm masses at B_i.
  Eigen::Vector2d platform_body_com_m = Eigen::Vector2d::Zero();
  double workspace_center_y_m = 0.0;   // y0 of eq. 25: the turntable axis passes through (0, y0, 0)
  Eigen::Vector3d spindle_offset_m = Eigen::Vector3d::Zero();  // tool tip − P, platform frame
  double gravity_mps2 = 9.8;           // |g| of eq. 17

  // ---- Limits (eq. 25, sec. 5.1) ----
  double actuator_stroke_m = 1.5;      // |q_i| ≤ this (eq. 25, x line)
  double y_half_range_m = 0.15;        // |y − y0| ≤ this
  double z_half_range_m = 0.15;        // |z| ≤ this
  double theta_z_limit_rad = 0.0;      // |θz| ≤ this (45°)
  double theta_x_limit_rad = 0.0;      // |θx| ≤ this (45°)
  double linear_force_limit_n = 2500.0;     // ETEL ILM12-060
  double turntable_torque_limit_nm = 127.0; // ETEL TMB0140-100-3RBS
  double period_s = 0.0002;                 // 5 kHz

  // The six chains, derived by the loader from the values above (and perturbed by a mismatch).
  std::array<ArrowChain, kArrowChains> chains{};
};

// Builds the six chains from the compact geometry (tracks at z = +L_z, 0, −L_z; D_i at
// z = +a, 0, −a), arm lengths and linear masses. Called by the loader.
void derive_arrow_chains(ArrowParameters& p);

// Reads robots/arrow/arrow.yaml (or another file of that shape). Throws std::runtime_error
// naming the file, the field and what was expected.
ArrowParameters load_arrow_parameters(const std::string& yaml_path);

std::unique_ptr<Robot> make_arrow(const ArrowParameters& parameters, const ParameterMismatch& mismatch);

using ArrowJm = Eigen::Matrix<double, 6, 4>;       // J_m of eq. 13: q̇_PM = J_m Ẋ_PM
using ArrowJmPinv = Eigen::Matrix<double, 4, 6>;   // J_m* of eq. 14
using ArrowPmVector = Eigen::Matrix<double, 4, 1>; // X_PM = (x, y, z, θz)
using ArrowPmForces = Eigen::Matrix<double, 6, 1>;

// Points and vectors of one chain at a pose (Fig. 9), in the base frame.
struct ArrowChainState {
  Eigen::Vector3d A, A_dagger, B, C, D;
  Eigen::Vector3d L;   // A_iB_i
  Eigen::Vector3d mu;  // μ_i = r_i × e_z / |r_i × e_z| (eq. 12)
  Eigen::Vector3d n;   // A_iC_i
  Eigen::Vector3d m;   // A_iD_i
  Eigen::Vector3d PD;  // R · PD_i^plat (base frame)
};
using ArrowChainStates = std::array<ArrowChainState, kArrowChains>;

// Eq. 16-21 at one state, for the computed feedforward of eq. 46.
struct ArrowParallelModuleDynamics {
  ArrowPmForces actuator_masses;    // diagonal of M_a (eq. 16)
  Eigen::Matrix4d platform_mass;    // M_P (eq. 17)
  Eigen::Matrix4d coriolis;         // Λ_c (eq. 17) including the θ̇z factor the print omits
  ArrowPmVector gravity_force;      // m_P g (eq. 17)
  ArrowJm Jm;
  ArrowJm Jm_dot;
  Eigen::Matrix4d mass;             // M_P + J_mᵀ M_a J_m
  Eigen::Matrix<double, 4, 6> H;    // eq. 21
  Eigen::Matrix4d Lambda;           // eq. 21
  ArrowPmVector A_G;                // eq. 21
};

// Distances of a pose from the singularity conditions of sec. 2.3, each normalised to [0, 1]
// (0 means the condition holds, i.e. the pose is singular for that reason).
struct ArrowSingularityMargins {
  double eq27 = 0.0;  // constraint singularity of the parallelograms (eq. 27, without its garbled h)
  double eq30 = 0.0;  // min over i of |e_xᵀ m_i|/|m_i| and |e_zᵀ(L_i × μ_i)|/L_i (covers eq. 31, 33)
  double eq32 = 0.0;  // min(max_i∈{3,4} |e_zᵀ(L_i×μ_i)|/L_i, max_i∈{3,4} |e_zᵀ(m_i×r_c)|/(|m_i||r_c|))
  double eq33 = 0.0;  // max of the two products of eq. 33, normalised
  double eq34 = 0.0;  // max(min of first bracket, min of second bracket) of eq. 34
  [[nodiscard]] double min() const;
};

class ArrowRobot final : public Robot {
 public:
  // Applies the mismatch (mass/inertia scales, seeded Gaussian offsets of A_i and PD_i), then
  // derives m_P, b, I_pzz (eq. 18-19), I_T (eq. 23) and the x interval of the workspace.
  // Throws std::invalid_argument when the geometry violates eq. 1-2 or cannot reach the
  // workspace of eq. 25.
  ArrowRobot(const ArrowParameters& parameters, const ParameterMismatch& mismatch = {});

  [[nodiscard]] const RobotInfo& info() const override { return info_; }
  void inverse_kinematics(const PoseVector& x, ActuatorVector& q) const noexcept override;
  void inverse_jacobian(const PoseVector& x, InverseJacobian& J) const noexcept override;
  void inverse_jacobian_derivative(const PoseVector& x, const PoseVector& xd, InverseJacobian& Jd) const noexcept override;
  void dynamics(const PoseVector& x, const PoseVector& xd, OperationalDynamics& out) const noexcept override;
  // J_m once for both.
  void jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                             OperationalDynamics& out) const noexcept override;
  void wrench_to_operational(const PoseVector& x, const Wrench& w, PoseVector& tau_ext) const noexcept override;
  [[nodiscard]] Eigen::Vector3d tool_position(const PoseVector& x) const noexcept override;
  void pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d& angles, PoseVector& x) const noexcept override;
  [[nodiscard]] double kinetic_energy(const PoseVector& x, const PoseVector& xd) const noexcept override;
  [[nodiscard]] double potential_energy(const PoseVector& x) const noexcept override;

  // ---- ARROW-specific, for the controller (x may be the 5-vector or X_PM's 4 leading values) ----
  void parallel_module_jacobian(const PoseVector& x, ArrowJm& Jm) const noexcept;                    // eq. 13
  void parallel_module_jacobian_derivative(const PoseVector& x, const PoseVector& xd, ArrowJm& Jm_dot) const noexcept;
  void parallel_module_jacobian_pinv(const PoseVector& x, ArrowJmPinv& Jm_star) const noexcept;      // eq. 14
  // Eq. 13 literally: J_qPM (diagonal, returned as a vector) and J_XPM from the vectors L, μ, n, m.
  void parallel_module_jacobian_factors(const PoseVector& x, ArrowPmForces& Jq_diagonal,
                                        ArrowJm& Jx) const noexcept;
  void parallel_module_dynamics(const PoseVector& x, const PoseVector& xd, ArrowParallelModuleDynamics& out) const noexcept;
  // Eq. 24: the two turntable torques for a table acceleration θ̈x (gravity cancelled by the springs).
  [[nodiscard]] Eigen::Vector2d turntable_torques(double theta_x_ddot) const noexcept;
  [[nodiscard]] double turntable_inertia() const { return turntable_inertia_; }  // I_T, eq. 23

  void chain_states(const PoseVector& x, ArrowChainStates& chains) const noexcept;
  [[nodiscard]] ArrowSingularityMargins singularity_margins(const PoseVector& x) const noexcept;

  // Effective (mismatched) parameters and the lumped platform cluster of eq. 17-19.
  [[nodiscard]] const ArrowParameters& parameters() const { return params_; }
  [[nodiscard]] double platform_cluster_mass() const { return platform_mass_; }         // m_P, eq. 18
  [[nodiscard]] const Eigen::Vector2d& platform_cluster_com() const { return com_; }    // (b, b_y)
  [[nodiscard]] double platform_cluster_inertia() const { return platform_inertia_; }   // I_pzz, eq. 19

 private:
  struct ChainScalars;  // intermediate values of eq. 3-7 for one chain
  // cos and sin of the platform's θz, computed once for all six chains of a pose.
  struct PlatformTurn {
    double cos_z, sin_z;
    explicit PlatformTurn(double theta_z) noexcept : cos_z(std::cos(theta_z)), sin_z(std::sin(theta_z)) {}
  };
  void chain_scalars(const PoseVector& x, const PlatformTurn& turn, int i, ChainScalars& s) const noexcept;
  static void inverse_jacobian_of(const ArrowJm& Jm, InverseJacobian& J) noexcept;
  void dynamics_with(const PoseVector& x, const PoseVector& xd, const ArrowJm& Jm, OperationalDynamics& out) const noexcept;
  void compute_workspace();

  ArrowParameters params_;
  RobotInfo info_;
  ArrowPmForces actuator_masses_;   // m_as, m_as, m_ap, m_ap, m_as, m_as (eq. 16)
  double platform_mass_ = 0.0;      // m_P
  Eigen::Vector2d com_ = Eigen::Vector2d::Zero();  // cluster CoM in the platform frame (x = b of eq. 17)
  double platform_inertia_ = 0.0;   // I_pzz
  double turntable_inertia_ = 0.0;  // I_T
};

}  // namespace hil::robots
