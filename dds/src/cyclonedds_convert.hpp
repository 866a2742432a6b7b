#pragma once
// wire.hpp <-> idlc C types (hil.h generated from idl/hil.idl). Outgoing samples borrow the
// wire sample's buffers (no copy, no allocation); incoming ones are copied out of the loan.

#include "convert_common.hpp"

extern "C" {
#include "cyclonedds_types/hil.h"
}

#include <array>
#include <cstring>

namespace hil::dds::cyclonedds {

static_assert(hil_msg_FLAG_SAFE_STOP == wire::kFlagSafeStop);
static_assert(hil_msg_FLAG_SATURATED == wire::kFlagSaturated);
static_assert(hil_msg_FLAG_COMMAND_REJECTED == wire::kFlagCommandRejected);
static_assert(hil_msg_FLAG_COMMAND_HELD == wire::kFlagCommandHeld);
static_assert(hil_msg_FLAG_LOCKSTEP == wire::kFlagLockstep);
static_assert(hil_msg_FLAG_FAILOVER == wire::kFlagFailover);
static_assert(static_cast<int>(hil_msg_RUN_RETIRE) == static_cast<int>(wire::RunCommandKind::retire));
static_assert(static_cast<int>(hil_msg_ROLE_TOOL) == static_cast<int>(wire::NodeRole::tool));
static_assert(static_cast<int>(hil_msg_NODE_FAILED) == static_cast<int>(wire::NodeState::failed));

// Per-writer scratch for types whose C form needs storage of its own.
struct Scratch {
  std::array<hil_msg_TrajectorySample, wire::kMaxChunkSamples> samples{};
};

template <class T>
struct Types;
#define HIL_CYCLONEDDS_TYPES(Name)                                               \
  template <>                                                                   \
  struct Types<wire::Name> {                                                    \
    using Sample = hil_msg_##Name;                                              \
    static const dds_topic_descriptor_t* descriptor() { return &hil_msg_##Name##_desc; } \
  };
HIL_CYCLONEDDS_TYPES(JointState)
HIL_CYCLONEDDS_TYPES(PlantTruth)
HIL_CYCLONEDDS_TYPES(TorqueCommand)
HIL_CYCLONEDDS_TYPES(TrajectoryChunk)
HIL_CYCLONEDDS_TYPES(ContactWrench)
HIL_CYCLONEDDS_TYPES(RunControl)
HIL_CYCLONEDDS_TYPES(NodeStatus)
#undef HIL_CYCLONEDDS_TYPES

template <class Eig>
inline void put(dds_sequence_double& out, const Eig& v) {
  out._maximum = static_cast<uint32_t>(v.size());
  out._length = static_cast<uint32_t>(v.size());
  out._buffer = const_cast<double*>(v.data());  // borrowed for the duration of dds_write
  out._release = false;
}
template <class Eig>
inline void get(Eig& out, const dds_sequence_double& v) {
  detail::assign_from(out, v._buffer, v._length);
}
template <std::size_t N>
inline bool put(char (&out)[N], const std::string& s) {
  if (!detail::fits(s, N - 1)) return false;
  std::memcpy(out, s.data(), s.size());
  out[s.size()] = '\0';
  return true;
}
template <std::size_t N>
inline void get(std::string& out, const char (&in)[N]) {
  out.assign(in, strnlen(in, N));
}

inline bool to_vendor(const wire::JointState& in, hil_msg_JointState& out, Scratch&) {
  out.sequence_number = in.sequence_number;
  out.sim_time = in.sim_time;
  put(out.positions, in.positions);
  put(out.applied_command, in.applied_command);
  out.applied_answer = in.applied_answer;
  out.flags = in.flags;
  return put(out.applied_owner, in.applied_owner);
}
inline void from_vendor(const hil_msg_JointState& in, wire::JointState& out) {
  out.sequence_number = in.sequence_number;
  out.sim_time = in.sim_time;
  get(out.positions, in.positions);
  get(out.applied_command, in.applied_command);
  out.applied_answer = in.applied_answer;
  get(out.applied_owner, in.applied_owner);
  out.flags = in.flags;
}

inline bool to_vendor(const wire::PlantTruth& in, hil_msg_PlantTruth& out, Scratch&) {
  out.sequence_number = in.sequence_number;
  out.sim_time = in.sim_time;
  put(out.pose, in.pose);
  put(out.pose_velocity, in.pose_velocity);
  put(out.pose_acceleration, in.pose_acceleration);
  put(out.joint_positions, in.joint_positions);
  put(out.encoder_positions, in.encoder_positions);
  put(out.joint_velocities, in.joint_velocities);
  put(out.applied_command, in.applied_command);
  for (int i = 0; i < 6; ++i) out.contact_wrench[i] = in.contact_wrench[i];
  out.command_latency_us = in.command_latency_us;
  out.flags = in.flags;
  out.applied_answer = in.applied_answer;
  out.tick_lateness_us = in.tick_lateness_us;
  put(out.applied_diagnostics, in.applied_diagnostics);
  return put(out.applied_owner, in.applied_owner);
}
inline void from_vendor(const hil_msg_PlantTruth& in, wire::PlantTruth& out) {
  out.sequence_number = in.sequence_number;
  out.sim_time = in.sim_time;
  get(out.pose, in.pose);
  get(out.pose_velocity, in.pose_velocity);
  get(out.pose_acceleration, in.pose_acceleration);
  get(out.joint_positions, in.joint_positions);
  get(out.encoder_positions, in.encoder_positions);
  get(out.joint_velocities, in.joint_velocities);
  get(out.applied_command, in.applied_command);
  for (int i = 0; i < 6; ++i) out.contact_wrench[i] = in.contact_wrench[i];
  out.command_latency_us = in.command_latency_us;
  get(out.applied_owner, in.applied_owner);
  out.flags = in.flags;
  out.applied_answer = in.applied_answer;
  out.tick_lateness_us = in.tick_lateness_us;
  get(out.applied_diagnostics, in.applied_diagnostics);
}

inline bool to_vendor(const wire::TorqueCommand& in, hil_msg_TorqueCommand& out, Scratch&) {
  out.answers_sequence = in.answers_sequence;
  out.strength = in.strength;
  put(out.forces, in.forces);
  out.compute_time_us = in.compute_time_us;
  put(out.diagnostics, in.diagnostics);
  return put(out.controller_id, in.controller_id) && put(out.law, in.law);
}
inline void from_vendor(const hil_msg_TorqueCommand& in, wire::TorqueCommand& out) {
  out.answers_sequence = in.answers_sequence;
  get(out.controller_id, in.controller_id);
  get(out.law, in.law);
  out.strength = in.strength;
  get(out.forces, in.forces);
  out.compute_time_us = in.compute_time_us;
  get(out.diagnostics, in.diagnostics);
}

inline bool to_vendor(const wire::TrajectoryChunk& in, hil_msg_TrajectoryChunk& out, Scratch& scratch) {
  if (in.samples.size() > scratch.samples.size()) return false;
  out.index = in.index;
  out.start_time = in.start_time;
  out.step = in.step;
  out.sample_count = static_cast<uint32_t>(in.samples.size());
  out.first_sample = in.first_sample;
  for (std::size_t i = 0; i < in.samples.size(); ++i) {
    const wire::TrajectorySample& s = in.samples[i];
    hil_msg_TrajectorySample& o = scratch.samples[i];
    put(o.q, s.q);
    put(o.qd, s.qd);
    put(o.qdd, s.qdd);
    put(o.pose, s.pose);
    put(o.pose_velocity, s.pose_velocity);
    put(o.pose_acceleration, s.pose_acceleration);
    o.gcode_line = s.gcode_line;
  }
  out.samples._maximum = static_cast<uint32_t>(in.samples.size());
  out.samples._length = static_cast<uint32_t>(in.samples.size());
  out.samples._buffer = scratch.samples.data();
  out.samples._release = false;
  out.last = in.last;
  return put(out.plan_id, in.plan_id);
}
inline void from_vendor(const hil_msg_TrajectoryChunk& in, wire::TrajectoryChunk& out) {
  out.index = in.index;
  out.start_time = in.start_time;
  out.step = in.step;
  out.first_sample = in.first_sample;
  out.samples.resize(in.samples._length);
  for (std::size_t i = 0; i < in.samples._length; ++i) {
    const hil_msg_TrajectorySample& s = in.samples._buffer[i];
    wire::TrajectorySample& o = out.samples[i];
    get(o.q, s.q);
    get(o.qd, s.qd);
    get(o.qdd, s.qdd);
    get(o.pose, s.pose);
    get(o.pose_velocity, s.pose_velocity);
    get(o.pose_acceleration, s.pose_acceleration);
    o.gcode_line = s.gcode_line;
  }
  out.last = in.last;
  get(out.plan_id, in.plan_id);
}

inline bool to_vendor(const wire::ContactWrench& in, hil_msg_ContactWrench& out, Scratch&) {
  out.id = in.id;
  out.apply_time = in.apply_time;
  out.duration = in.duration;
  for (int i = 0; i < 3; ++i) {
    out.force[i] = in.force[static_cast<std::size_t>(i)];
    out.torque[i] = in.torque[static_cast<std::size_t>(i)];
  }
  return put(out.source, in.source);
}
inline void from_vendor(const hil_msg_ContactWrench& in, wire::ContactWrench& out) {
  out.id = in.id;
  out.apply_time = in.apply_time;
  out.duration = in.duration;
  for (int i = 0; i < 3; ++i) {
    out.force[static_cast<std::size_t>(i)] = in.force[i];
    out.torque[static_cast<std::size_t>(i)] = in.torque[i];
  }
  get(out.source, in.source);
}

inline bool to_vendor(const wire::RunControl& in, hil_msg_RunControl& out, Scratch&) {
  out.id = in.id;
  out.command = static_cast<hil_msg_RunCommandKind>(in.command);
  out.value = in.value;
  out.at_time_s = in.at_time_s;
  return put(out.target, in.target) && put(out.argument, in.argument);
}
inline void from_vendor(const hil_msg_RunControl& in, wire::RunControl& out) {
  out.id = in.id;
  out.command = static_cast<wire::RunCommandKind>(in.command);
  get(out.target, in.target);
  get(out.argument, in.argument);
  out.value = in.value;
  out.at_time_s = in.at_time_s;
}

inline bool to_vendor(const wire::NodeStatus& in, hil_msg_NodeStatus& out, Scratch&) {
  out.role = static_cast<hil_msg_NodeRole>(in.role);
  out.state = static_cast<hil_msg_NodeState>(in.state);
  out.sim_time = in.sim_time;
  out.samples = in.samples;
  out.offered_deadline_missed = in.offered_deadline_missed;
  out.requested_deadline_missed = in.requested_deadline_missed;
  out.rejected_commands = in.rejected_commands;
  out.late_commands = in.late_commands;
  out.saturated_commands = in.saturated_commands;
  out.matched_writers = in.matched_writers;
  out.matched_readers = in.matched_readers;
  return put(out.node, in.node) && put(out.vendor, in.vendor) && put(out.message, in.message) &&
         put(out.run_id, in.run_id);
}
inline void from_vendor(const hil_msg_NodeStatus& in, wire::NodeStatus& out) {
  get(out.node, in.node);
  out.role = static_cast<wire::NodeRole>(in.role);
  out.state = static_cast<wire::NodeState>(in.state);
  get(out.vendor, in.vendor);
  out.sim_time = in.sim_time;
  out.samples = in.samples;
  out.offered_deadline_missed = in.offered_deadline_missed;
  out.requested_deadline_missed = in.requested_deadline_missed;
  out.rejected_commands = in.rejected_commands;
  out.late_commands = in.late_commands;
  out.saturated_commands = in.saturated_commands;
  out.matched_writers = in.matched_writers;
  out.matched_readers = in.matched_readers;
  get(out.message, in.message);
  get(out.run_id, in.run_id);
}

}  // namespace hil::dds::cyclonedds
