// SPIDER4 kinematics and simplified dynamics (Escorcia-Hernández et al., TCST 2023, sec. II).
//
// Dynamics. Hypotheses 1-2 of the paper give a model whose energies are
//   T = ½ M_p |Ṅ|² + ½ Σ_i I_i q̇_i² + ½ I_ϕ ϕ̇² + ½ I_ψ ψ̇²,   q̇ = J_p Ṅ,
//   V = M_p g y_n + Σ_i g m_rfa,i cos q_i            (m_rfa,i of eq. 6, including sin α_i),
// with I_i = I_act·ratio² + I_arm + L² m_fa/2. Lagrange's equations in x = [N, ϕ, ψ] give
//   (M_p I + J_pᵀ I J_p) N̈ + J_pᵀ I J̇_p Ṅ + M_p g e_y + J_pᵀ G_rfa = J_pᵀ Γ_p + τ_N,
// and since H J_p = I₃ this is J_pᵀ times eq. 9 (Γ = Γ_na + Γ_rfa + Γ_act with N̈ = H q̈ + Ḣ q̇):
// the paper's IDM and this operational form are the same model (README: "Dynamics").

#include "hil/robots/spider4.hpp"
#include "hil/robots/random.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace hil::robots {

namespace {

constexpr int kChains = 4;
constexpr int kDof = 5;
constexpr int kActuators = 6;

const Eigen::Vector3d kAxisZ(0.0, 0.0, 1.0);
const Eigen::Vector3d kUp(0.0, 1.0, 0.0);

// Tool direction t = Rz(ϕ) Ry(ψ) z_o of the ϕ-ψ head, and its partial derivatives.
struct ToolFrame {
  Eigen::Vector3d direction;
  Eigen::Vector3d d_phi;  // ∂t/∂ϕ
  Eigen::Vector3d d_psi;  // ∂t/∂ψ
  Eigen::Vector3d psi_axis;  // Rz(ϕ) y_o: the ψ axis after the ϕ rotation
};

ToolFrame tool_frame(double phi, double psi) {
  const double cf = std::cos(phi), sf = std::sin(phi), cp = std::cos(psi), sp = std::sin(psi);
  ToolFrame f;
  f.direction = Eigen::Vector3d(cf * sp, sf * sp, cp);
  f.d_phi = Eigen::Vector3d(-sf * sp, cf * sp, 0.0);
  f.d_psi = Eigen::Vector3d(cf * cp, sf * cp, -sp);
  f.psi_axis = Eigen::Vector3d(-sf, cf, 0.0);
  return f;
}

}  // namespace

struct Spider4::ChainState {
  double q = 0.0;
  Eigen::Vector3d arm;         // u_i = cos q x_i + sin q z_o
  Eigen::Vector3d arm_rate;    // u'_i = ∂u_i/∂q
  Eigen::Vector3d forearm;     // s_i = C_i − B_i
  double lever = 0.0;          // a_i = L s_i·u'_i: q̇_i = s_i·Ṅ / a_i
};

