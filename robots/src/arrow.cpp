// ARROW kinematics and dynamics (Saied et al. 2019, sec. 2.2-2.3). See arrow.hpp for the
// coordinates and robots/arrow/README.md for the geometry and how the dynamics relate to eq. 16-21.

#include "hil/robots/arrow.hpp"
#include "hil/robots/random.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace hil::robots {

namespace {

const Eigen::Vector3d kEx = Eigen::Vector3d::UnitX();
const Eigen::Vector3d kEz = Eigen::Vector3d::UnitZ();

ArrowParameters apply_mismatch(ArrowParameters p, const ParameterMismatch& mm) {
  if (!(mm.mass_scale > 0.0) || !(mm.inertia_scale > 0.0) || !(mm.geometry_offset_m >= 0.0) ||
      !std::isfinite(mm.mass_scale) || !std::isfinite(mm.inertia_scale) || !std::isfinite(mm.geometry_offset_m)) {
    std::ostringstream os;
    os << "arrow: parameter mismatch needs mass_scale > 0, inertia_scale > 0, geometry_offset_m >= 0 (got "
       << mm.mass_scale << ", " << mm.inertia_scale << ", " << mm.geometry_offset_m << ")";
    throw std::invalid_argument(os.str());
  }
  p.simple_cart_mass_kg *= mm.mass_scale;
  p.parallelogram_cart_mass_kg *= mm.mass_scale;
  p.simple_arm_linear_mass_kg_per_m *= mm.mass_scale;
  p.parallelogram_arm_linear_mass_kg_per_m *= mm.mass_scale;
  p.platform_mass_kg *= mm.mass_scale;
  p.platform_inertia_kgm2 *= mm.inertia_scale;
  p.turntable_actuator_inertia_kgm2 *= mm.inertia_scale;
  p.turntable_total_inertia_kgm2 *= mm.inertia_scale;
  for (ArrowChain& c : p.chains) c.arm_mass_kg *= mm.mass_scale;
  if (mm.geometry_offset_m > 0.0) {
    RandomSource gauss(mm.seed);
    // Attachment points: the slider joint A_i (its y_i, z_i; x is the measured q_i) and the
    // platform joint PD_i^plat. Arm lengths and link offsets are machined parts and stay nominal.
    for (ArrowChain& c : p.chains) {
      c.track_y_m += mm.geometry_offset_m * gauss.gaussian();
      c.track_z_m += mm.geometry_offset_m * gauss.gaussian();
      for (int k = 0; k < 3; ++k) c.platform_point_m[k] += mm.geometry_offset_m * gauss.gaussian();
    }
  }
  return p;
}

}  // namespace

double ArrowSingularityMargins::min() const { return std::min({eq27, eq30, eq32, eq33, eq34}); }

// Intermediate values of eq. 3-7 for one chain.
struct ArrowRobot::ChainScalars {
  double ex = 0, ey = 0;  // (R PD_i)_x, (R PD_i)_y
  double xd = 0, yd = 0, zd = 0;  // D_i (eq. 3)
  double h = 0;   // z_i − z_di: height of A_i above the plane of B_i C_i D_i
  double w = 0;   // |A_i† B_i| = sqrt(L_i² − h²) (eq. 5)
  double a = 0;   // |A_i† C_i| = w + r_i (eq. 5)
  double dy = 0;  // y_i − y_di
  double u = 0;   // |q_i − x_di| = sqrt(|A_i†D_i|² − dy²) (eq. 7)
  double q = 0;
};

void ArrowRobot::chain_scalars(const PoseVector& x, const PlatformTurn& turn, int i, ChainScalars& s) const noexcept {
  const ArrowChain& ch = params_.chains[static_cast<std::size_t>(i)];
  const double c = turn.cos_z;
  const double sn = turn.sin_z;
  const Eigen::Vector3d& pd = ch.platform_point_m;
  s.ex = c * pd.x() - sn * pd.y();
  s.ey = sn * pd.x() + c * pd.y();
  s.xd = x[0] + s.ex;
  s.yd = x[1] + s.ey;
  s.zd = x[2] + pd.z();
  s.h = ch.track_z_m - s.zd;
  s.w = std::sqrt(ch.arm_length_m * ch.arm_length_m - s.h * s.h);
  s.a = s.w + ch.r_m;
  const double ad2 = s.a * s.a + ch.r_prime_m * ch.r_prime_m;  // |A_i†D_i|², eq. 4
  s.dy = ch.track_y_m - s.yd;
  s.u = std::sqrt(ad2 - s.dy * s.dy);
  s.q = s.xd + ch.branch * s.u;  // eq. 7
}

