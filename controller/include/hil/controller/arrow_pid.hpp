#pragma once
// ARROW (Saied et al. 2019): the regularised PID with back-calculation anti-windup (eq. 35-45)
// and the PIDFF law (eq. 46), for the parallel module and the turntable alike.

#include "hil/controller/filters.hpp"
#include "hil/controller/gains.hpp"
#include "hil/controller/law.hpp"

#include <string>
#include <string_view>

namespace hil::controller {

// Per-actuator diagonal gains (Table 2 gives one set for the six linear motors and one for the
// two turntable motors).
struct ArrowPidGains {
  bool feedforward = false;           // false: "pid", true: "pidff"
  ActuatorVector kp, ki, kd;          // K_P, K_I, K_D (eq. 35)
  ActuatorVector k_awp;               // K_AWP (eq. 45)
  // How K_AWP enters eq. 45. As printed, inside K_I T_s: Γ_I += K_I T_s (q̃ + K_AWP ΔΓ), a
  // back-calculation gain K_I T_s K_AWP per sample. Per sample: Γ_I += K_I T_s q̃ + K_AWP ΔΓ,
  // K_AWP itself the share of the excess taken back each sample (tracking time T_s / K_AWP).
  enum class AntiWindupReading { through_integral_gain, per_sample };
  AntiWindupReading k_awp_reading = AntiWindupReading::through_integral_gain;
  double sample_period_s = 0.0;       // T_s; 0 means the robot's control period
  double velocity_filter_cutoff_hz = 0.0;  // of the VelocityEstimator; <= 0: plain backward difference
};

// Reads and validates controller/gains/arrow/<law>.yaml against the robot it will drive.
[[nodiscard]] ArrowPidGains load_arrow_pid_gains(const std::string& file, std::string_view law_name,
                                                 const robots::RobotInfo& info);
// Throws GainsError (naming `origin`) if the gains cannot drive `info`'s robot.
void validate(const ArrowPidGains& gains, const robots::RobotInfo& info, const std::string& origin);

// One sample, all actuators at once (R_m couples them):
//   q̃_Reg = R_m (q_d − q)                                         eq. 36-38
//   q̃̇_Reg = R_m (q̇_d − v̂),  v̂ from the VelocityEstimator          (eq. 35's backward difference)
//   Γ_I(k) = R_m (Γ_I(k−1) + K_I T_s (q̃_Reg + K_AWP ΔΓ(k−1)))      eq. 43-45
//   U      = R_m (K_P q̃_Reg + Γ_I + K_D q̃̇_Reg) + Γ_ff             eq. 39-41, 46
//   ΔΓ     = sat(U) − U
// R_m = J_m J_m⁺ with J_m at the DESIRED pose (the machine has no forward kinematics).
// Γ_ff ("pidff" only) is the minimum-norm inverse dynamics of the nominal model along the
// desired motion: eq. 46's H_d*(Ẍ_d + Λ_d Ẋ_d − A_Gd) for the parallel module and
// (I_T/2, −I_T/2) θ̈_xd for the turntable (eq. 24) are exactly that minimum-norm solution.
//
// Sign of eq. 45: printed as q̃_Reg − K_AWP ΔΓ with ΔΓ = Γ_sat − Γ, which would drive the
// integral further into saturation; back-calculation (Åström & Hägglund, the paper's [7])
// subtracts the excess, so ΔΓ enters with a plus sign here. ΔΓ is the previous sample's
// (the current one is known only once the output is), which makes the back-calculation loop
// contract only if K_I T_s K_AWP < 2 per actuator; the loader enforces it.
// Diagnostics (TorqueCommand.diagnostics): Γ_I^Reg(1..n) in N, then max|ΔΓ| and max|Γ_ff|.
class ArrowPidLaw final : public ControlLaw {
 public:
  struct State : LawState {
    VelocityEstimator::State velocity;
    ActuatorVector integral;           // Γ_I^Reg, always in the range of J_m
    ActuatorVector saturation_excess;  // ΔΓ of the previous sample
    ActuatorVector error;              // q̃_Reg of the last sample
    ActuatorVector error_rate;         // q̃̇_Reg of the last sample
    ActuatorVector feedforward;        // Γ_ff of the last sample
    ActuatorVector unsaturated;        // U of the last sample
    ActuatorMatrix projector;          // R_m of the last sample
  };

  // `nominal` must outlive the law. Throws GainsError if the gains do not fit the robot.
  ArrowPidLaw(const robots::Robot& nominal, ArrowPidGains gains, std::string origin = "in-memory gains");

  [[nodiscard]] std::string_view name() const noexcept override { return gains_.feedforward ? "pidff" : "pid"; }
  [[nodiscard]] const robots::RobotInfo& robot_info() const noexcept override { return nominal_.info(); }
  [[nodiscard]] double sample_period() const noexcept override { return period_; }
  [[nodiscard]] const ArrowPidGains& gains() const noexcept { return gains_; }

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
  ArrowPidGains gains_;
  double period_;
  VelocityEstimator velocity_;
};

}  // namespace hil::controller
