#pragma once
// SPIDER4 (Escorcia-Hernández et al. 2023): PID, PID FF, RISE, RISE FF and RISE FF AG on the
// four motors of the delta-like positioning device, every output projected with R_H
// (eq. 55-56). The two wrist motors (φ, ψ) are outside the paper's study; they get a PD
// (+ the same nominal feedforward when the law has one).

#include "hil/controller/filters.hpp"
#include "hil/controller/gains.hpp"
#include "hil/controller/law.hpp"

#include <array>
#include <string>
#include <string_view>

namespace hil::robots {
class Spider4;
}

namespace hil::controller {

enum class Spider4Feedback { pid, rise };

// Per-actuator diagonal gains; entries of the other group are unused (zero).
struct Spider4Gains {
  Spider4Feedback feedback = Spider4Feedback::rise;
  bool feedforward = false;  // eq. 15
  bool adaptive = false;     // eq. 17-19 (RISE only)
  std::array<bool, robots::kMaxActuators> positioning{};  // true: delta motor, false: wrist motor

  // PID / PID FF, positioning motors.
  ActuatorVector kp, ki, kd;
  // RISE family, positioning motors. K_s(t) = ks_bar |η| + ks_min and Λ2(t) = lambda2_bar |η| +
  // lambda2_min (eq. 17-18); the constant-gain RISE / RISE FF have ks_bar = lambda2_bar = 0,
  // ks_min = K_s and lambda2_min = Λ2, and the AG law has ks_min = K_2, lambda2_min = K_3.
  ActuatorVector lambda1, beta, ks_bar, ks_min, lambda2_bar, lambda2_min;
  // Wrist motors: PD.
  ActuatorVector wrist_kp, wrist_kd;
  // Wrist PD has no integral to back-calculate: a hand-over offset, decaying with this time
  // constant once the law owns the actuators, makes its take-over bumpless (see track()).
  double transfer_time_constant_s = 0.05;

  double sample_period_s = 0.0;            // 0: the robot's control period (0.4 ms)
  double velocity_filter_cutoff_hz = 0.0;  // of the VelocityEstimator
};

[[nodiscard]] Spider4Gains load_spider4_gains(const std::string& file, std::string_view law_name,
                                              const robots::RobotInfo& info);
void validate(const Spider4Gains& gains, const robots::RobotInfo& info, const std::string& origin);

// One sample, positioning motor i (diagonal gains, so per motor), with v̂ from the
// VelocityEstimator:
//   e1 = q_d − q                                  eq. 11
//   ė1 = q̇_d − v̂
//   e2 = ė1 + Λ1 e1                               eq. 12
//   r  = ė2 + Λ2 e2                               eq. 13 (ė2 by backward difference; diagnostic only)
// PID:  Γ_fb = K_P e1 + K_I Σ T_s e1 + K_D ė1
// RISE: η(k) = η(k−1) + T_s (tanh e2(k) − η(k−1))                      eq. 19 (explicit Euler)
//       K_s = K̄_s |η| + K_2,  Λ2 = Λ̄2 |η| + K_3                        eq. 17-18
//       ν(k) = ν(k−1) + T_s [(K_s + 1) Λ2 e2 + β sgn e2]                 eq. 16's integral
//       Γ_fb = (K_s + 1)(e2 − e2(0)) + ν                                 eq. 16
// Wrist motor: Γ_fb = K_P e1 + K_D ė1 + hand-over offset.
// Γ = R_H (Γ_fb + Γ_FF), then saturation at the actuators' peak torque     eq. 14, 56
// Γ_FF is eq. 15 evaluated along the desired motion with the nominal model (its minimum-norm
// inverse dynamics; after R_H every force distribution of the same wrench is the same).
// e2(0) is e2 at the first sample after make_state() / reset().
// Diagnostics (TorqueCommand.diagnostics), positioning motors 1..4 only:
//   RISE, RISE FF, RISE FF AG: K_s(1..4), Λ2(1..4), η(1..4), ν(1..4)
//   PID, PID FF:               K_I Σ T_s e1 (1..4), Γ_FF(1..4), e1(1..4)
class Spider4Law final : public ControlLaw {
 public:
  struct State : LawState {
    VelocityEstimator::State velocity;
    ActuatorVector e1, e1_rate, e2, e2_initial, e2_previous, r;
    ActuatorVector integral;       // PID: K_I ∫e1; RISE: ν, both in N·m
    ActuatorVector eta;            // η of eq. 19
    ActuatorVector ks, lambda2;    // current K_s(t), Λ2(t)
    ActuatorVector wrist_offset;   // hand-over offset of the wrist PD
    ActuatorVector feedforward;    // Γ_FF of the last sample
    ActuatorVector unsaturated;    // R_H (Γ_fb + Γ_FF) of the last sample
    ActuatorMatrix projector;      // R_H of the last sample
    bool started = false;
  };

  Spider4Law(const robots::Robot& nominal, Spider4Gains gains, std::string law_name,
             std::string origin = "in-memory gains");

  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  [[nodiscard]] const robots::RobotInfo& robot_info() const noexcept override { return nominal_.info(); }
  [[nodiscard]] double sample_period() const noexcept override { return period_; }
  [[nodiscard]] const Spider4Gains& gains() const noexcept { return gains_; }

  [[nodiscard]] std::unique_ptr<LawState> make_state() const override;
  void reset(LawState& state) const noexcept override;
  [[nodiscard]] Command step(LawState& state, const Measurement& m, const Reference& r) const noexcept override;
  Command track(LawState& state, const Measurement& m, const Reference& r,
                const ActuatorVector& applied) const noexcept override;
  void diagnostics(const LawState& state, Diagnostics& out) const noexcept override;
  [[nodiscard]] std::vector<std::string> diagnostic_names() const override;

 private:
  void compute(State& s, const Measurement& m, const Reference& r) const noexcept;

  const robots::Robot& nominal_;
  Spider4Gains gains_;
  std::string name_;
  double period_;
  double offset_decay_;  // exp(−T_s / transfer_time_constant)
  VelocityEstimator velocity_;
  // The SPIDER4 model when the nominal robot is one: its joint-space IDM gives eq. 15 directly.
  const robots::Spider4* spider4_ = nullptr;
};

}  // namespace hil::controller