ArrowRobot::ArrowRobot(const ArrowParameters& parameters, const ParameterMismatch& mismatch)
    : params_(apply_mismatch(parameters, mismatch)) {
  const ArrowParameters& p = params_;
  // Eq. 16: carts plus half of their arm (assumption 2).
  for (int i = 0; i < kArrowChains; ++i) {
    const bool parallelogram = (i == 2 || i == 3);
    const double cart = parallelogram ? p.parallelogram_cart_mass_kg : p.simple_cart_mass_kg;
    actuator_masses_[i] = cart + 0.5 * p.chains[static_cast<std::size_t>(i)].arm_mass_kg;
  }

  // Eq. 18-19: the platform cluster is the platform body plus the other arm halves, lumped at
  // the B_i of the home pose and carried rigidly by the platform (the paper's approximation).
  const Eigen::Vector2d home_xy(0.0, p.workspace_center_y_m);
  PoseVector home(kArrowDof);
  home << 0.0, p.workspace_center_y_m, 0.0, 0.0, 0.0;
  ArrowChainStates states;
  chain_states(home, states);
  platform_mass_ = p.platform_mass_kg;
  Eigen::Vector2d first_moment = p.platform_mass_kg * p.platform_body_com_m;
  // I_platform is given about the TCP axis; the point masses add m·d² about the same axis.
  platform_inertia_ = p.platform_inertia_kgm2;
  for (int i = 0; i < kArrowChains; ++i) {
    const double half = 0.5 * p.chains[static_cast<std::size_t>(i)].arm_mass_kg;
    const Eigen::Vector2d b_rel = states[static_cast<std::size_t>(i)].B.head<2>() - home_xy;
    if (!b_rel.allFinite()) {
      throw std::invalid_argument("arrow: chain " + std::to_string(i + 1) +
                                  " cannot reach the workspace centre (0, y0, 0): check the geometry");
    }
    platform_mass_ += half;
    first_moment += half * b_rel;
    platform_inertia_ += half * b_rel.squaredNorm();
  }
  com_ = first_moment / platform_mass_;
  // Eq. 23: I_T = 2 I_act + I_txx; Table 1 gives the total I_T directly.
  turntable_inertia_ = p.turntable_total_inertia_kgm2;

  info_.name = "arrow";
  info_.dof = kArrowDof;
  info_.actuators = kArrowActuators;
  info_.period_s = p.period_s;
  info_.pose_names = {"x", "y", "z", "theta_z", "theta_x"};
  info_.actuator_names = {"q1", "q2", "q3", "q4", "q5", "q6", "turntable_1", "turntable_2"};
  info_.pose_is_angle = {false, false, false, true, true};
  info_.actuator_is_angle = {false, false, false, false, false, false, true, true};
  info_.force_limit.resize(kArrowActuators);
  info_.force_limit.head<6>().setConstant(p.linear_force_limit_n);
  info_.force_limit.tail<2>().setConstant(p.turntable_torque_limit_nm);
  info_.cartesian_dims = 3;
  compute_workspace();
}

