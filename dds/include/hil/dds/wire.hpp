#pragma once
// Plain C++ mirrors of the IDL types in idl/hil.idl: what application code reads and writes.
// No vendor type is visible here; the backends convert (dds/src/*_convert.hpp), and a static
// check there keeps the field lists and constants in step with the IDL.
//
// Vectors have a fixed capacity equal to the IDL bound, so filling a sample never allocates.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace hil::wire {

inline constexpr int kMaxActuators = 8;   // IDL: sequence<double, 8>
inline constexpr int kMaxPose = 6;        // IDL: sequence<double, 6>
inline constexpr int kMaxChunkSamples = 100;

using ActuatorValues = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxActuators, 1>;
using PoseValues = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxPose, 1>;
using WrenchValues = Eigen::Matrix<double, 6, 1>;
inline constexpr int kMaxDiagnostics = 16;  // IDL: sequence<double, 16>
using DiagnosticValues = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDiagnostics, 1>;

// Bounds of the IDL strings (string<N>).
inline constexpr std::size_t kNameLength = 32;
inline constexpr std::size_t kLawLength = 16;
inline constexpr std::size_t kVendorLength = 16;
inline constexpr std::size_t kPlanIdLength = 64;
inline constexpr std::size_t kArgumentLength = 512;
inline constexpr std::size_t kMessageLength = 256;
inline constexpr std::size_t kRunIdLength = 64;

// JointState.flags / PlantTruth.flags (IDL FLAG_*).
inline constexpr std::uint32_t kFlagSafeStop = 1;
inline constexpr std::uint32_t kFlagSaturated = 2;
inline constexpr std::uint32_t kFlagCommandRejected = 4;
inline constexpr std::uint32_t kFlagCommandHeld = 8;
inline constexpr std::uint32_t kFlagLockstep = 16;
inline constexpr std::uint32_t kFlagFailover = 32;

// TorqueCommand.answers_sequence of a command that answers no joint state. A controller waiting
// for a run writes these, so the plant knows the strongest live controller
// before step 0 instead of on whichever answer to step 0 arrives first. Readers skip them.
inline constexpr std::uint64_t kAnswersNothing = std::numeric_limits<std::uint64_t>::max();

// JointState.sequence_number of a state the plant publishes while no run is stepping. It keeps the
// reliable session to every reader going, so that a sample lost in a run's first steps is asked
// for again: a Cyclone DDS reader that gets a Fast DDS writer's data before the writer's first
// heartbeat does not ask for what it missed then (seen with 10 % loss: one joint state of the
// first 25 never arrived, every time). Readers skip it; it answers nothing and steps nothing.
inline constexpr std::uint64_t kNoStep = std::numeric_limits<std::uint64_t>::max();

struct JointState {
  std::uint64_t sequence_number = 0;
  double sim_time = 0.0;
  ActuatorValues positions;
  ActuatorValues applied_command;
  std::uint64_t applied_answer = 0;
  std::string applied_owner;
  std::uint32_t flags = 0;
};

struct PlantTruth {
  std::uint64_t sequence_number = 0;
  double sim_time = 0.0;
  PoseValues pose;
  PoseValues pose_velocity;
  PoseValues pose_acceleration;
  ActuatorValues joint_positions;
  // The step's encoder readings, as the controllers get them: the papers measure from these.
  ActuatorValues encoder_positions;
  ActuatorValues joint_velocities;
  ActuatorValues applied_command;
  WrenchValues contact_wrench = WrenchValues::Zero();
  double command_latency_us = 0.0;
  std::string applied_owner;
  std::uint32_t flags = 0;
  // The diagnostics of the command applied over the step that led here (held with it), so the
  // record of a law's internals belongs to the step, not to whichever command a reader saw last.
  DiagnosticValues applied_diagnostics;
  // JointState.applied_answer of the same step: with encoder_positions, applied_command,
  // applied_owner and flags, the whole joint state, so a run's record can replay it.
  std::uint64_t applied_answer = 0;
  // Real time: how late the plant woke for the step that made this state, with the backlog a
  // re-anchoring gave up on (a stall); 0 in lockstep. The verdict's max_plant_stall_ms reads it.
  double tick_lateness_us = 0.0;
};

