#pragma once
// Deterministic, bound-filling samples of every wire type, and a field-by-field comparison
// that names the first field that differs. Shared by the probe (writer) and the tests (reader).

#include "hil/dds/qos.hpp"
#include "hil/dds/wire.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace hil::test {

// The QoS of the field-for-field exchange: every sample kept, and delivered to late joiners.
// A write may wait 2 s for acknowledgements: the 100 ms default failed a Cyclone write of the
// second 36 KB TrajectoryChunk on a loaded machine (trajectory() in dds/src/qos.cpp says why).
inline dds::QosProfile interop_qos() {
  dds::QosProfile q;
  q.reliability = dds::Reliability::reliable;
  q.durability = dds::Durability::transient_local;
  q.history = dds::History::keep_all;
  q.max_blocking = std::chrono::seconds(2);
  return q;
}

inline double value(std::uint64_t seed, int k, int i) {
  // Distinct, non-round values with a wide exponent range.
  return std::ldexp(1.0 + 0.1234567 * static_cast<double>((seed * 31 + static_cast<std::uint64_t>(k) * 7 +
                                                           static_cast<std::uint64_t>(i)) % 97),
                    (i % 7) * 9 - 30) * ((i + k) % 2 == 0 ? 1.0 : -1.0);
}
template <class Eig>
void fill(Eig& v, int n, std::uint64_t seed, int k, int salt) {
  v.resize(n);
  for (int i = 0; i < n; ++i) v[i] = value(seed, k, i + salt);
}
inline std::string text(std::size_t length, std::uint64_t seed, int k) {
  std::string s;
  for (std::size_t i = 0; i < length; ++i) s.push_back(static_cast<char>('a' + (seed + k + i) % 26));
  return s;
}

// Sizes alternate between the robots' (ARROW 8 actuators, SPIDER4 6) and the bounds.
inline int actuators(int k) { return k % 3 == 0 ? 8 : (k % 3 == 1 ? 6 : 0); }