// Eq. 25 bounds y, z, θz, θx directly and x only through |q_i| ≤ stroke. Since q_i − x does
// not depend on x (eq. 3, 7), the largest x interval valid for every (y, z, θz) of the box is
// [−stroke − min f, stroke − max f] with f_i(y, z, θz) = q_i − x. The extremes are found on a
// grid that includes the box corners, then the interval is shrunk by 1 mm for what lies
// between grid points (f is smooth: its curvature × (grid step)² is below 0.1 mm).
void ArrowRobot::compute_workspace() {
  const ArrowParameters& p = params_;
  const double y0 = p.workspace_center_y_m;
  constexpr int ny = 21, nz = 21, nt = 31;
  double f_min = std::numeric_limits<double>::infinity();
  double f_max = -std::numeric_limits<double>::infinity();
  PoseVector x(kArrowDof);
  ChainScalars s;
  for (int iy = 0; iy < ny; ++iy) {
    for (int iz = 0; iz < nz; ++iz) {
      for (int it = 0; it < nt; ++it) {
        x << 0.0, y0 - p.y_half_range_m + 2.0 * p.y_half_range_m * iy / (ny - 1),
            -p.z_half_range_m + 2.0 * p.z_half_range_m * iz / (nz - 1),
            -p.theta_z_limit_rad + 2.0 * p.theta_z_limit_rad * it / (nt - 1), 0.0;
        const PlatformTurn turn(x[3]);
        for (int i = 0; i < kArrowChains; ++i) {
          chain_scalars(x, turn, i, s);
          if (!std::isfinite(s.q) || !(s.w > 0.0) || !(s.u > 0.0)) {
            std::ostringstream os;
            os << "arrow: chain " << (i + 1) << " cannot reach y = " << x[1] << ", z = " << x[2]
               << ", theta_z = " << x[3] << " of the eq. 25 workspace (arm too short for the geometry)";
            throw std::invalid_argument(os.str());
          }
          f_min = std::min(f_min, s.q);
          f_max = std::max(f_max, s.q);
        }
      }
    }
  }
  constexpr double kGridMargin = 1e-3;
  const Interval x_range{-p.actuator_stroke_m - f_min + kGridMargin, p.actuator_stroke_m - f_max - kGridMargin};
  if (!(x_range.max > x_range.min)) {
    std::ostringstream os;
    os << "arrow: with the actuator stroke ±" << p.actuator_stroke_m << " m the arms leave no x range (q_i − x spans ["
       << f_min << ", " << f_max << "] m)";
    throw std::invalid_argument(os.str());
  }
  info_.workspace = {x_range,
                     {y0 - p.y_half_range_m, y0 + p.y_half_range_m},
                     {-p.z_half_range_m, p.z_half_range_m},
                     {-p.theta_z_limit_rad, p.theta_z_limit_rad},
                     {-p.theta_x_limit_rad, p.theta_x_limit_rad}};
  info_.home.resize(kArrowDof);
  info_.home << 0.5 * (x_range.min + x_range.max), y0, 0.0, 0.0, 0.0;
}

void ArrowRobot::inverse_kinematics(const PoseVector& x, ActuatorVector& q) const noexcept {
  const PlatformTurn turn(x[3]);  // θz, the same for every chain
  q.resize(kArrowActuators);
  ChainScalars s;
  for (int i = 0; i < kArrowChains; ++i) {
    chain_scalars(x, turn, i, s);
    q[i] = s.q;  // eq. 7
  }
  q[6] = x[4];   // eq. 8
  q[7] = -x[4];
}

void ArrowRobot::parallel_module_jacobian(const PoseVector& x, ArrowJm& Jm) const noexcept {
  const PlatformTurn turn(x[3]);  // θz, the same for every chain
  // Eq. 13 reduced with L_i = w u_i − h e_z, n_i = a u_i − h e_z, μ_i = u_i × e_z, for which
  // e_zᵀ(L_i×μ_i) = −w and e_zᵀ(n_i×μ_i) = −a; equivalently ∂q_i/∂X of eq. 7.
  ChainScalars s;
  for (int i = 0; i < kArrowChains; ++i) {
    chain_scalars(x, turn, i, s);
    const double sign = params_.chains[static_cast<std::size_t>(i)].branch;
    const double k_y = sign * s.dy / s.u;              // m_y / m_x
    const double k_z = sign * s.a * s.h / (s.u * s.w);  // (n×μ)_z m_z / ((L×μ)_z m_x)
    Jm(i, 0) = 1.0;
    Jm(i, 1) = k_y;
    Jm(i, 2) = k_z;
    Jm(i, 3) = -s.ey + k_y * s.ex;                     // −e_zᵀ(m_i × R PD_i) / m_x
  }
}