Spider4::Spider4(const Spider4Parameters& nominal, const ParameterMismatch& mismatch) : params_(nominal) {
  validate_spider4_parameters(nominal);
  if (!(mismatch.mass_scale > 0.0) || !(mismatch.inertia_scale > 0.0) || !(mismatch.geometry_offset_m >= 0.0)) {
    throw std::invalid_argument(
        "spider4: ParameterMismatch needs mass_scale > 0, inertia_scale > 0, geometry_offset_m >= 0");
  }
  Spider4Parameters& p = params_;
  p.plate_mass *= mismatch.mass_scale;
  p.rear_arm_mass *= mismatch.mass_scale;
  p.forearm_mass *= mismatch.mass_scale;
  p.spindle_motor_mass *= mismatch.mass_scale;
  p.psi_motor_mass *= mismatch.mass_scale;
  p.phi_motor_mass *= mismatch.mass_scale;
  p.rear_arm_inertia *= mismatch.inertia_scale;
  p.actuator_inertia *= mismatch.inertia_scale;
  p.phi_axis_inertia *= mismatch.inertia_scale;
  p.psi_axis_inertia *= mismatch.inertia_scale;

  RandomSource rng(mismatch.seed);
  const auto draw = [&]() {
    if (mismatch.geometry_offset_m == 0.0) return Eigen::Vector3d::Zero().eval();
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = mismatch.geometry_offset_m * rng.gaussian();
    return v;
  };
  for (int i = 0; i < kChains; ++i) {
    const double a = p.chain_angles[i];
    radial_[i] = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    base_pivot_[i] = p.base_radius * radial_[i] + draw();
    plate_offset_[i] = p.plate_radius * radial_[i] + draw();
    // Eq. 6: the rear arm and the half forearm at the elbow, heights L_c and L along u_i·y_o.
    gravity_moment_[i] =
        (p.rear_arm_mass * p.rear_arm_com_distance + 0.5 * p.forearm_mass * p.rear_arm_length) * std::sin(a);
  }
  // Eq. 5 and 7: joint-side inertia of one chain.
  chain_inertia_ = p.actuator_inertia * p.gear_ratio * p.gear_ratio + p.rear_arm_inertia +
                   0.5 * p.rear_arm_length * p.rear_arm_length * p.forearm_mass;
  // Eq. 4: plate, the three wrist motors and half of the four forearms.
  plate_mass_ = p.plate_mass + p.phi_motor_mass + p.psi_motor_mass + p.spindle_motor_mass + 2.0 * p.forearm_mass;

  info_.name = "spider4";
  info_.dof = kDof;
  info_.actuators = kActuators;
  info_.period_s = p.period_s;
  info_.pose_names = {"x", "y", "z", "phi", "psi"};
  info_.actuator_names = {"q1", "q2", "q3", "q4", "phi_motor", "psi_motor"};
  info_.pose_is_angle = {false, false, false, true, true};
  info_.actuator_is_angle = {true, true, true, true, true, true};
  info_.force_limit.resize(kActuators);
  info_.force_limit << p.parallel_torque_limit, p.parallel_torque_limit, p.parallel_torque_limit,
      p.parallel_torque_limit, p.phi_torque_limit, p.psi_torque_limit;
  info_.workspace.assign(p.workspace.begin(), p.workspace.end());
  info_.home.resize(kDof);
  for (int k = 0; k < kDof; ++k) info_.home[k] = 0.5 * (p.workspace[k].min + p.workspace[k].max);
  info_.cartesian_dims = 3;
}

void Spider4::chain_states(const Eigen::Vector3d& plate, std::array<ChainState, 4>& chains) const noexcept {
  const double L = params_.rear_arm_length;
  const double l = params_.forearm_length;
  for (int i = 0; i < kChains; ++i) {
    ChainState& c = chains[i];
    // Eq. 1 with C_i − A_i = N + (C_i − N) − A_i.
    const Eigen::Vector3d d = plate + plate_offset_[i] - base_pivot_[i];
    const double D = 2.0 * L * d.dot(kAxisZ);
    const double E = 2.0 * L * d.dot(radial_[i]);
    const double F = l * l - L * L - d.squaredNorm();
    const double delta = D * D + E * E - F * F;
    c.q = 2.0 * std::atan((-D + kAssemblyBranch * std::sqrt(delta)) / (F - E));
    const double cq = std::cos(c.q), sq = std::sin(c.q);
    c.arm = cq * radial_[i] + sq * kAxisZ;
    c.arm_rate = -sq * radial_[i] + cq * kAxisZ;
    c.forearm = d - L * c.arm;
    // Differentiating |C_i − B_i|² = l²: s_i·(Ṅ − L q̇_i u'_i) = 0.
    c.lever = L * c.forearm.dot(c.arm_rate);
  }
}

Eigen::Vector3d Spider4::elbow_position(int chain, double q) const noexcept {
  return base_pivot_[chain] + params_.rear_arm_length * (std::cos(q) * radial_[chain] + std::sin(q) * kAxisZ);
}

Eigen::Vector3d Spider4::plate_joint_position(int chain, const Eigen::Vector3d& plate) const noexcept {
  return plate + plate_offset_[chain];
}