inline void make(wire::JointState& s, std::uint64_t seed, int k) {
  s.sequence_number = seed * 1000 + static_cast<std::uint64_t>(k) + (1ULL << 40);
  s.sim_time = value(seed, k, 1);
  fill(s.positions, actuators(k), seed, k, 2);
  fill(s.applied_command, actuators(k + 1), seed, k, 3);
  s.applied_answer = s.sequence_number - 1;
  s.applied_owner = text(k == 0 ? wire::kNameLength : 5, seed, k);
  s.flags = wire::kFlagSafeStop | (k % 2 == 0 ? wire::kFlagLockstep : 0U);
}
inline void make(wire::PlantTruth& s, std::uint64_t seed, int k) {
  s.sequence_number = seed + static_cast<std::uint64_t>(k);
  s.sim_time = value(seed, k, 4);
  fill(s.pose, 5, seed, k, 5);
  fill(s.pose_velocity, 6, seed, k, 6);
  fill(s.pose_acceleration, 5, seed, k, 7);
  fill(s.joint_positions, actuators(k), seed, k, 8);
  fill(s.encoder_positions, actuators(k), seed, k, 33);
  fill(s.joint_velocities, 8, seed, k, 9);
  fill(s.applied_command, 6, seed, k, 10);
  for (int i = 0; i < 6; ++i) s.contact_wrench[i] = value(seed, k, 11 + i);
  s.command_latency_us = value(seed, k, 31);
  s.applied_owner = text(wire::kNameLength, seed, k + 2);
  s.flags = static_cast<std::uint32_t>(k);
  fill(s.applied_diagnostics, k == 0 ? wire::kMaxDiagnostics : 5, seed, k, 32);
  s.applied_answer = seed * 11 + static_cast<std::uint64_t>(k);
  s.tick_lateness_us = value(seed, k, 34);
}
inline void make(wire::TorqueCommand& s, std::uint64_t seed, int k) {
  s.answers_sequence = seed * 7 + static_cast<std::uint64_t>(k);
  s.controller_id = text(wire::kNameLength, seed, k);
  s.law = text(k == 0 ? wire::kLawLength : 10, seed, k + 1);
  s.strength = static_cast<std::uint32_t>(seed % 1000 + 1);
  fill(s.forces, actuators(k), seed, k, 12);
  s.compute_time_us = value(seed, k, 13);
  fill(s.diagnostics, k == 0 ? wire::kMaxDiagnostics : 8, seed, k, 14);
}
inline void make(wire::TrajectoryChunk& s, std::uint64_t seed, int k) {
  s.index = static_cast<std::uint32_t>(k);
  s.start_time = value(seed, k, 14);
  s.step = 0.0004;
  s.first_sample = static_cast<std::uint64_t>(k) * wire::kMaxChunkSamples;
  // A full chunk (the bound) is well over one UDP datagram of Cyclone's default size: it fragments.
  s.samples.resize(k == 0 ? wire::kMaxChunkSamples : 3);
  for (std::size_t j = 0; j < s.samples.size(); ++j) {
    auto& t = s.samples[j];
    const int kk = k * 1000 + static_cast<int>(j);
    fill(t.q, 6, seed, kk, 15);
    fill(t.qd, 6, seed, kk, 16);
    fill(t.qdd, 8, seed, kk, 17);
    fill(t.pose, 5, seed, kk, 18);
    fill(t.pose_velocity, 5, seed, kk, 19);
    fill(t.pose_acceleration, 6, seed, kk, 20);
    t.gcode_line = static_cast<std::uint32_t>(j + 1);
  }
  s.last = k % 2 == 1;
  s.plan_id = text(wire::kPlanIdLength, seed, k);
}
inline void make(wire::ContactWrench& s, std::uint64_t seed, int k) {
  s.id = seed + 100 + static_cast<std::uint64_t>(k);
  s.apply_time = value(seed, k, 21);
  s.duration = value(seed, k, 22);
  for (std::size_t i = 0; i < 3; ++i) {
    s.force[i] = value(seed, k, 23 + static_cast<int>(i));
    s.torque[i] = value(seed, k, 26 + static_cast<int>(i));
  }
  s.source = text(wire::kNameLength, seed, k);
}
inline void make(wire::RunControl& s, std::uint64_t seed, int k) {
  s.id = seed + static_cast<std::uint64_t>(k);
  s.command = static_cast<wire::RunCommandKind>(k % 8);
  s.target = text(wire::kNameLength, seed, k);
  s.argument = text(k == 0 ? wire::kArgumentLength : 40, seed, k);
  s.value = value(seed, k, 29);
  s.at_time_s = value(seed, k, 34);
}
inline void make(wire::NodeStatus& s, std::uint64_t seed, int k) {
  s.node = text(wire::kNameLength, seed, k);
  s.role = static_cast<wire::NodeRole>(k % 5);
  s.state = static_cast<wire::NodeState>(k % 7);
  s.vendor = text(wire::kVendorLength, seed, k);
  s.sim_time = value(seed, k, 30);
  s.samples = (1ULL << 50) + static_cast<std::uint64_t>(k);
  s.offered_deadline_missed = 1U + static_cast<std::uint32_t>(k);
  s.requested_deadline_missed = 2U + static_cast<std::uint32_t>(k);
  s.rejected_commands = 3U + static_cast<std::uint32_t>(k);
  s.late_commands = 4U + static_cast<std::uint32_t>(k);
  s.saturated_commands = 5U + static_cast<std::uint32_t>(k);
  s.matched_writers = 6U + static_cast<std::uint32_t>(k);
  s.matched_readers = 7U + static_cast<std::uint32_t>(k);
  s.message = text(wire::kMessageLength, seed, k);
  s.run_id = text(k == 0 ? wire::kRunIdLength : 20, seed, k + 3);
}