void ArrowRobot::parallel_module_jacobian_derivative(const PoseVector& x, const PoseVector& xd,
                                                     ArrowJm& Jm_dot) const noexcept {
  const PlatformTurn turn(x[3]);  // θz, the same for every chain
  ChainScalars s;
  const double theta_dot = xd[3];
  for (int i = 0; i < kArrowChains; ++i) {
    chain_scalars(x, turn, i, s);
    const ArrowChain& ch = params_.chains[static_cast<std::size_t>(i)];
    const double sign = ch.branch;
    // Time derivatives of the chain scalars along ẋ.
    const double yd_dot = xd[1] + s.ex * theta_dot;
    const double dy_dot = -yd_dot;
    const double h_dot = -xd[2];
    const double w_dot = -s.h * h_dot / s.w;
    const double a_dot = w_dot;
    const double u_dot = (s.a * a_dot - s.dy * dy_dot) / s.u;
    const double k_y = sign * s.dy / s.u;
    const double k_y_dot = sign * (dy_dot * s.u - s.dy * u_dot) / (s.u * s.u);
    const double uw = s.u * s.w;
    const double k_z_dot =
        sign * ((a_dot * s.h + s.a * h_dot) / uw - s.a * s.h * (u_dot * s.w + s.u * w_dot) / (uw * uw));
    Jm_dot(i, 0) = 0.0;
    Jm_dot(i, 1) = k_y_dot;
    Jm_dot(i, 2) = k_z_dot;
    Jm_dot(i, 3) = -s.ex * theta_dot + k_y_dot * s.ex - k_y * s.ey * theta_dot;
  }
}

void ArrowRobot::parallel_module_jacobian_pinv(const PoseVector& x, ArrowJmPinv& Jm_star) const noexcept {
  ArrowJm Jm;
  parallel_module_jacobian(x, Jm);
  // Eq. 14 with J_m of full column rank: J_m* = (J_mᵀ J_m)⁻¹ J_mᵀ.
  const Eigen::Matrix4d JtJ = Jm.transpose() * Jm;
  Jm_star = JtJ.ldlt().solve(Jm.transpose());
}

void ArrowRobot::inverse_jacobian(const PoseVector& x, InverseJacobian& J) const noexcept {
  ArrowJm Jm;
  parallel_module_jacobian(x, Jm);
  inverse_jacobian_of(Jm, J);
}

void ArrowRobot::inverse_jacobian_of(const ArrowJm& Jm, InverseJacobian& J) noexcept {
  J.setZero(kArrowActuators, kArrowDof);
  J.topLeftCorner<6, 4>() = Jm;
  J(6, 4) = 1.0;   // eq. 15
  J(7, 4) = -1.0;
}

void ArrowRobot::inverse_jacobian_derivative(const PoseVector& x, const PoseVector& xd, InverseJacobian& Jd) const noexcept {
  ArrowJm Jm_dot;
  parallel_module_jacobian_derivative(x, xd, Jm_dot);
  Jd.setZero(kArrowActuators, kArrowDof);
  Jd.topLeftCorner<6, 4>() = Jm_dot;
}

void ArrowRobot::chain_states(const PoseVector& x, ArrowChainStates& chains) const noexcept {
  const PlatformTurn turn(x[3]);  // θz, the same for every chain
  ChainScalars s;
  for (int i = 0; i < kArrowChains; ++i) {
    chain_scalars(x, turn, i, s);
    const ArrowChain& ch = params_.chains[static_cast<std::size_t>(i)];
    ArrowChainState& st = chains[static_cast<std::size_t>(i)];
    st.A = Eigen::Vector3d(s.q, ch.track_y_m, ch.track_z_m);
    st.A_dagger = Eigen::Vector3d(s.q, ch.track_y_m, s.zd);
    st.D = Eigen::Vector3d(s.xd, s.yd, s.zd);
    st.PD = Eigen::Vector3d(s.ex, s.ey, ch.platform_point_m.z());
    // A_i†D_i = a u + side r' (e_z × u) = |A_i†D_i| Rot_z(side β) u with tan β = r'/a (eq. 4).
    const Eigen::Vector2d v = (st.D - st.A_dagger).head<2>();
    const double beta = ch.offset_side * std::atan2(ch.r_prime_m, s.a);
    const double cb = std::cos(beta);
    const double sb = std::sin(beta);
    const Eigen::Vector2d u2 = Eigen::Vector2d(cb * v.x() + sb * v.y(), -sb * v.x() + cb * v.y()) / v.norm();
    const Eigen::Vector3d unit(u2.x(), u2.y(), 0.0);
    st.C = st.A_dagger + s.a * unit;
    st.B = st.A_dagger + s.w * unit;
    st.L = st.B - st.A;
    st.mu = unit.cross(kEz);
    st.n = st.C - st.A;
    st.m = st.D - st.A;
  }
}

