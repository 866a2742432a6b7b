#pragma once
// Building blocks shared by the laws: velocity from encoder positions, the range-space
// projector of the redundant actuation, and saturation. All real-time safe.

#include "hil/controller/law.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <numbers>

namespace hil::controller {

// Velocity from positions: a backward difference at the sampling period followed by a
// first-order low-pass, i.e. the backward-Euler discretisation of s / (τ s + 1):
//   v(k) = a v(k-1) + (1 - a) (q(k) - q(k-1)) / T_s,   a = τ / (τ + T_s),   τ = 1 / (2π f_c).
// f_c <= 0 gives a = 0, the plain backward difference of eq. 35 (Saied et al.). The first
// sample only seeds q(k-1) and returns zero velocity.
class VelocityEstimator {
 public:
  VelocityEstimator() = default;
  VelocityEstimator(double sample_period_s, double cutoff_hz)
      : period_(sample_period_s),
        smoothing_(cutoff_hz > 0.0 ? (1.0 / (2.0 * std::numbers::pi * cutoff_hz)) /
                                         (1.0 / (2.0 * std::numbers::pi * cutoff_hz) + sample_period_s)
                                   : 0.0) {}

  struct State {
    ActuatorVector previous_q;
    ActuatorVector velocity;
    bool seeded = false;
  };

  [[nodiscard]] double smoothing() const noexcept { return smoothing_; }

  void reset(State& s) const noexcept { s.seeded = false; }

  const ActuatorVector& update(State& s, const ActuatorVector& q) const noexcept {
    if (!s.seeded) {
      s.previous_q = q;
      s.velocity.setZero(q.size());
      s.seeded = true;
      return s.velocity;
    }
    s.velocity = smoothing_ * s.velocity + ((1.0 - smoothing_) / period_) * (q - s.previous_q);
    s.previous_q = q;
    return s.velocity;
  }

 private:
  double period_ = 1.0;
  double smoothing_ = 0.0;
};

// Orthogonal projector onto the range of J (q̇ = J ẋ), evaluated at the desired pose:
//   R = J (Jᵀ J)⁻¹ Jᵀ.
// It is both R_V = J_m J_m⁺ (eq. 38) and R_Γ = (J_mᵀ)⁺ J_mᵀ (eq. 41) of Saied et al., which are
// equal, and the R_H of eq. 55 of Escorcia-Hernández et al. (read as Hᵀ (Hᵀ)⁺ = H⁺ H, the
// printed (H⁺)ᵀ Hᵀ being 3×3): with the plate Jacobian H = J_p⁺ it keeps exactly the actuator
// forces that produce an operational wrench and removes the antagonistic ones (null space of Jᵀ).
// J has full column rank inside the singularity-free workspace of both machines.
inline void range_projector(const InverseJacobian& J, ActuatorMatrix& R) noexcept {
  const robots::OperationalMatrix JtJ = J.transpose() * J;
  const Eigen::LDLT<robots::OperationalMatrix> JtJ_factor(JtJ);
  const InverseJacobian J_pinv_t = J * JtJ_factor.solve(robots::OperationalMatrix::Identity(J.cols(), J.cols()));
  R.noalias() = J_pinv_t * J.transpose();
}

// |Γ_i| <= limit_i; returns how many components were clipped.
inline int saturate(const ActuatorVector& unsaturated, const ActuatorVector& limit, ActuatorVector& out) noexcept {
  int clipped = 0;
  out.resize(unsaturated.size());
  for (Eigen::Index i = 0; i < unsaturated.size(); ++i) {
    const double v = unsaturated[i];
    if (v > limit[i]) {
      out[i] = limit[i];
      ++clipped;
    } else if (v < -limit[i]) {
      out[i] = -limit[i];
      ++clipped;
    } else {
      out[i] = v;
    }
  }
  return clipped;
}

}  // namespace hil::controller
