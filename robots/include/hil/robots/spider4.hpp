#pragma once
// SPIDER4: redundantly actuated 3T–2R machining PKM (Escorcia-Hernández, Chemori, Aguilar-Sierra,
// "Adaptive RISE Feedback Control for Robotized Machining With PKMs", IEEE TCST 2023).
//
// Four rotary motors on the fixed base drive a delta-like 3T positioning device through rear arms
// and parallelogram forearms (4 actuators for 3 DOF); a serial 2-axis wrist (φ, ψ) on the
// traveling plate orients the spindle.
//
// Frames and conventions (see robots/spider4/README.md for the geometry choices):
//   - base frame O-x_o y_o z_o: z_o is the delta's axis, horizontal, pointing from the base towards
//     the plate; y_o points up, so gravity is g = [0 g 0] in eq. 3 (force = M_p (N̈ + g));
//   - operational x = [x_n, y_n, z_n, φ, ψ]: traveling-plate centre ^oN_N (m) and wrist angles (rad);
//   - actuators q = [q1..q4, φ, ψ] (rad); ϕ and ψ are the same in both spaces (sec. II-A);
//   - chain i: base pivot A_i = R_b·x_i, x_i = [cos α_i, sin α_i, 0]; rear arm direction
//     u_i = cos q_i x_i + sin q_i z_o (the angle convention under which eq. 1's D_i, E_i, F_i are
//     exact); elbow B_i = A_i + L u_i; plate joint C_i = N + R_p x_i (the plate never rotates).
//
// Every function below is analytic and allocation-free; none throws. Construction validates.

#include "hil/robots/robot.hpp"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>

namespace hil::robots {

// Everything that defines a SPIDER4, in SI units. Defaults are the shipped values of
// robots/spider4/spider4.yaml; "Table I" marks the paper's values, the rest are our choices.
struct Spider4Parameters {
  // --- Table I -------------------------------------------------------------------------------
  double rear_arm_length = 0.535;         // L (m)
  double forearm_length = 1.100;          // l (m)
  double base_radius = 0.4;               // R_b (m): motor pivots A_i lie on this circle
  double plate_radius = 0.260;            // R_p (m): forearm joints C_i on the plate
  double spindle_offset = 1.135;          // S_offset (m): ψ axis → tool tip ^oS_S
  double wrist_offset = 0.198375;         // A_offset (m): plate centre ^oN_N → ψ axis
  double plate_mass = 22.76;              // m_na (kg)
  double rear_arm_mass = 17.6;            // m_ra (kg)
  double forearm_mass = 4.64;             // m_fa (kg), both parallelogram bars of one chain
  double rear_arm_inertia = 1.69;         // I_arm (kg·m²), about the motor axis
  double actuator_inertia = 0.00223;      // I_act (kg·m²), motor side (datasheet value)
  double spindle_motor_mass = 3.2;        // m_s (kg)
  double psi_motor_mass = 5.1;            // m_ψ (kg)
  double phi_motor_mass = 11.2;           // m_ϕ (kg)

  // --- Stated in the text ----------------------------------------------------------------------
  double gravity = 9.81;                  // g (m/s²), eq. 3
  double gear_ratio = 22.0;               // 1:22 gearhead of the TPMA110S (sec. IV-A); I_act is
                                          // reflected to the joint as I_act·ratio². Set 1 to use
                                          // Table I's I_act literally as the joint-side inertia.
  double period_s = 0.0004;               // 2.5 kHz control loop (sec. IV-A)
  double parallel_torque_limit = 3100.0;  // peak torque of each base motor (N·m, sec. IV-A)
  double phi_torque_limit = 200.0;        // STOBBER ϕ motor peak torque (N·m)
  double psi_torque_limit = 27.0;         // HARMONIC DRIVE ψ motor peak torque (N·m)

  // --- Our geometric / inertial choices (the paper omits them) -----------------------------------
  std::array<double, 4> chain_angles = {-2.356194490192345, -0.7853981633974483, 0.7853981633974483,
                                        2.356194490192345};  // α_i (rad): chains 1,2 low, 3,4 high
  double rear_arm_com_distance = 0.2675;  // L_c (m): L/2, since I_arm ≈ m_ra L²/3 (uniform bar)
  double phi_axis_inertia = 0.80;         // I_ϕ (kg·m²): everything the ϕ motor turns, about its axis
  double psi_axis_inertia = 0.25;         // I_ψ (kg·m²): spindle and holder about the ψ axis

