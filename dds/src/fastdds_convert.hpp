#pragma once
// wire.hpp <-> fastddsgen types (hil.h / hilPubSubTypes.h generated from idl/hil.idl).

#include "convert_common.hpp"
#include "fastdds_types/hil.h"
#include "fastdds_types/hilPubSubTypes.h"

#include <vector>

namespace hil::dds::fastdds {

static_assert(hil::msg::FLAG_SAFE_STOP == wire::kFlagSafeStop);
static_assert(hil::msg::FLAG_SATURATED == wire::kFlagSaturated);
static_assert(hil::msg::FLAG_COMMAND_REJECTED == wire::kFlagCommandRejected);
static_assert(hil::msg::FLAG_COMMAND_HELD == wire::kFlagCommandHeld);
static_assert(hil::msg::FLAG_LOCKSTEP == wire::kFlagLockstep);
static_assert(hil::msg::FLAG_FAILOVER == wire::kFlagFailover);
static_assert(static_cast<int>(hil::msg::RUN_RETIRE) == static_cast<int>(wire::RunCommandKind::retire));
static_assert(static_cast<int>(hil::msg::ROLE_TOOL) == static_cast<int>(wire::NodeRole::tool));
static_assert(static_cast<int>(hil::msg::NODE_FAILED) == static_cast<int>(wire::NodeState::failed));

template <class T>
struct Types;
#define HIL_FASTDDS_TYPES(Name)                  \
  template <>                                    \
  struct Types<wire::Name> {                     \
    using Sample = hil::msg::Name;               \
    using PubSub = hil::msg::Name##PubSubType;   \
  };
HIL_FASTDDS_TYPES(JointState)
HIL_FASTDDS_TYPES(PlantTruth)
HIL_FASTDDS_TYPES(TorqueCommand)
HIL_FASTDDS_TYPES(TrajectoryChunk)
HIL_FASTDDS_TYPES(ContactWrench)
HIL_FASTDDS_TYPES(RunControl)
HIL_FASTDDS_TYPES(NodeStatus)
#undef HIL_FASTDDS_TYPES

template <class Eig>
inline void put(std::vector<double>& out, const Eig& v) {
  out.assign(v.data(), v.data() + v.size());
}
template <class Eig>
inline void get(Eig& out, const std::vector<double>& v) {
  detail::assign_from(out, v.data(), v.size());
}
template <std::size_t N>
inline bool put(eprosima::fastrtps::fixed_string<N>& out, const std::string& s) {
  if (!detail::fits(s, N)) return false;
  out = s.c_str();
  return true;
}
template <std::size_t N>
inline void get(std::string& out, const eprosima::fastrtps::fixed_string<N>& s) {
  out.assign(s.c_str(), s.size());
}

inline bool to_vendor(const wire::JointState& in, hil::msg::JointState& out) {
  out.sequence_number(in.sequence_number);
  out.sim_time(in.sim_time);
  put(out.positions(), in.positions);
  put(out.applied_command(), in.applied_command);
  out.applied_answer(in.applied_answer);
  out.flags(in.flags);
  return put(out.applied_owner(), in.applied_owner);
}
inline void from_vendor(const hil::msg::JointState& in, wire::JointState& out) {
  out.sequence_number = in.sequence_number();
  out.sim_time = in.sim_time();
  get(out.positions, in.positions());
  get(out.applied_command, in.applied_command());
  out.applied_answer = in.applied_answer();
  get(out.applied_owner, in.applied_owner());
  out.flags = in.flags();
}

inline bool to_vendor(const wire::PlantTruth& in, hil::msg::PlantTruth& out) {
  out.sequence_number(in.sequence_number);
  out.sim_time(in.sim_time);
  put(out.pose(), in.pose);
  put(out.pose_velocity(), in.pose_velocity);
  put(out.pose_acceleration(), in.pose_acceleration);
  put(out.joint_positions(), in.joint_positions);
  put(out.encoder_positions(), in.encoder_positions);
  put(out.joint_velocities(), in.joint_velocities);
  put(out.applied_command(), in.applied_command);
  for (int i = 0; i < 6; ++i) out.contact_wrench()[static_cast<std::size_t>(i)] = in.contact_wrench[i];
  out.command_latency_us(in.command_latency_us);
  out.flags(in.flags);
  out.applied_answer(in.applied_answer);
  out.tick_lateness_us(in.tick_lateness_us);
  put(out.applied_diagnostics(), in.applied_diagnostics);
  return put(out.applied_owner(), in.applied_owner);
}
inline void from_vendor(const hil::msg::PlantTruth& in, wire::PlantTruth& out) {
  out.sequence_number = in.sequence_number();
  out.sim_time = in.sim_time();
  get(out.pose, in.pose());
  get(out.pose_velocity, in.pose_velocity());
  get(out.pose_acceleration, in.pose_acceleration());
  get(out.joint_positions, in.joint_positions());
  get(out.encoder_positions, in.encoder_positions());
  get(out.joint_velocities, in.joint_velocities());
  get(out.applied_command, in.applied_command());
  for (int i = 0; i < 6; ++i) out.contact_wrench[i] = in.contact_wrench()[static_cast<std::size_t>(i)];
  out.command_latency_us = in.command_latency_us();
  get(out.applied_owner, in.applied_owner());
  out.flags = in.flags();
  out.applied_answer = in.applied_answer();
  out.tick_lateness_us = in.tick_lateness_us();
  get(out.applied_diagnostics, in.applied_diagnostics());
}

inline bool to_vendor(const wire::TorqueCommand& in, hil::msg::TorqueCommand& out) {
  out.answers_sequence(in.answers_sequence);
  out.strength(in.strength);
  put(out.forces(), in.forces);
  out.compute_time_us(in.compute_time_us);
  put(out.diagnostics(), in.diagnostics);
  return put(out.controller_id(), in.controller_id) && put(out.law(), in.law);
}
inline void from_vendor(const hil::msg::TorqueCommand& in, wire::TorqueCommand& out) {
  out.answers_sequence = in.answers_sequence();
  get(out.controller_id, in.controller_id());
  get(out.law, in.law());
  out.strength = in.strength();
  get(out.forces, in.forces());
  out.compute_time_us = in.compute_time_us();
  get(out.diagnostics, in.diagnostics());
}

inline bool to_vendor(const wire::TrajectoryChunk& in, hil::msg::TrajectoryChunk& out) {
  if (in.samples.size() > static_cast<std::size_t>(wire::kMaxChunkSamples)) return false;
  out.index(in.index);
  out.start_time(in.start_time);
  out.step(in.step);
  out.sample_count(static_cast<std::uint32_t>(in.samples.size()));
  out.first_sample(in.first_sample);
  out.samples().resize(in.samples.size());
  for (std::size_t i = 0; i < in.samples.size(); ++i) {
    const wire::TrajectorySample& s = in.samples[i];
    hil::msg::TrajectorySample& o = out.samples()[i];
    put(o.q(), s.q);
    put(o.qd(), s.qd);
    put(o.qdd(), s.qdd);
    put(o.pose(), s.pose);
    put(o.pose_velocity(), s.pose_velocity);
    put(o.pose_acceleration(), s.pose_acceleration);
    o.gcode_line(s.gcode_line);
  }
  out.last(in.last);
  return put(out.plan_id(), in.plan_id);
}
inline void from_vendor(const hil::msg::TrajectoryChunk& in, wire::TrajectoryChunk& out) {
  out.index = in.index();
  out.start_time = in.start_time();
  out.step = in.step();
  out.first_sample = in.first_sample();
  out.samples.resize(in.samples().size());
  for (std::size_t i = 0; i < in.samples().size(); ++i) {
    const hil::msg::TrajectorySample& s = in.samples()[i];
    wire::TrajectorySample& o = out.samples[i];
    get(o.q, s.q());
    get(o.qd, s.qd());
    get(o.qdd, s.qdd());
    get(o.pose, s.pose());
    get(o.pose_velocity, s.pose_velocity());
    get(o.pose_acceleration, s.pose_acceleration());
    o.gcode_line = s.gcode_line();
  }
  out.last = in.last();
  get(out.plan_id, in.plan_id());
}

inline bool to_vendor(const wire::ContactWrench& in, hil::msg::ContactWrench& out) {
  out.id(in.id);
  out.apply_time(in.apply_time);
  out.duration(in.duration);
  out.force(in.force);
  out.torque(in.torque);
  return put(out.source(), in.source);
}
inline void from_vendor(const hil::msg::ContactWrench& in, wire::ContactWrench& out) {
  out.id = in.id();
  out.apply_time = in.apply_time();
  out.duration = in.duration();
  out.force = in.force();
  out.torque = in.torque();
  get(out.source, in.source());
}

inline bool to_vendor(const wire::RunControl& in, hil::msg::RunControl& out) {
  out.id(in.id);
  out.command(static_cast<hil::msg::RunCommandKind>(in.command));
  out.value(in.value);
  out.at_time_s(in.at_time_s);
  return put(out.target(), in.target) && put(out.argument(), in.argument);
}
inline void from_vendor(const hil::msg::RunControl& in, wire::RunControl& out) {
  out.id = in.id();
  out.command = static_cast<wire::RunCommandKind>(in.command());
  get(out.target, in.target());
  get(out.argument, in.argument());
  out.value = in.value();
  out.at_time_s = in.at_time_s();
}

inline bool to_vendor(const wire::NodeStatus& in, hil::msg::NodeStatus& out) {
  out.role(static_cast<hil::msg::NodeRole>(in.role));
  out.state(static_cast<hil::msg::NodeState>(in.state));
  out.sim_time(in.sim_time);
  out.samples(in.samples);
  out.offered_deadline_missed(in.offered_deadline_missed);
  out.requested_deadline_missed(in.requested_deadline_missed);
  out.rejected_commands(in.rejected_commands);
  out.late_commands(in.late_commands);
  out.saturated_commands(in.saturated_commands);
  out.matched_writers(in.matched_writers);
  out.matched_readers(in.matched_readers);
  return put(out.node(), in.node) && put(out.vendor(), in.vendor) && put(out.message(), in.message) &&
         put(out.run_id(), in.run_id);
}
inline void from_vendor(const hil::msg::NodeStatus& in, wire::NodeStatus& out) {
  get(out.node, in.node());
  out.role = static_cast<wire::NodeRole>(in.role());
  out.state = static_cast<wire::NodeState>(in.state());
  get(out.vendor, in.vendor());
  out.sim_time = in.sim_time();
  out.samples = in.samples();
  out.offered_deadline_missed = in.offered_deadline_missed();
  out.requested_deadline_missed = in.requested_deadline_missed();
  out.rejected_commands = in.rejected_commands();
  out.late_commands = in.late_commands();
  out.saturated_commands = in.saturated_commands();
  out.matched_writers = in.matched_writers();
  out.matched_readers = in.matched_readers();
  get(out.message, in.message());
  get(out.run_id, in.run_id());
}

}  // namespace hil::dds::fastdds
