#pragma once
// The simulated machine, without transport. The plant process (which comes with the DDS layer)
// wraps it; controller tests use it for in-process closed loops.
//
// Drake's split: PlantSimulator is immutable after construction (the true robot, the resolved
// config, the derived per-actuator parameters) and every mutable quantity lives in PlantState,
// which is a plain copyable value: a run can be snapshotted, replayed or compared.
//
// Real-time safe (noexcept, no allocation): apply_command, set_wrench, request_safe_stop,
// rearm, step. Not real-time safe: the constructors and initial_state, which validate and throw.
//
// One period, as the process drives it:
//   verdict = plant.apply_command(state, command);  // zero or one per period; log the verdict
//   plant.set_wrench(state, wrench);                // when the supervisor changes it
//   plant.step(state);                              // advance one period; then publish
//                                                   // state.encoder_position and the truth

#include "hil/plant/config.hpp"
#include "hil/plant/encoder.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/robots/robot.hpp"

#include <cstdint>
#include <memory>

namespace hil::plant {

enum class PlantMode : std::uint8_t {
  Holding,    // no command accepted yet (or just re-armed): the brake law holds the machine
  Commanded,  // the last accepted command is applied, held between commands
  SafeStop,   // latched: the brake law brings the machine to rest; commands are ignored until rearm
};

enum class SafeStopReason : std::uint8_t {
  None,
  Watchdog,          // watchdog_periods consecutive periods without a command
  Requested,         // request_safe_stop (supervisor, emergency stop)
  WorkspaceLimit,    // the true pose left the workspace box (the machine's limit switches)
  NumericalFailure,  // the integration produced a non-finite state; the step was undone
};

enum class CommandStatus : std::uint8_t {
  Applied,            // within limits, applied as sent
  Saturated,          // finite, right size, some component beyond its limit: clamped and applied
  RejectedNonFinite,  // NaN or ±inf in some component: the previous command is held
  RejectedSize,       // wrong number of components: the previous command is held
  IgnoredSafeStop,    // the plant is latched in safe stop: nothing applied until rearm
};

[[nodiscard]] const char* to_string(PlantMode mode) noexcept;
[[nodiscard]] const char* to_string(SafeStopReason reason) noexcept;
[[nodiscard]] const char* to_string(CommandStatus status) noexcept;

// What the plant did with one command, for the process to log together with the sender.
struct CommandVerdict {
  CommandStatus status = CommandStatus::Applied;
  int component = -1;             // first offending component (non-finite or saturated), -1 if none
  double value = 0.0;             // its value as received
  int saturated_components = 0;
  int received_size = 0;
  [[nodiscard]] bool accepted() const noexcept {
    return status == CommandStatus::Applied || status == CommandStatus::Saturated;
  }
};

struct PlantCounters {
  std::uint64_t steps = 0;
  std::uint64_t commands_received = 0;
  std::uint64_t commands_applied = 0;  // including saturated ones
  std::uint64_t commands_saturated = 0;
  std::uint64_t commands_rejected_non_finite = 0;
  std::uint64_t commands_rejected_size = 0;
  std::uint64_t commands_ignored_safe_stop = 0;
  std::uint64_t silent_periods = 0;   // current run of periods without a command
  std::uint64_t longest_silence = 0;  // longest such run, in periods
  std::uint64_t safe_stops = 0;
  std::uint64_t rearms = 0;
  std::uint64_t workspace_violations = 0;
  std::uint64_t numerical_failures = 0;
};

using EncoderCounts = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1, 0, hil::robots::kMaxActuators, 1>;

struct PlantState {
  double time_s = 0.0;
  // Truth, for metrics.
  hil::robots::PoseVector pose;
  hil::robots::PoseVector velocity;
  hil::robots::PoseVector acceleration;      // at the end of the last period, under its forces
  hil::robots::ActuatorVector joint_position;  // q = IKM(pose)
  hil::robots::ActuatorVector joint_velocity;  // q̇ = J ẋ
  hil::robots::ActuatorVector commanded_force;  // last accepted command after saturation (held)
  hil::robots::ActuatorVector applied_force;    // what the actuators produced at the end of the period
  hil::robots::ActuatorVector friction_force;
  hil::robots::Wrench wrench = hil::robots::Wrench::Zero();
  hil::robots::PoseVector wrench_operational;   // τ_ext at the current pose
  double actuator_work = 0.0;  // J, integrated since the start
  double friction_work = 0.0;
  double wrench_work = 0.0;
  // The motor side of each gearhead, where the encoders are: θ and θ̇ at q's scale. Equal to q and
  // q̇ unless the gearheads are compliant (PlantConfig::gearhead); θ − q is the gearhead's twist.
  hil::robots::ActuatorVector motor_position;
  hil::robots::ActuatorVector motor_velocity;
  double gear_work = 0.0;  // J, dissipated by the gearheads' damping (<= 0)
  // What the controller sees.
  hil::robots::ActuatorVector encoder_position;  // count × resolution of motor_position
  EncoderCounts encoder_count;
  // Flags.
  PlantMode mode = PlantMode::Holding;
  SafeStopReason safe_stop_reason = SafeStopReason::None;
  bool last_command_saturated = false;
  bool last_command_rejected = false;
  bool at_rest = true;
  bool command_this_period = false;
  PlantCounters counters;
  robots::RandomSource noise;
  // The model's terms at (pose, velocity), from the last output evaluation: the next period's first
  // RK4 stage starts there (ModelTerms, integrator.hpp).
  ModelTerms model_terms;