void Spider4::plate_inverse_kinematics(const Eigen::Vector3d& plate, Spider4ChainVector& q) const noexcept {
  std::array<ChainState, 4> chains;
  chain_states(plate, chains);
  for (int i = 0; i < kChains; ++i) q[i] = chains[i].q;
}

void Spider4::jacobian_of(const std::array<ChainState, 4>& chains, Spider4ParallelJacobian& Jp) const noexcept {
  for (int i = 0; i < kChains; ++i) Jp.row(i) = chains[i].forearm.transpose() / chains[i].lever;
}

void Spider4::jacobian_derivative_of(const std::array<ChainState, 4>& chains, const Eigen::Vector3d& plate_velocity,
                                     Spider4ParallelJacobian& Jpd) const noexcept {
  const double L = params_.rear_arm_length;
  for (int i = 0; i < kChains; ++i) {
    const ChainState& c = chains[i];
    const double qd = c.forearm.dot(plate_velocity) / c.lever;
    // ṡ = Ṅ − L q̇ u', and u̇' = −q̇ u.
    const Eigen::Vector3d forearm_rate = plate_velocity - L * qd * c.arm_rate;
    const double lever_rate = L * (forearm_rate.dot(c.arm_rate) - qd * c.forearm.dot(c.arm));
    Jpd.row(i) = (forearm_rate / c.lever - c.forearm * (lever_rate / (c.lever * c.lever))).transpose();
  }
}

void Spider4::parallel_inverse_jacobian(const Eigen::Vector3d& plate, Spider4ParallelJacobian& Jp) const noexcept {
  std::array<ChainState, 4> chains;
  chain_states(plate, chains);
  jacobian_of(chains, Jp);
}

void Spider4::parallel_inverse_jacobian_derivative(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                                   Spider4ParallelJacobian& Jpd) const noexcept {
  std::array<ChainState, 4> chains;
  chain_states(plate, chains);
  jacobian_derivative_of(chains, plate_velocity, Jpd);
}

void Spider4::pseudo_inverse_jacobian(const Eigen::Vector3d& plate, Spider4PseudoInverseJacobian& H) const noexcept {
  Spider4ParallelJacobian Jp;
  parallel_inverse_jacobian(plate, Jp);
  const Eigen::Matrix3d JtJ = Jp.transpose() * Jp;
  H = JtJ.inverse() * Jp.transpose();
}

void Spider4::pseudo_inverse_jacobian_derivative(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                                 Spider4PseudoInverseJacobian& Hd) const noexcept {
  Spider4ParallelJacobian Jp, Jpd;
  parallel_inverse_jacobian(plate, Jp);
  parallel_inverse_jacobian_derivative(plate, plate_velocity, Jpd);
  const Eigen::Matrix3d JtJ_inv = (Jp.transpose() * Jp).inverse();
  const Spider4PseudoInverseJacobian H = JtJ_inv * Jp.transpose();
  // d/dt[(JᵀJ)⁻¹Jᵀ] = (JᵀJ)⁻¹ J̇ᵀ − (JᵀJ)⁻¹ (J̇ᵀJ + JᵀJ̇) (JᵀJ)⁻¹ Jᵀ.
  Hd = JtJ_inv * Jpd.transpose() - JtJ_inv * (Jpd.transpose() * Jp + Jp.transpose() * Jpd) * H;
}

void Spider4::rear_arm_gravity(const Spider4ChainVector& q, Spider4ChainVector& G) const noexcept {
  // ∂/∂q_i of V_rfa = g m_rfa,i cos q_i (rear-arm and half-forearm heights are ∝ cos q_i sin α_i
  // with eq. 1's angle convention). Eq. 5 prints +g M_rfa cos q; see README "Inconsistencies".
  for (int i = 0; i < kChains; ++i) G[i] = -params_.gravity * gravity_moment_[i] * std::sin(q[i]);
}

