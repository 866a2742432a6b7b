#include "hil/controller/arrow_pid.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <sstream>
#include <utility>

namespace hil::controller {

namespace {

void require_size(const ActuatorVector& v, int n, const char* field, const std::string& origin) {
  if (v.size() != n) {
    std::ostringstream os;
    os << origin << ": field '" << field << "' has " << v.size() << " entries, expected one per actuator (" << n
       << ")";
    throw GainsError(os.str());
  }
}

void require_finite_nonnegative(const ActuatorVector& v, const char* field, const std::string& origin,
                                const robots::RobotInfo& info, bool strictly_positive) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const bool ok = std::isfinite(v[i]) && (strictly_positive ? v[i] > 0.0 : v[i] >= 0.0);
    if (!ok) {
      std::ostringstream os;
      os << origin << ": field '" << field << "' for actuator " << info.actuator_names[static_cast<size_t>(i)]
         << " is " << v[i] << ", expected a finite number " << (strictly_positive ? "> 0" : ">= 0");
      throw GainsError(os.str());
    }
  }
}

}  // namespace

void validate(const ArrowPidGains& g, const robots::RobotInfo& info, const std::string& origin) {
  const int n = info.actuators;
  require_size(g.kp, n, "kp", origin);
  require_size(g.ki, n, "ki", origin);
  require_size(g.kd, n, "kd", origin);
  require_size(g.k_awp, n, "k_awp", origin);
  require_finite_nonnegative(g.kp, "kp", origin, info, true);
  require_finite_nonnegative(g.ki, "ki", origin, info, false);
  require_finite_nonnegative(g.kd, "kd", origin, info, false);
  require_finite_nonnegative(g.k_awp, "k_awp", origin, info, false);
  if (!(std::isfinite(g.sample_period_s) && g.sample_period_s >= 0.0)) {
    throw GainsError(origin + ": field 'sample_period_s' must be >= 0 (0: the robot's period)");
  }
  const double ts = g.sample_period_s > 0.0 ? g.sample_period_s : info.period_s;
  for (int i = 0; i < n; ++i) {
    // The back-calculation of eq. 45 uses the previous sample's excess: under saturation the
    // integral obeys Γ_I(k) ≈ (1 − g) Γ_I(k−1) + const, which diverges past g = 2, where g is
    // K_I T_s K_AWP as eq. 45 is printed, K_AWP read per sample.
    const bool per_sample = g.k_awp_reading == ArrowPidGains::AntiWindupReading::per_sample;
    const double loop_gain = per_sample ? g.k_awp[i] : g.ki[i] * ts * g.k_awp[i];
    if (loop_gain >= 2.0) {
      std::ostringstream os;
      os << origin << ": fields 'ki' and 'k_awp' for actuator " << info.actuator_names[static_cast<size_t>(i)]
         << " give a back-calculation gain " << (per_sample ? "K_AWP (read per sample)" : "K_I T_s K_AWP") << " = "
         << loop_gain << ", expected < 2 (the anti-windup loop diverges otherwise; < 1 avoids sign flips)";
      throw GainsError(os.str());
    }
  }
}

ArrowPidLaw::ArrowPidLaw(const robots::Robot& nominal, ArrowPidGains gains, std::string origin)
    : nominal_(nominal), gains_(std::move(gains)) {
  validate(gains_, nominal_.info(), origin);
  period_ = gains_.sample_period_s > 0.0 ? gains_.sample_period_s : nominal_.info().period_s;
  velocity_ = VelocityEstimator(period_, gains_.velocity_filter_cutoff_hz);
}

std::unique_ptr<LawState> ArrowPidLaw::make_state() const {
  auto s = std::make_unique<State>();
  const int n = nominal_.info().actuators;
  const int dof = nominal_.info().dof;
  s->owner = this;
  s->velocity.previous_q.setZero(n);
  s->velocity.velocity.setZero(n);
  s->integral.setZero(n);
  s->saturation_excess.setZero(n);
  s->error.setZero(n);
  s->error_rate.setZero(n);
  s->feedforward.setZero(n);
  s->unsaturated.setZero(n);
  s->projector.setIdentity(n, n);
  (void)dof;
  return s;
}

void ArrowPidLaw::reset(LawState& state) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  velocity_.reset(s.velocity);
  s.integral.setZero();
  s.saturation_excess.setZero();
}