  [[nodiscard]] bool safe_stop() const noexcept { return mode == PlantMode::SafeStop; }
};

class PlantSimulator {
 public:
  // The true robot is the model the plant integrates: build it with a ParameterMismatch so it
  // differs from the controller's nominal one. config.robot must name it.
  PlantSimulator(std::shared_ptr<const hil::robots::Robot> true_robot, const PlantConfig& config);
  // Builds the true robot with make_robot(config.robot, config.mismatch, config.parameter_file).
  explicit PlantSimulator(const PlantConfig& config);

  [[nodiscard]] const PlantConfig& config() const noexcept { return config_; }
  [[nodiscard]] const hil::robots::Robot& robot() const noexcept { return *robot_; }
  [[nodiscard]] const hil::robots::RobotInfo& info() const noexcept { return robot_->info(); }
  [[nodiscard]] const DriveModel& drive() const noexcept { return drive_; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  [[nodiscard]] int substeps() const noexcept { return substeps_; }
  // Fastest linearized friction/brake decay rate at home (1/s), the basis of automatic sub-steps.
  [[nodiscard]] double stiffness_rate() const noexcept { return stiffness_rate_; }

  // At config.start_pose (or home), at rest. Throws std::invalid_argument with the robot's
  // workspace_violation message if the pose is outside the workspace or wrongly sized.
  [[nodiscard]] PlantState initial_state() const;
  [[nodiscard]] PlantState initial_state(const hil::robots::PoseVector& pose) const;
  [[nodiscard]] PlantState initial_state(const hil::robots::PoseVector& pose,
                                         const hil::robots::PoseVector& velocity) const;

  // Validates, saturates and holds a command until the next one. Never applies NaN or a force
  // beyond info().force_limit.
  CommandVerdict apply_command(PlantState& state, const hil::robots::ActuatorVector& command) const noexcept;
  // Contact wrench at the tool, held until changed. A non-finite wrench is refused (returns false).
  bool set_wrench(PlantState& state, const hil::robots::Wrench& wrench) const noexcept;
  // Latches the safe stop (no effect on the reason if already latched).
  void request_safe_stop(PlantState& state, SafeStopReason reason = SafeStopReason::Requested) const noexcept;
  // Clears the latch: the plant holds the machine until the next accepted command.
  // Returns false (and does nothing) when not latched.
  bool rearm(PlantState& state) const noexcept;
  // Advances one period: watchdog, integration, workspace check, encoders.
  void step(PlantState& state) const noexcept;

  // Kinetic plus potential energy of the true robot, with the rotors' and the gearhead springs'
  // when the gearheads are compliant.
  [[nodiscard]] double mechanical_energy(const PlantState& state) const;

 private:
  void setup_gearheads();
  [[nodiscard]] double compliant_stiffness_rate() const;
  void latch(PlantState& state, SafeStopReason reason) const noexcept;
  void refresh_outputs(PlantState& state) const noexcept;

  std::shared_ptr<const hil::robots::Robot> robot_;
  PlantConfig config_;
  DriveModel drive_;
  hil::robots::ActuatorVector encoder_resolution_;
  hil::robots::ActuatorVector encoder_noise_;
  hil::robots::ActuatorVector rest_speed_;
  double period_s_ = 0.0;
  int substeps_ = 1;
  double stiffness_rate_ = 0.0;
};

}  // namespace hil::plant