void ArrowRobot::parallel_module_jacobian_factors(const PoseVector& x, ArrowPmForces& Jq_diagonal,
                                                  ArrowJm& Jx) const noexcept {
  ArrowChainStates st;
  chain_states(x, st);
  for (int i = 0; i < kArrowChains; ++i) {
    const ArrowChainState& c = st[static_cast<std::size_t>(i)];
    const double L_mu = kEz.dot(c.L.cross(c.mu));
    const double n_mu = kEz.dot(c.n.cross(c.mu));
    Jq_diagonal[i] = c.m.x() * L_mu;                 // eq. 13, J_qPM
    Jx(i, 0) = L_mu * c.m.x();                       // eq. 13, J_XPM
    Jx(i, 1) = L_mu * c.m.y();
    Jx(i, 2) = n_mu * c.m.z();
    // PD_i^plat taken in the base frame (R PD_i^plat): the print's platform-frame vector is
    // only right at θz = 0.
    Jx(i, 3) = -L_mu * kEz.dot(c.m.cross(c.PD));
  }
}

ArrowSingularityMargins ArrowRobot::singularity_margins(const PoseVector& x) const noexcept {
  ArrowChainStates st;
  chain_states(x, st);
  std::array<double, kArrowChains> L_mu{}, n_mu{}, m_x{}, L_z{};
  for (std::size_t i = 0; i < st.size(); ++i) {
    const ArrowChainState& c = st[i];
    L_mu[i] = std::abs(kEz.dot(c.L.cross(c.mu))) / c.L.norm();
    n_mu[i] = std::abs(kEz.dot(c.n.cross(c.mu))) / c.n.norm();
    m_x[i] = std::abs(c.m.x()) / c.m.norm();
    L_z[i] = std::abs(c.L.z()) / c.L.norm();
  }
  ArrowSingularityMargins out;
  // Eq. 27 (the leading "h" of the print is garbled and left out).
  const Eigen::Vector3d& m3 = st[2].m;
  const Eigen::Vector3d& m4 = st[3].m;
  const double m34 = std::abs(m3.x() * m4.y() - m3.y() * m4.x()) / (m3.head<2>().norm() * m4.head<2>().norm());
  out.eq27 = m34 * L_mu[2] * L_mu[3];
  out.eq30 = std::min(*std::min_element(m_x.begin(), m_x.end()), *std::min_element(L_mu.begin(), L_mu.end()));
  const Eigen::Vector3d rc = st[2].D - st[0].D;  // r_c = D_1 D_3
  const auto m_rc = [&](const Eigen::Vector3d& m) { return std::abs(kEz.dot(m.cross(rc))) / (m.norm() * rc.norm()); };
  out.eq32 = std::min(std::max(L_mu[2], L_mu[3]), std::max(m_rc(m3), m_rc(m4)));
  out.eq33 = std::max(L_mu[0] * m_x[0], L_mu[4] * m_x[4]);
  out.eq34 = std::max(std::min({L_mu[0], n_mu[4], L_z[4]}), std::min({L_mu[4], n_mu[0], L_z[0]}));
  return out;
}