// Field-by-field comparison: empty when equal, else "field: expected X, got Y".
class Diff {
 public:
  template <class A>
  Diff& field(const char* name, const A& expected, const A& got) {
    if (!out_.empty()) return *this;
    if constexpr (requires { expected.size(); expected[0]; } && !std::is_same_v<A, std::string>) {
      if (expected.size() != got.size()) {
        out_ = std::string(name) + ": size " + std::to_string(expected.size()) + " vs " + std::to_string(got.size());
        return *this;
      }
      for (decltype(expected.size()) i = 0; i < expected.size(); ++i) {
        if (!(expected[i] == got[i])) {
          std::ostringstream os;
          os.precision(17);
          os << name << "[" << i << "]: expected " << expected[i] << ", got " << got[i];
          out_ = os.str();
          return *this;
        }
      }
    } else if (!(expected == got)) {
      std::ostringstream os;
      os.precision(17);
      if constexpr (std::is_enum_v<A>) {
        os << name << ": expected " << static_cast<int>(expected) << ", got " << static_cast<int>(got);
      } else {
        os << name << ": expected " << expected << ", got " << got;
      }
      out_ = os.str();
    }
    return *this;
  }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  std::string out_;
};

#define HIL_F(name) .field(#name, e.name, g.name)
inline std::string diff(const wire::JointState& e, const wire::JointState& g) {
  return Diff() HIL_F(sequence_number) HIL_F(sim_time) HIL_F(positions) HIL_F(applied_command) HIL_F(applied_answer)
      HIL_F(applied_owner) HIL_F(flags).str();
}
inline std::string diff(const wire::PlantTruth& e, const wire::PlantTruth& g) {
  return Diff() HIL_F(sequence_number) HIL_F(sim_time) HIL_F(pose) HIL_F(pose_velocity) HIL_F(pose_acceleration)
      HIL_F(joint_positions) HIL_F(encoder_positions) HIL_F(joint_velocities) HIL_F(applied_command)
          HIL_F(contact_wrench)
          HIL_F(command_latency_us) HIL_F(applied_owner) HIL_F(flags) HIL_F(applied_diagnostics)
          HIL_F(applied_answer) HIL_F(tick_lateness_us).str();
}
inline std::string diff(const wire::TorqueCommand& e, const wire::TorqueCommand& g) {
  return Diff() HIL_F(answers_sequence) HIL_F(controller_id) HIL_F(law) HIL_F(strength) HIL_F(forces)
      HIL_F(compute_time_us) HIL_F(diagnostics).str();
}
inline std::string diff(const wire::TrajectorySample& e, const wire::TrajectorySample& g) {
  return Diff() HIL_F(q) HIL_F(qd) HIL_F(qdd) HIL_F(pose) HIL_F(pose_velocity) HIL_F(pose_acceleration)
      HIL_F(gcode_line).str();
}
inline std::string diff(const wire::TrajectoryChunk& e, const wire::TrajectoryChunk& g) {
  std::string d = Diff() HIL_F(index) HIL_F(start_time) HIL_F(step) HIL_F(first_sample) HIL_F(last) HIL_F(plan_id)
                      .field("samples.size", e.samples.size(), g.samples.size())
                      .str();
  for (std::size_t i = 0; d.empty() && i < e.samples.size(); ++i) {
    d = diff(e.samples[i], g.samples[i]);
    if (!d.empty()) d = "samples[" + std::to_string(i) + "]." + d;
  }
  return d;
}
inline std::string diff(const wire::ContactWrench& e, const wire::ContactWrench& g) {
  return Diff() HIL_F(id) HIL_F(apply_time) HIL_F(duration) HIL_F(force) HIL_F(torque) HIL_F(source).str();
}
inline std::string diff(const wire::RunControl& e, const wire::RunControl& g) {
  return Diff() HIL_F(id) HIL_F(command) HIL_F(target) HIL_F(argument) HIL_F(value).str();
}
inline std::string diff(const wire::NodeStatus& e, const wire::NodeStatus& g) {
  return Diff() HIL_F(node) HIL_F(role) HIL_F(state) HIL_F(vendor) HIL_F(sim_time) HIL_F(samples)
      HIL_F(offered_deadline_missed) HIL_F(requested_deadline_missed) HIL_F(rejected_commands) HIL_F(late_commands)
          HIL_F(saturated_commands) HIL_F(matched_writers) HIL_F(matched_readers) HIL_F(message) HIL_F(run_id).str();
}
#undef HIL_F

}  // namespace hil::test
