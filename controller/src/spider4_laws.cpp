#include "hil/controller/spider4_laws.hpp"

#include "hil/robots/spider4.hpp"

#include <array>
#include <cassert>
#include <cmath>
#include <sstream>
#include <utility>

namespace hil::controller {

namespace {

void check_gain(const ActuatorVector& v, int n, const char* field, const std::string& origin,
                const robots::RobotInfo& info, const std::array<bool, robots::kMaxActuators>& used_by,
                bool used_value, bool strictly_positive) {
  if (v.size() != n) {
    std::ostringstream os;
    os << origin << ": field '" << field << "' has " << v.size() << " entries, expected " << n;
    throw GainsError(os.str());
  }
  for (int i = 0; i < n; ++i) {
    if (used_by[static_cast<size_t>(i)] != used_value) continue;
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

void validate(const Spider4Gains& g, const robots::RobotInfo& info, const std::string& origin) {
  const int n = info.actuators;
  int positioning = 0;
  for (int i = 0; i < n; ++i) positioning += g.positioning[static_cast<size_t>(i)] ? 1 : 0;
  if (positioning == 0) throw GainsError(origin + ": no actuator is assigned to the positioning group");
  if (g.feedback == Spider4Feedback::pid) {
    check_gain(g.kp, n, "kp", origin, info, g.positioning, true, true);
    check_gain(g.ki, n, "ki", origin, info, g.positioning, true, false);
    check_gain(g.kd, n, "kd", origin, info, g.positioning, true, false);
    if (g.adaptive) throw GainsError(origin + ": adaptive gains (eq. 17-19) apply to the RISE laws only");
  } else {
    check_gain(g.lambda1, n, "lambda1", origin, info, g.positioning, true, true);
    check_gain(g.beta, n, "beta", origin, info, g.positioning, true, false);
    check_gain(g.ks_bar, n, g.adaptive ? "ks_bar" : "ks", origin, info, g.positioning, true, false);
    check_gain(g.ks_min, n, g.adaptive ? "k2" : "ks", origin, info, g.positioning, true, false);
    check_gain(g.lambda2_bar, n, g.adaptive ? "lambda2_bar" : "lambda2", origin, info, g.positioning, true, false);
    check_gain(g.lambda2_min, n, g.adaptive ? "k3" : "lambda2", origin, info, g.positioning, true, true);
  }
  check_gain(g.wrist_kp, n, "wrist.kp", origin, info, g.positioning, false, true);
  check_gain(g.wrist_kd, n, "wrist.kd", origin, info, g.positioning, false, false);
  if (!(std::isfinite(g.transfer_time_constant_s) && g.transfer_time_constant_s > 0.0)) {
    throw GainsError(origin + ": field 'wrist.transfer_time_constant_s' must be a finite number > 0");
  }
  if (!(std::isfinite(g.sample_period_s) && g.sample_period_s >= 0.0)) {
    throw GainsError(origin + ": field 'sample_period_s' must be >= 0 (0: the robot's period)");
  }
}

Spider4Law::Spider4Law(const robots::Robot& nominal, Spider4Gains gains, std::string law_name, std::string origin)
    : nominal_(nominal), gains_(std::move(gains)), name_(std::move(law_name)) {
  validate(gains_, nominal_.info(), origin);
  period_ = gains_.sample_period_s > 0.0 ? gains_.sample_period_s : nominal_.info().period_s;
  offset_decay_ = std::exp(-period_ / gains_.transfer_time_constant_s);
  spider4_ = dynamic_cast<const robots::Spider4*>(&nominal_);
  if (spider4_ != nullptr) {
    for (int i = 0; i < 4; ++i) {
      if (!gains_.positioning[static_cast<size_t>(i)]) {
        throw GainsError(origin + ": actuators 0-3 of SPIDER4 are the positioning motors; field "
                                  "'positioning.actuators' must list them");
      }
    }
  }
  velocity_ = VelocityEstimator(period_, gains_.velocity_filter_cutoff_hz);
}

std::unique_ptr<LawState> Spider4Law::make_state() const {
  auto s = std::make_unique<State>();
  const int n = nominal_.info().actuators;
  s->owner = this;
  s->velocity.previous_q.setZero(n);
  s->velocity.velocity.setZero(n);
  for (ActuatorVector* v : {&s->e1, &s->e1_rate, &s->e2, &s->e2_initial, &s->e2_previous, &s->r, &s->integral,
                            &s->eta, &s->wrist_offset, &s->feedforward, &s->unsaturated}) {
    v->setZero(n);
  }
  s->ks.setZero(n);
  s->lambda2.setZero(n);
  if (gains_.feedback == Spider4Feedback::rise) {
    s->ks = gains_.ks_min;
    s->lambda2 = gains_.lambda2_min;
  }
  s->projector.setIdentity(n, n);
  return s;
}

void Spider4Law::reset(LawState& state) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  velocity_.reset(s.velocity);
  s.integral.setZero();
  s.eta.setZero();
  s.wrist_offset.setZero();
  s.started = false;
}

void Spider4Law::compute(State& s, const Measurement& m, const Reference& r) const noexcept {
  const int n = static_cast<int>(m.q.size());
  const ActuatorVector& v = velocity_.update(s.velocity, m.q);
  s.e1 = r.q - m.q;                                   // eq. 11
  s.e1_rate = r.qd - v;
  s.e2_previous = s.e2;
  ActuatorVector fb(n);
  for (int i = 0; i < n; ++i) {
    const double e1 = s.e1[i];
    const double e1_rate = s.e1_rate[i];
    if (!gains_.positioning[static_cast<size_t>(i)]) {
      s.e2[i] = 0.0;
      s.wrist_offset[i] *= offset_decay_;
      fb[i] = gains_.wrist_kp[i] * e1 + gains_.wrist_kd[i] * e1_rate + s.wrist_offset[i];
      continue;
    }
    if (gains_.feedback == Spider4Feedback::pid) {
      s.e2[i] = 0.0;
      s.integral[i] += period_ * gains_.ki[i] * e1;
      fb[i] = gains_.kp[i] * e1 + s.integral[i] + gains_.kd[i] * e1_rate;
      continue;
    }
    const double e2 = e1_rate + gains_.lambda1[i] * e1;  // eq. 12
    s.e2[i] = e2;
    if (!s.started) s.e2_initial[i] = e2;
    s.eta[i] += period_ * (std::tanh(e2) - s.eta[i]);                      // eq. 19
    s.ks[i] = gains_.ks_bar[i] * std::abs(s.eta[i]) + gains_.ks_min[i];            // eq. 17
    s.lambda2[i] = gains_.lambda2_bar[i] * std::abs(s.eta[i]) + gains_.lambda2_min[i];  // eq. 18
    const double sign = e2 > 0.0 ? 1.0 : (e2 < 0.0 ? -1.0 : 0.0);
    s.integral[i] += period_ * ((s.ks[i] + 1.0) * s.lambda2[i] * e2 + gains_.beta[i] * sign);  // eq. 16
    fb[i] = (s.ks[i] + 1.0) * (e2 - s.e2_initial[i]) + s.integral[i];
    // eq. 13, for inspection: r = ė2 + Λ2 e2.
    s.r[i] = (s.started ? (e2 - s.e2_previous[i]) / period_ : 0.0) + s.lambda2[i] * e2;
  }
  s.started = true;

  if (gains_.feedforward) {
    const PoseVector no_external = PoseVector::Zero(r.x.size());
    robots::inverse_dynamics(nominal_, r.x, r.xd, r.xdd, no_external, s.feedforward);
    if (spider4_ != nullptr) {
      // eq. 15 on the positioning motors with the paper's joint-space IDM (eq. 9) at the desired
      // plate motion; the wrist keeps the minimum-norm share of the full model.
      robots::Spider4JointDynamics dyn;
      const Eigen::Vector3d plate = r.x.head<3>();
      const Eigen::Vector3d plate_velocity = r.xd.head<3>();
      spider4_->joint_space_dynamics(plate, plate_velocity, dyn);
      s.feedforward.head<4>() = dyn.mass * r.qdd.head<4>() + dyn.coriolis * r.qd.head<4>() + dyn.gravity;
    }
    fb += s.feedforward;
  } else {
    s.feedforward.setZero();
  }

  InverseJacobian J;
  nominal_.inverse_jacobian(r.x, J);  // at the desired pose, as eq. 55 asks
  range_projector(J, s.projector);
  s.unsaturated.noalias() = s.projector * fb;  // eq. 56
}

Command Spider4Law::step(LawState& state, const Measurement& m, const Reference& r) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  compute(s, m, r);
  Command c;
  c.saturated_actuators = saturate(s.unsaturated, nominal_.info().force_limit, c.force);
  return c;
}

// Bumpless hand-over. After compute(), U = R_H (Γ_fb + Γ_FF). Adding R_H Δ, Δ = Γ_applied − U,
// to the integral state (ν for RISE, K_I ∫e1 for PID) of each positioning motor and to the
// hand-over offset of each wrist motor makes the output U + R_H R_H Δ = R_H Γ_applied (R_H is a
// projector, U already in its range): for this sample the law would have sent the applied
// command, less its antagonistic part. Only R_H Δ, as ARROW's law does: an owner whose command
// has an antagonistic part would otherwise grow the integral along it by that much every
// sample, invisibly while it is projected out, until R_H turns with the pose and lets it out
// (±44,000 N·m after 6.7 s behind a user's controller, then 17-37 mm after the hand-back). η, K_s, Λ2, e2(0), the velocity filter and e2 of the
// previous sample advance exactly as when owning, so nothing else jumps at take-over; the wrist
// offset then fades with transfer_time_constant_s.
Command Spider4Law::track(LawState& state, const Measurement& m, const Reference& r,
                          const ActuatorVector& applied) const noexcept {
  assert(state.owner == this);
  auto& s = static_cast<State&>(state);
  compute(s, m, r);
  const ActuatorVector difference = applied - s.unsaturated;
  ActuatorVector moving;
  moving.noalias() = s.projector * difference;
  const Eigen::Index n = applied.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double delta = moving[i];
    if (gains_.positioning[static_cast<size_t>(i)]) {
      s.integral[i] += delta;
    } else {
      s.wrist_offset[i] += delta;
    }
  }
  s.unsaturated.noalias() = s.projector * applied;
  Command c;
  c.saturated_actuators = saturate(s.unsaturated, nominal_.info().force_limit, c.force);
  return c;
}

// Positioning motors only (the paper's four), in motor order:
//   RISE family: K_s(1..4), Λ2(1..4) (eq. 17-18; constant for RISE / RISE FF), η(1..4) (eq. 19),
//                ν(1..4) (the integral of eq. 16, N·m).
//   PID family:  K_I ∫e1 (1..4) (N·m), Γ_FF(1..4) (eq. 15, zero for PID), e1(1..4) (rad).
void Spider4Law::diagnostics(const LawState& state, Diagnostics& out) const noexcept {
  assert(state.owner == this);
  const auto& s = static_cast<const State&>(state);
  const bool rise = gains_.feedback == Spider4Feedback::rise;
  const std::array<const ActuatorVector*, 4> groups =
      rise ? std::array<const ActuatorVector*, 4>{&s.ks, &s.lambda2, &s.eta, &s.integral}
           : std::array<const ActuatorVector*, 4>{&s.integral, &s.feedforward, &s.e1, nullptr};
  std::array<double, kMaxDiagnostics> values{};
  Eigen::Index count = 0;
  for (const ActuatorVector* group : groups) {
    if (group == nullptr) continue;
    for (Eigen::Index i = 0; i < group->size(); ++i) {
      if (!gains_.positioning[static_cast<std::size_t>(i)] || count >= kMaxDiagnostics) continue;
      values[static_cast<std::size_t>(count++)] = (*group)[i];
    }
  }
  out.resize(count);
  for (Eigen::Index i = 0; i < count; ++i) out[i] = values[static_cast<std::size_t>(i)];
}

std::vector<std::string> Spider4Law::diagnostic_names() const {
  const bool rise = gains_.feedback == Spider4Feedback::rise;
  const std::vector<std::string> groups =
      rise ? std::vector<std::string>{"Ks", "Lambda2_", "eta", "nu"} : std::vector<std::string>{"KIint", "FF", "e1_"};
  std::vector<std::string> names;
  for (const auto& g : groups) {
    int motor = 0;
    for (int i = 0; i < nominal_.info().actuators; ++i) {
      if (!gains_.positioning[static_cast<std::size_t>(i)]) continue;
      ++motor;
      if (names.size() < static_cast<std::size_t>(kMaxDiagnostics)) names.push_back(g + std::to_string(motor));
    }
  }
  return names;
}

}  // namespace hil::controller