void ArrowPidLaw::compute(State& s, const Measurement& m, const Reference& r) const noexcept {
  InverseJacobian J;
  nominal_.inverse_jacobian(r.x, J);  // J_m at the desired pose
  range_projector(J, s.projector);
  const ActuatorMatrix& R = s.projector;

  const ActuatorVector& v = velocity_.update(s.velocity, m.q);
  s.error.noalias() = R * (r.q - m.q);        // eq. 36-38
  s.error_rate.noalias() = R * (r.qd - v);

  // eq. 43-45: integrate the regularised error, back-calculate the previous excess, regularise.
  const ActuatorVector increment =
      gains_.k_awp_reading == ArrowPidGains::AntiWindupReading::per_sample
          ? ActuatorVector(period_ * gains_.ki.cwiseProduct(s.error) + gains_.k_awp.cwiseProduct(s.saturation_excess))
          : ActuatorVector(period_ * gains_.ki.cwiseProduct(s.error + gains_.k_awp.cwiseProduct(s.saturation_excess)));
  const ActuatorVector integral = s.integral + increment;
  s.integral.noalias() = R * integral;

  const ActuatorVector pid =
      gains_.kp.cwiseProduct(s.error) + s.integral + gains_.kd.cwiseProduct(s.error_rate);
  s.unsaturated.noalias() = R * pid;  // eq. 39-41

  if (gains_.feedforward) {
    const PoseVector no_external = PoseVector::Zero(r.x.size());
    robots::inverse_dynamics(nominal_, r.x, r.xd, r.xdd, no_external, s.feedforward);  // eq. 46 (22, 24)
    s.unsaturated += s.feedforward;
  } else {
    s.feedforward.setZero();
  }
}

Command ArrowPidLaw::step(LawState& state, const Measurement& m, const Reference& r) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  compute(s, m, r);
  Command c;
  c.saturated_actuators = saturate(s.unsaturated, nominal_.info().force_limit, c.force);
  s.saturation_excess = c.force - s.unsaturated;  // ΔΓ of eq. 45, used at the next sample
  return c;
}

// Bumpless hand-over by back-calculating the integral from the applied command. After
// compute(), U = R (K_P q̃ + Γ_I + K_D q̃̇) + Γ_ff with U and Γ_ff in range(R). Replacing
// Γ_I by Γ_I + R (Γ_applied − U) changes the output to U + R (Γ_applied − U) = R Γ_applied: the
// command this law would have sent for this sample is the applied one (less any antagonistic
// part, which moves nothing). Γ_I stays regularised (in range(R)), filters and previous errors
// have advanced on the same samples, so the next step differs from Γ_applied only by one
// sample's change in reference and measurement.
Command ArrowPidLaw::track(LawState& state, const Measurement& m, const Reference& r,
                           const ActuatorVector& applied) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  compute(s, m, r);
  const ActuatorVector correction = applied - s.unsaturated;
  s.integral.noalias() += s.projector * correction;
  s.unsaturated.noalias() += s.projector * correction;
  Command c;
  c.saturated_actuators = saturate(s.unsaturated, nominal_.info().force_limit, c.force);
  s.saturation_excess = c.force - s.unsaturated;
  return c;
}

// Γ_I^Reg per actuator (N), then ‖ΔΓ‖∞ (how far the last output was beyond the limits) and
// ‖Γ_ff‖∞ (size of the feedforward).
void ArrowPidLaw::diagnostics(const LawState& state, Diagnostics& out) const noexcept {
  assert(state.owner == this);
  const auto& s = static_cast<const State&>(state);
  const Eigen::Index n = std::min<Eigen::Index>(s.integral.size(), kMaxDiagnostics - 2);
  out.resize(n + 2);
  out.head(n) = s.integral.head(n);
  out[n] = s.saturation_excess.size() > 0 ? s.saturation_excess.cwiseAbs().maxCoeff() : 0.0;
  out[n + 1] = s.feedforward.size() > 0 ? s.feedforward.cwiseAbs().maxCoeff() : 0.0;
}

std::vector<std::string> ArrowPidLaw::diagnostic_names() const {
  std::vector<std::string> names;
  const int n = std::min(nominal_.info().actuators, kMaxDiagnostics - 2);
  for (int i = 0; i < n; ++i) names.push_back("GammaI" + std::to_string(i + 1));
  names.emplace_back("excess_max");
  names.emplace_back("feedforward_max");
  return names;
}

}  // namespace hil::controller