void ArrowRobot::parallel_module_dynamics(const PoseVector& x, const PoseVector& xd,
                                          ArrowParallelModuleDynamics& out) const noexcept {
  const double c = std::cos(x[3]);
  const double sn = std::sin(x[3]);
  const double theta_dot = xd[3];
  const double mP = platform_mass_;
  // Cluster centre of mass relative to P in the base frame; the paper's b is com_.x() with
  // com_.y() = 0, for which the entries below reduce to eq. 17.
  const double gx = c * com_.x() - sn * com_.y();
  const double gy = sn * com_.x() + c * com_.y();
  out.actuator_masses = actuator_masses_;
  out.platform_mass.setZero();
  out.platform_mass.diagonal() << mP, mP, mP, platform_inertia_;
  out.platform_mass(0, 3) = out.platform_mass(3, 0) = -mP * gy;  // −b m_P sin θz
  out.platform_mass(1, 3) = out.platform_mass(3, 1) = mP * gx;   //  b m_P cos θz
  // Λ_c Ẋ is the centripetal force −m_P ω² (CoM offset). The print's Λ_c lacks the θ̇z factor
  // (its product with Ẋ would be a momentum, not a force, and would do work).
  out.coriolis.setZero();
  out.coriolis(0, 3) = -mP * gx * theta_dot;  // −b m_P cos θz θ̇z
  out.coriolis(1, 3) = -mP * gy * theta_dot;  // −b m_P sin θz θ̇z
  out.gravity_force << 0.0, 0.0, -mP * params_.gravity_mps2, 0.0;
  parallel_module_jacobian(x, out.Jm);
  parallel_module_jacobian_derivative(x, xd, out.Jm_dot);
  const ArrowJm MaJm = out.actuator_masses.asDiagonal() * out.Jm;
  out.mass = out.platform_mass + out.Jm.transpose() * MaJm;
  // Eq. 21.
  const Eigen::LLT<Eigen::Matrix4d> mass_llt(out.mass);
  out.H = mass_llt.solve(out.Jm.transpose());
  out.Lambda = out.H * out.actuator_masses.asDiagonal() * out.Jm_dot + mass_llt.solve(out.coriolis);
  out.A_G = mass_llt.solve(out.gravity_force);
}

void ArrowRobot::dynamics(const PoseVector& x, const PoseVector& xd, OperationalDynamics& out) const noexcept {
  // M ẍ + h = Jᵀ Γ + τ_ext with, for the parallel module (eq. 16-17 with q̈ = J_m Ẍ + J̇_m Ẋ),
  //   M = M_P + J_mᵀ M_a J_m,  h = J_mᵀ M_a J̇_m Ẋ + Λ_c Ẋ − m_P g,
  // and for the turntable (eq. 23-24) I_T θ̈x = Γ_T1 − Γ_T2. This is Lagrange's equation for
  // T = ½ q̇ᵀ M_a q̇ + ½ ẊᵀM_P Ẋ + ½ I_T θ̇x², V = m_P g z, so energy balances exactly.
  ArrowJm Jm;
  parallel_module_jacobian(x, Jm);
  dynamics_with(x, xd, Jm, out);
}

void ArrowRobot::jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                                       OperationalDynamics& out) const noexcept {
  ArrowJm Jm;
  parallel_module_jacobian(x, Jm);
  inverse_jacobian_of(Jm, J);
  dynamics_with(x, xd, Jm, out);
}

void ArrowRobot::dynamics_with(const PoseVector& x, const PoseVector& xd, const ArrowJm& Jm,
                               OperationalDynamics& out) const noexcept {
  const PlatformTurn turn(x[3]);
  const double c = turn.cos_z;
  const double sn = turn.sin_z;
  const double theta_dot = xd[3];
  const double mP = platform_mass_;
  const double gx = c * com_.x() - sn * com_.y();
  const double gy = sn * com_.x() + c * com_.y();
  ArrowJm Jm_dot;
  parallel_module_jacobian_derivative(x, xd, Jm_dot);
  const ArrowPmVector xd_pm = xd.head<4>();
  const ArrowJm MaJm = actuator_masses_.asDiagonal() * Jm;
  const ArrowPmForces Ma_Jdot_xd = actuator_masses_.cwiseProduct(Jm_dot * xd_pm);

  out.mass.setZero(kArrowDof, kArrowDof);
  out.mass.topLeftCorner<4, 4>() = Jm.transpose() * MaJm;
  out.mass(0, 0) += mP;
  out.mass(1, 1) += mP;
  out.mass(2, 2) += mP;
  out.mass(3, 3) += platform_inertia_;
  out.mass(0, 3) -= mP * gy;
  out.mass(3, 0) -= mP * gy;
  out.mass(1, 3) += mP * gx;
  out.mass(3, 1) += mP * gx;
  out.mass(4, 4) = turntable_inertia_;

  out.bias.setZero(kArrowDof);
  out.bias.head<4>() = Jm.transpose() * Ma_Jdot_xd;
  out.bias[0] -= mP * gx * theta_dot * theta_dot;
  out.bias[1] -= mP * gy * theta_dot * theta_dot;
  out.bias[2] += mP * params_.gravity_mps2;
}