  // Box of operational coordinates (x, y, z, φ, ψ) the planner and plant check.
  std::array<Interval, 5> workspace = {Interval{-0.20, 0.20}, Interval{-0.20, 0.20}, Interval{1.05, 1.40},
                                       Interval{-1.5707963267948966, 1.5707963267948966},
                                       Interval{-0.5235987755982988, 0.5235987755982988}};
};

// Reads and validates a SPIDER4 parameter file. Throws std::runtime_error naming the file, the
// field (and its line when known) and what was expected.
Spider4Parameters load_spider4_parameters(const std::string& yaml_path);

// Throws std::invalid_argument naming the first field that is not physically meaningful.
void validate_spider4_parameters(const Spider4Parameters& p, const std::string& source = "Spider4Parameters");

using Spider4ChainVector = Eigen::Vector4d;                     // one value per parallel motor
using Spider4ChainMatrix = Eigen::Matrix4d;                     // parallel motors × parallel motors
using Spider4ParallelJacobian = Eigen::Matrix<double, 4, 3>;    // q̇ = J_p Ṅ (inverse Jacobian)
using Spider4PseudoInverseJacobian = Eigen::Matrix<double, 3, 4>;  // H = J_p⁺: Ṅ = H q̇ (eq. 8)

// Terms of the joint-space IDM of the positioning device, eq. 9 (friction f excluded):
//   Γ = M(q) q̈ + C(q, q̇) q̇ + G(q).
struct Spider4JointDynamics {
  Spider4ChainMatrix mass;      // M = I_act + I_rfa + Hᵀ M_p H
  Spider4ChainMatrix coriolis;  // C = Hᵀ M_p Ḣ
  Spider4ChainVector gravity;   // G = Hᵀ M_p g + G_rfa(q)
};

// The model with its parameters frozen at construction (nominal values plus any mismatch).
class Spider4 final : public Robot {
 public:
  // The branch of eq. 1 used: q_i = 2 atan((−D_i + Δ_i^½)/(F_i − E_i)) ("knee out": the elbow B_i
  // lies radially outside the base circle; the other sign folds the rear arm across the axis).
  static constexpr double kAssemblyBranch = +1.0;

  Spider4(const Spider4Parameters& nominal, const ParameterMismatch& mismatch);

  [[nodiscard]] const RobotInfo& info() const noexcept override { return info_; }
  // Nominal parameters with mass/inertia scales applied (attachment offsets are in the geometry).
  [[nodiscard]] const Spider4Parameters& parameters() const noexcept { return params_; }
  [[nodiscard]] const Eigen::Vector3d& base_pivot(int chain) const noexcept { return base_pivot_[chain]; }
  [[nodiscard]] const Eigen::Vector3d& plate_joint_offset(int chain) const noexcept { return plate_offset_[chain]; }
  [[nodiscard]] const Eigen::Vector3d& chain_direction(int chain) const noexcept { return radial_[chain]; }