void Spider4::joint_space_dynamics(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                   Spider4JointDynamics& out) const noexcept {
  Spider4ParallelJacobian Jp;
  parallel_inverse_jacobian(plate, Jp);
  const Eigen::Matrix3d JtJ_inv = (Jp.transpose() * Jp).inverse();
  const Spider4PseudoInverseJacobian H = JtJ_inv * Jp.transpose();
  Spider4PseudoInverseJacobian Hd;
  pseudo_inverse_jacobian_derivative(plate, plate_velocity, Hd);
  Spider4ChainVector q;
  plate_inverse_kinematics(plate, q);
  Spider4ChainVector G_rfa;
  rear_arm_gravity(q, G_rfa);
  // Eq. 9, with M_p = plate_mass_·I₃ (eq. 4).
  out.mass = chain_inertia_ * Spider4ChainMatrix::Identity() + plate_mass_ * H.transpose() * H;
  out.coriolis = plate_mass_ * H.transpose() * Hd;
  out.gravity = plate_mass_ * params_.gravity * H.transpose() * kUp + G_rfa;
}

void Spider4::joint_space_torque(const Eigen::Vector3d& plate, const Eigen::Vector3d& plate_velocity,
                                 const Eigen::Vector3d& plate_acceleration, Spider4ChainVector& torque) const noexcept {
  Spider4ParallelJacobian Jp, Jpd;
  parallel_inverse_jacobian(plate, Jp);
  parallel_inverse_jacobian_derivative(plate, plate_velocity, Jpd);
  const Spider4ChainVector qd = Jp * plate_velocity;
  const Spider4ChainVector qdd = Jp * plate_acceleration + Jpd * plate_velocity;
  Spider4JointDynamics dyn;
  joint_space_dynamics(plate, plate_velocity, dyn);
  torque = dyn.mass * qdd + dyn.coriolis * qd + dyn.gravity;
}

void Spider4::null_space_projector(const Eigen::Vector3d& plate, Spider4ChainMatrix& R_H) const noexcept {
  Spider4ParallelJacobian Jp;
  parallel_inverse_jacobian(plate, Jp);
  R_H = Jp * (Jp.transpose() * Jp).inverse() * Jp.transpose();
}

// --- Robot interface ---------------------------------------------------------------------------

void Spider4::inverse_kinematics(const PoseVector& x, ActuatorVector& q) const noexcept {
  Spider4ChainVector qp;
  plate_inverse_kinematics(x.head<3>(), qp);
  q.resize(kActuators);
  q.head<4>() = qp;
  q[4] = x[3];
  q[5] = x[4];
}

void Spider4::inverse_jacobian(const PoseVector& x, InverseJacobian& J) const noexcept {
  std::array<ChainState, 4> chains;
  chain_states(x.head<3>(), chains);
  inverse_jacobian_of(chains, J);
}

void Spider4::inverse_jacobian_of(const std::array<ChainState, 4>& chains, InverseJacobian& J) const noexcept {
  Spider4ParallelJacobian Jp;
  jacobian_of(chains, Jp);
  J.setZero(kActuators, kDof);
  J.topLeftCorner<4, 3>() = Jp;
  J(4, 3) = 1.0;
  J(5, 4) = 1.0;
}

void Spider4::inverse_jacobian_derivative(const PoseVector& x, const PoseVector& xd, InverseJacobian& Jd) const noexcept {
  Spider4ParallelJacobian Jpd;
  parallel_inverse_jacobian_derivative(x.head<3>(), xd.head<3>(), Jpd);
  Jd.setZero(kActuators, kDof);
  Jd.topLeftCorner<4, 3>() = Jpd;
}

void Spider4::dynamics(const PoseVector& x, const PoseVector& xd, OperationalDynamics& out) const noexcept {
  // One solution of eq. 1 serves the Jacobian, its derivative and the joint angles (the plant
  // evaluates this 20 times a period: the chain states were most of its step).
  std::array<ChainState, 4> chains;
  chain_states(x.head<3>(), chains);
  dynamics_of(chains, xd.head<3>(), out);
}

void Spider4::jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                                    OperationalDynamics& out) const noexcept {
  std::array<ChainState, 4> chains;
  chain_states(x.head<3>(), chains);
  inverse_jacobian_of(chains, J);
  dynamics_of(chains, xd.head<3>(), out);
}