void ArrowRobot::wrench_to_operational(const PoseVector& x, const Wrench& w, PoseVector& tau_ext) const noexcept {
  // w = (F, N) acts on the platform at the tool tip; the platform's angular velocity is θ̇z e_z
  // (the mechanism reacts the other torque components without work). The reaction (−F, −N)
  // acts on the workpiece at the same point, which turns with θ̇x about the turntable axis
  // through P0 = (0, y0, 0) along e_x. τ_ext is the virtual-work dual of ẋ for both.
  const Eigen::Vector3d F = w.head<3>();
  const Eigen::Vector3d N = w.tail<3>();
  const double c = std::cos(x[3]);
  const double sn = std::sin(x[3]);
  const Eigen::Vector3d& t = params_.spindle_offset_m;
  const Eigen::Vector3d lever(c * t.x() - sn * t.y(), sn * t.x() + c * t.y(), t.z());  // R t
  const Eigen::Vector3d tip = x.head<3>() + lever;
  const Eigen::Vector3d from_axis = tip - Eigen::Vector3d(0.0, params_.workspace_center_y_m, 0.0);
  tau_ext.resize(kArrowDof);
  tau_ext.head<3>() = F;
  tau_ext[3] = N.z() + kEz.dot(lever.cross(F));
  tau_ext[4] = -(N.x() + kEx.dot(from_axis.cross(F)));
}

Eigen::Vector3d ArrowRobot::tool_position(const PoseVector& x) const noexcept {
  const double c = std::cos(x[3]);
  const double sn = std::sin(x[3]);
  const Eigen::Vector3d& t = params_.spindle_offset_m;
  return Eigen::Vector3d(x[0] + c * t.x() - sn * t.y(), x[1] + sn * t.x() + c * t.y(), x[2] + t.z());
}

void ArrowRobot::pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d& angles, PoseVector& x) const noexcept {
  const double c = std::cos(angles[0]);
  const double sn = std::sin(angles[0]);
  const Eigen::Vector3d& t = params_.spindle_offset_m;
  x.resize(kArrowDof);
  x << p.x() - (c * t.x() - sn * t.y()), p.y() - (sn * t.x() + c * t.y()), p.z() - t.z(), angles[0], angles[1];
}

double ArrowRobot::kinetic_energy(const PoseVector& x, const PoseVector& xd) const noexcept {
  ArrowJm Jm;
  parallel_module_jacobian(x, Jm);
  const ArrowPmVector xd_pm = xd.head<4>();
  const ArrowPmForces qd = Jm * xd_pm;
  const double c = std::cos(x[3]);
  const double sn = std::sin(x[3]);
  const double gx = c * com_.x() - sn * com_.y();
  const double gy = sn * com_.x() + c * com_.y();
  const double th = xd[3];
  // Platform cluster with its CoM at P + g and I_pzz about the TCP:
  // T_P = ½ m_P |v_P|² + m_P θ̇ v_P·(e_z × g) + ½ I_pzz θ̇²  (= ½ ẊᵀM_P Ẋ of eq. 17).
  const double v2 = xd[0] * xd[0] + xd[1] * xd[1] + xd[2] * xd[2];
  const double platform = 0.5 * platform_mass_ * v2 + platform_mass_ * th * (-gy * xd[0] + gx * xd[1]) +
                          0.5 * platform_inertia_ * th * th;
  const double actuators = 0.5 * qd.dot(actuator_masses_.cwiseProduct(qd));
  const double turntable = 0.5 * turntable_inertia_ * xd[4] * xd[4];
  return platform + actuators + turntable;
}

double ArrowRobot::potential_energy(const PoseVector& x) const noexcept {
  // Carts and their arm halves move horizontally; the turntable's springs cancel gravity (sec. 2.2.3).
  return platform_mass_ * params_.gravity_mps2 * x[2];
}

Eigen::Vector2d ArrowRobot::turntable_torques(double theta_x_ddot) const noexcept {
  const double g1 = 0.5 * turntable_inertia_ * theta_x_ddot;  // eq. 24
  return {g1, -g1};
}

std::unique_ptr<Robot> make_arrow(const ArrowParameters& parameters, const ParameterMismatch& mismatch) {
  return std::make_unique<ArrowRobot>(parameters, mismatch);
}

}  // namespace hil::robots