  // --- Robot interface ---------------------------------------------------------------------------
  void inverse_kinematics(const PoseVector& x, ActuatorVector& q) const noexcept override;
  void inverse_jacobian(const PoseVector& x, InverseJacobian& J) const noexcept override;
  void inverse_jacobian_derivative(const PoseVector& x, const PoseVector& xd, InverseJacobian& Jd) const noexcept override;
  void dynamics(const PoseVector& x, const PoseVector& xd, OperationalDynamics& out) const noexcept override;
  // One solution of eq. 1 for both.
  void jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                             OperationalDynamics& out) const noexcept override;
  void wrench_to_operational(const PoseVector& x, const Wrench& w, PoseVector& tau_ext) const noexcept override;
  [[nodiscard]] Eigen::Vector3d tool_position(const PoseVector& x) const noexcept override;
  void pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d& angles, PoseVector& x) const noexcept override;
  [[nodiscard]] double kinetic_energy(const PoseVector& x, const PoseVector& xd) const noexcept override;
  [[nodiscard]] double potential_energy(const PoseVector& x) const noexcept override;
  // I_act·ratio² on each of the four chains (eq. 5, 7); the wrist axes have no rotor term.
  void rotor_inertia(ActuatorVector& rotor) const override;

  // --- Positioning device (the 4 parallel motors), from the plate position N ----------------------
  // Eq. 1; NaN where the plate is out of reach (Δ_i < 0).
  void plate_inverse_kinematics(const Eigen::Vector3d& plate, Spider4ChainVector& q) const noexcept;
  // Elbow B_i = A_i + L u_i(q_i), for checks against the closure |C_i − B_i| = l.
  [[nodiscard]] Eigen::Vector3d elbow_position(int chain, double q) const noexcept;
  [[nodiscard]] Eigen::Vector3d plate_joint_position(int chain, const Eigen::Vector3d& plate) const noexcept;
  void parallel_inverse_jacobian(const Eigen::Vector3d& plate, Spider4ParallelJacobian& Jp) const noexcept;
  void parallel_inverse_jacobian_derivative(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                            Spider4ParallelJacobian& Jpd) const noexcept;
  // H of eq. 3 and 8: the pseudo-inverse (J_pᵀ J_p)⁻¹ J_pᵀ, so that Ṅ = H q̇ and N̈ = H q̈ + Ḣ q̇.
  void pseudo_inverse_jacobian(const Eigen::Vector3d& plate, Spider4PseudoInverseJacobian& H) const noexcept;
  void pseudo_inverse_jacobian_derivative(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                          Spider4PseudoInverseJacobian& Hd) const noexcept;
  // Eq. 9 terms evaluated at the plate pose/velocity (q = IKM(N), q̇ = J_p Ṅ), as the paper does.
  void joint_space_dynamics(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                            Spider4JointDynamics& out) const noexcept;
  // Eq. 2-9 summed: Γ = Γ_na + Γ_rfa + Γ_act for a plate motion (N, Ṅ, N̈).
  void joint_space_torque(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                          const Eigen::Vector3d& plate_acceleration, Spider4ChainVector& torque) const noexcept;
  // R_H of eq. 55 written as the 4×4 projector H⁺H = J_p H onto the torques that move the plate;
  // Γ* = R_H Γ (eq. 56) removes the antagonistic (internal) part.
  void null_space_projector(const Eigen::Vector3d& plate, Spider4ChainMatrix& R_H) const noexcept;

  // Joint-side inertia of chain i: I_act·ratio² + I_arm + L² m_fa/2 (eq. 5, 7).
  [[nodiscard]] double chain_inertia() const noexcept { return chain_inertia_; }
  // M_p of eq. 4: m_na + m_ϕ + m_ψ + m_s + 4 m_fa/2.
  [[nodiscard]] double plate_equivalent_mass() const noexcept { return plate_mass_; }

 private:
  struct ChainState;  // per-chain kinematic quantities at one plate position
  void chain_states(const Eigen::Vector3d& plate, std::array<ChainState, 4>& chains) const noexcept;
  // The parallel inverse Jacobian's rows (q̇_i = s_i·Ṅ / a_i) and their time derivative, from the chain states.
  void jacobian_of(const std::array<ChainState, 4>& chains, Spider4ParallelJacobian& Jp) const noexcept;
  void jacobian_derivative_of(const std::array<ChainState, 4>& chains, const Eigen::Vector3d& plate_velocity,
                              Spider4ParallelJacobian& Jpd) const noexcept;
  void rear_arm_gravity(const Spider4ChainVector& q, Spider4ChainVector& G) const noexcept;
  void inverse_jacobian_of(const std::array<ChainState, 4>& chains, InverseJacobian& J) const noexcept;
  void dynamics_of(const std::array<ChainState, 4>& chains, const Eigen::Vector3d& plate_velocity,
                   OperationalDynamics& out) const noexcept;

  Spider4Parameters params_;
  RobotInfo info_;
  std::array<Eigen::Vector3d, 4> base_pivot_;    // A_i
  std::array<Eigen::Vector3d, 4> plate_offset_;  // C_i − N
  std::array<Eigen::Vector3d, 4> radial_;        // x_i
  std::array<double, 4> gravity_moment_;         // m_rfa,i = (m_ra L_c + m_fa L/2) sin α_i, eq. 6
  double chain_inertia_ = 0.0;
  double plate_mass_ = 0.0;
};

std::unique_ptr<Robot> make_spider4(const Spider4Parameters& parameters, const ParameterMismatch& mismatch);

}  // namespace hil::robots