void Spider4::dynamics_of(const std::array<ChainState, 4>& chains, const Eigen::Vector3d& plate_velocity,
                          OperationalDynamics& out) const noexcept {
  Spider4ParallelJacobian Jp, Jpd;
  jacobian_of(chains, Jp);
  jacobian_derivative_of(chains, plate_velocity, Jpd);
  Spider4ChainVector q;
  for (int i = 0; i < kChains; ++i) q[i] = chains[i].q;
  Spider4ChainVector G_rfa;
  rear_arm_gravity(q, G_rfa);

  out.mass.setZero(kDof, kDof);
  out.mass.topLeftCorner<3, 3>() =
      plate_mass_ * Eigen::Matrix3d::Identity() + chain_inertia_ * Jp.transpose() * Jp;
  out.mass(3, 3) = params_.phi_axis_inertia;
  out.mass(4, 4) = params_.psi_axis_inertia;

  out.bias.setZero(kDof);
  out.bias.head<3>() = chain_inertia_ * Jp.transpose() * (Jpd * plate_velocity) +
                       plate_mass_ * params_.gravity * kUp + Jp.transpose() * G_rfa;
  // The wrist axes are decoupled rotors: their masses ride with the plate (eq. 4), so they add
  // neither gravity nor coupling terms.
}

void Spider4::wrench_to_operational(const PoseVector& x, const Wrench& w, PoseVector& tau_ext) const noexcept {
  const ToolFrame f = tool_frame(x[3], x[4]);
  const Eigen::Vector3d force = w.head<3>();
  const Eigen::Vector3d torque = w.tail<3>();
  // Transpose of the tool-tip twist Jacobian: v = Ṅ + S (∂t/∂ϕ ϕ̇ + ∂t/∂ψ ψ̇), ω = ϕ̇ z_o + ψ̇ Rz(ϕ) y_o.
  tau_ext.resize(kDof);
  tau_ext.head<3>() = force;
  tau_ext[3] = params_.spindle_offset * force.dot(f.d_phi) + torque.dot(kAxisZ);
  tau_ext[4] = params_.spindle_offset * force.dot(f.d_psi) + torque.dot(f.psi_axis);
}

Eigen::Vector3d Spider4::tool_position(const PoseVector& x) const noexcept {
  const ToolFrame f = tool_frame(x[3], x[4]);
  // ^oS_S = ^oN_N + A_offset z_o (the ψ axis sits on the ϕ axis) + S_offset t.
  return x.head<3>() + params_.wrist_offset * kAxisZ + params_.spindle_offset * f.direction;
}

void Spider4::pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d& angles, PoseVector& x) const noexcept {
  const ToolFrame f = tool_frame(angles[0], angles[1]);
  x.resize(kDof);
  x.head<3>() = p - params_.wrist_offset * kAxisZ - params_.spindle_offset * f.direction;
  x[3] = angles[0];
  x[4] = angles[1];
}

void Spider4::rotor_inertia(ActuatorVector& rotor) const {
  rotor = ActuatorVector::Zero(info_.actuators);
  rotor.head<4>().setConstant(params_.actuator_inertia * params_.gear_ratio * params_.gear_ratio);
}

double Spider4::kinetic_energy(const PoseVector& x, const PoseVector& xd) const noexcept {
  Spider4ParallelJacobian Jp;
  parallel_inverse_jacobian(x.head<3>(), Jp);
  const Eigen::Vector3d plate_velocity = xd.head<3>();
  const Spider4ChainVector qd = Jp * plate_velocity;
  return 0.5 * plate_mass_ * plate_velocity.squaredNorm() + 0.5 * chain_inertia_ * qd.squaredNorm() +
         0.5 * params_.phi_axis_inertia * xd[3] * xd[3] + 0.5 * params_.psi_axis_inertia * xd[4] * xd[4];
}

double Spider4::potential_energy(const PoseVector& x) const noexcept {
  Spider4ChainVector q;
  plate_inverse_kinematics(x.head<3>(), q);
  double v = plate_mass_ * params_.gravity * x[1];
  for (int i = 0; i < kChains; ++i) v += params_.gravity * gravity_moment_[i] * std::cos(q[i]);
  return v;
}

std::unique_ptr<Robot> make_spider4(const Spider4Parameters& parameters, const ParameterMismatch& mismatch) {
  return std::make_unique<Spider4>(parameters, mismatch);
}

}  // namespace hil::robots
