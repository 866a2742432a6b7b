// The named QoS profiles: SYSTEM.md's timing contract in one place.

#include "hil/dds/qos.hpp"

namespace hil::dds::profiles {

QosProfile joint_state(const LoopTiming& timing) {
  QosProfile p;
  p.reliability = Reliability::reliable;  // lockstep may not lose a sample
  p.history = History::keep_last;
  p.depth = 8;
  p.deadline = timing.period + timing.deadline_slack;
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = timing.liveliness_lease;
  return p;
}

QosProfile torque_command(const LoopTiming& timing, std::int32_t strength) {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_last;
  p.depth = 8;
  p.deadline = timing.period + timing.deadline_slack;
  p.ownership = Ownership::exclusive;
  p.strength = strength;
  // The lease is how fast the plant notices a dead owner and falls back to the next strongest.
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = timing.liveliness_lease;
  return p;
}

QosProfile plant_truth() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_all;
  return p;
}

QosProfile trajectory() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.durability = Durability::transient_local;
  p.history = History::keep_all;
  return p;
}

QosProfile contact_wrench() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_last;
  p.depth = 64;
  return p;
}

QosProfile run_control() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_last;
  p.depth = 32;
  return p;
}

QosProfile node_status() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_last;
  p.depth = 64;
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = std::chrono::seconds(2);
  return p;
}

}  // namespace hil::dds::profiles