struct TorqueCommand {
  std::uint64_t answers_sequence = 0;
  std::string controller_id;
  std::string law;
  std::uint32_t strength = 0;
  ActuatorValues forces;
  double compute_time_us = 0.0;
  DiagnosticValues diagnostics;  // the law's internals, in the order its documentation gives
};

struct TrajectorySample {
  ActuatorValues q;
  ActuatorValues qd;
  ActuatorValues qdd;
  PoseValues pose;
  PoseValues pose_velocity;
  PoseValues pose_acceleration;
  std::uint32_t gcode_line = 0;
};

struct TrajectoryChunk {
  std::uint32_t index = 0;
  double start_time = 0.0;
  double step = 0.0;
  std::uint64_t first_sample = 0;
  std::vector<TrajectorySample> samples;  // at most kMaxChunkSamples; sample_count on the wire
  bool last = false;
  std::string plan_id;
};

struct ContactWrench {
  std::uint64_t id = 0;
  double apply_time = 0.0;
  double duration = 0.0;
  std::array<double, 3> force{};
  std::array<double, 3> torque{};
  std::string source;
  bool operator==(const ContactWrench&) const = default;
};

enum class RunCommandKind : std::int32_t {
  configure = 0,
  start,
  stop,
  swap,
  rearm,
  shutdown,
  set_strength,
  retire
};

struct RunControl {
  std::uint64_t id = 0;
  RunCommandKind command = RunCommandKind::configure;
  std::string target;
  std::string argument;
  double value = 0.0;
  double at_time_s = 0.0;  // RUN_SWAP, RUN_SET_STRENGTH: 0 = at once, else from this simulated time on
  bool operator==(const RunControl&) const = default;
};

enum class NodeRole : std::int32_t { plant = 0, controller, planner, supervisor, tool };
enum class NodeState : std::int32_t { starting = 0, ready, running, standby, safe_stop, done, failed };

[[nodiscard]] constexpr const char* role_name(NodeRole role) {
  switch (role) {
    case NodeRole::plant: return "plant";
    case NodeRole::controller: return "controller";
    case NodeRole::planner: return "planner";
    case NodeRole::supervisor: return "supervisor";
    case NodeRole::tool: return "tool";
  }
  return "?";
}

[[nodiscard]] constexpr const char* state_name(NodeState state) {
  switch (state) {
    case NodeState::starting: return "starting";
    case NodeState::ready: return "ready";
    case NodeState::running: return "running";
    case NodeState::standby: return "standby";
    case NodeState::safe_stop: return "safe_stop";
    case NodeState::done: return "done";
    case NodeState::failed: return "failed";
  }
  return "?";
}

[[nodiscard]] constexpr const char* command_name(RunCommandKind kind) {
  switch (kind) {
    case RunCommandKind::configure: return "configure";
    case RunCommandKind::start: return "start";
    case RunCommandKind::stop: return "stop";
    case RunCommandKind::swap: return "swap";
    case RunCommandKind::rearm: return "rearm";
    case RunCommandKind::shutdown: return "shutdown";
    case RunCommandKind::set_strength: return "set_strength";
    case RunCommandKind::retire: return "retire";
  }
  return "?";
}

struct NodeStatus {
  std::string node;
  NodeRole role = NodeRole::tool;
  NodeState state = NodeState::starting;
  std::string vendor;
  double sim_time = 0.0;
  std::uint64_t samples = 0;
  std::uint32_t offered_deadline_missed = 0;
  std::uint32_t requested_deadline_missed = 0;
  std::uint32_t rejected_commands = 0;
  std::uint32_t late_commands = 0;
  std::uint32_t saturated_commands = 0;
  std::uint32_t matched_writers = 0;
  std::uint32_t matched_readers = 0;
  std::string message;
  std::string run_id;  // set by the launcher (--run-id): a node of another run is told apart by it
  bool operator==(const NodeStatus&) const = default;
};

}  // namespace hil::wire
