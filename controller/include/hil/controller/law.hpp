#pragma once
// The control laws of both papers as transport-free components.
//
// A law is immutable once built (gains loaded and validated, nominal model bound); everything
// that changes from one sample to the next lives in a State the caller owns. The methods marked
// "real-time safe" neither allocate, lock, log nor throw; the others may do all of these.
//
// The controller sees what the machine's sensors give: encoder positions and a time stamp.
// Velocities are the law's own business (see VelocityEstimator in filters.hpp).

#include "hil/robots/robot.hpp"

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace hil::controller {

using robots::ActuatorMatrix;
using robots::ActuatorVector;
using robots::InverseJacobian;
using robots::PoseVector;

// One encoder sample.
struct Measurement {
  double time_s = 0.0;
  ActuatorVector q;  // actuator positions (m or rad), as the encoders give them
};

// One sample of the planned motion, in both spaces (the planner sends both).
struct Reference {
  ActuatorVector q, qd, qdd;  // desired actuator positions and their derivatives
  PoseVector x, xd, xdd;      // desired operational pose and its derivatives
};

struct Command {
  ActuatorVector force;          // N or N·m, already saturated at RobotInfo::force_limit
  int saturated_actuators = 0;   // how many components the saturation clipped
};

// A law's internals for the record (TorqueCommand.diagnostics on the wire, whose bound is 16):
// the order is given by ControlLaw::diagnostic_names().
inline constexpr int kMaxDiagnostics = 16;
using Diagnostics = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDiagnostics, 1>;

// Base of every law's state. A state must only be used with the law that made it.
struct LawState {
  virtual ~LawState() = default;
  LawState() = default;
  LawState(const LawState&) = default;
  LawState& operator=(const LawState&) = default;
  const void* owner = nullptr;  // the law that made it (checked in debug builds)
};

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  // "pid", "pidff" (ARROW); "pid", "pid_ff", "rise", "rise_ff", "rise_ff_ag" (SPIDER4).
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] virtual const robots::RobotInfo& robot_info() const noexcept = 0;
  // The sampling period the discrete law is designed for (T_s of the papers).
  [[nodiscard]] virtual double sample_period() const noexcept = 0;

  // Not real-time safe: allocates the state once, sized for the robot.
  [[nodiscard]] virtual std::unique_ptr<LawState> make_state() const = 0;

  // Real-time safe. Forgets integrals, adaptive gains and filters; the next step or track starts
  // from its measurement as if the machine were at rest there.
  virtual void reset(LawState& state) const noexcept = 0;

  // Real-time safe. One control sample while this law owns the actuators.
  [[nodiscard]] virtual Command step(LawState& state, const Measurement& m, const Reference& r) const noexcept = 0;

  // Real-time safe. Hot standby: the same sample as step() (filters, previous errors and adaptive
  // gains advance exactly as if owning), followed by a back-calculation of the law's integral
  // state so that the command it would have produced for this sample equals `applied`, the
  // command the plant actually applied. The first step() after a run of track() calls therefore
  // continues from the applied command, differing from it only by one sample's change of the
  // reference and measurement. Components of `applied` that the law's output projection
  // removes (antagonistic, null-space forces that move nothing) cannot be reproduced.
  // Returns the command the law now stands for at this sample: `applied` projected by the law's
  // output projection and saturated (what a hot standby publishes while it is not the owner).
  virtual Command track(LawState& state, const Measurement& m, const Reference& r,
                        const ActuatorVector& applied) const noexcept = 0;

  // Real-time safe. The law's internals after the last step() or track(), in the order of
  // diagnostic_names() (at most kMaxDiagnostics values).
  virtual void diagnostics(const LawState& state, Diagnostics& out) const noexcept = 0;
  // Not real-time safe. Names of the diagnostics, e.g. "Ks1" or "Lambda2_3" (1-based actuator
  // numbers, as in the papers).
  [[nodiscard]] virtual std::vector<std::string> diagnostic_names() const = 0;
};

// Law names a robot supports, in the papers' order.
[[nodiscard]] std::vector<std::string> law_names(std::string_view robot_name);

// Directory of the shipped gain files (controller/gains/<robot>/<law>.yaml); HIL_GAINS_DIR
// overrides it at run time.
[[nodiscard]] std::string default_gains_dir();
[[nodiscard]] std::string default_gains_file(std::string_view robot_name, std::string_view law_name);

// Builds a law. An empty gains_file means the shipped default. `nominal` is the model the
// feedforward and the projections use; it must outlive the law. Throws std::invalid_argument
// (unknown robot or law, robot/model mismatch) or GainsError (bad gains file).
[[nodiscard]] std::unique_ptr<ControlLaw> make_law(std::string_view robot_name, std::string_view law_name,
                                                   const std::string& gains_file, const robots::Robot& nominal);

}  // namespace hil::controller
