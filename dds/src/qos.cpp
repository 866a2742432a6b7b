// The named QoS profiles: SYSTEM.md's timing contract in one place.

#include "hil/dds/qos.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::dds {

namespace {
Duration seconds_to_duration(double s) { return Duration(static_cast<std::int64_t>(std::llround(s * 1e9))); }
}  // namespace

LoopTiming loop_timing(std::string_view timing, double period_s, double step_timeout_s) {
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    throw std::invalid_argument("loop timing: period " + std::to_string(period_s) + " s must be positive");
  }
  LoopTiming t;
  if (timing == "realtime") {
    t.period = seconds_to_duration(period_s);
    // At least one period of slack, and a deadline no shorter than kMinRealtimeDeadline: Fast DDS
    // 2.9 re-arms its deadline timers in whole milliseconds, truncated (DataWriterImpl and
    // DataReaderImpl::deadline_timer_reschedule), so a sub-millisecond deadline re-arms at 0 ms
    // and its event thread fires "missed" in a loop. Measured here, SPIDER4 at 2.5 kHz on Fast
    // DDS with a 0.8 ms deadline: about 14,000 offered misses a second from the plant alone, the
    // plant's tick 64 µs late at p50 and 30 % of the answers late; without the loop, 8 µs and 0.3 %.
    // Every vendor gets the same value: an offer longer than a request does not match.
    t.deadline_slack = std::max(t.period, kMinRealtimeDeadline - t.period);
    t.liveliness_lease = std::chrono::milliseconds(50);
    t.ownership_lease = t.liveliness_lease;
  } else if (timing == "lockstep") {
    if (!std::isfinite(step_timeout_s) || step_timeout_s <= 0.0) {
      throw std::invalid_argument("loop timing: --step-timeout " + std::to_string(step_timeout_s) +
                                  " s must be positive");
    }
    t.period = seconds_to_duration(step_timeout_s);
    t.deadline_slack = t.period;
    t.liveliness_lease = std::chrono::milliseconds(200);
    // Measured before: with the 200 ms liveliness lease deciding, a controller SIGSTOPped for
    // 1 s of an 8 s run made the plant hold 4 steps and changed the RMSE in the 8th digit.
    t.ownership_lease = t.period;
    t.lockstep = true;
  } else {
    throw std::invalid_argument("loop timing: --timing '" + std::string(timing) +
                                "' is not one of: lockstep, realtime");
  }
  return t;
}

}  // namespace hil::dds

namespace hil::dds::profiles {

QosProfile joint_state(const LoopTiming& timing) {
  QosProfile p;
  p.reliability = Reliability::reliable;  // lockstep may not lose a sample
  p.history = History::keep_last;
  // In lockstep the plant steps as soon as the OWNER answers; a hot standby that falls behind on
  // a loaded machine must still get every joint state, or its filters and integrals skip samples
  // and a swap is no longer deterministic (measured with depth 8: a standby missed 5 to 139 of
  // 1750). Writer and reader both keep that much. In real time a deep queue would only hold
  // stale samples.
  p.depth = timing.lockstep ? 4096 : 8;
  p.deadline = timing.period + timing.deadline_slack;
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = timing.liveliness_lease;
  return p;
}

QosProfile torque_command(const LoopTiming& timing) {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_last;
  // The writer's history is all a reliable reader that lost packets can be repaired from. In
  // lockstep the record must hold every answer (Batch/SameNumbers compares it with hil-batch's):
  // with 8, a loaded machine's record lacked bursts of 8-134 answers, lost from the supervisor's
  // socket. In real time the plant wants only the newest answers, and a deep history a slow reader
  // has not acknowledged would make a Cyclone writer wait (it throttles past 30 kB unacknowledged).
  p.depth = timing.lockstep ? 4096 : 8;
  p.deadline = timing.period + timing.deadline_slack;
  p.ownership = Ownership::shared;
  p.keep_acknowledged = true;  // the one writer whose hole was seen to crawl a run
  // The lease lets readers count live controllers (the plant stops waiting when none is).
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = timing.liveliness_lease;
  return p;
}

QosProfile torque_command_plant_reader(const LoopTiming& timing) {
  QosProfile p = torque_command(timing);
  p.deadline.reset();
  p.depth = timing.lockstep ? 4096 : 64;
  return p;
}

QosProfile torque_command_recorder() {
  LoopTiming timing;
  timing.deadline_slack = std::chrono::seconds(3600);
  timing.liveliness_lease = std::chrono::seconds(3600);
  QosProfile p = torque_command(timing);
  p.deadline.reset();
  p.depth = 4096;
  return p;
}

QosProfile torque_command_monitor() {
  QosProfile p = torque_command_recorder();
  p.reliability = Reliability::best_effort;
  return p;
}

QosProfile plant_truth() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_all;
  // 13 s of SPIDER4, 6.5 s of ARROW unacknowledged: only a supervisor further behind holds the
  // plant back.
  p.keep_all_samples = 32768;
  return p;
}

QosProfile trajectory() {
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.durability = Durability::transient_local;
  // KEEP_LAST bounds the writer's memory. The planner publishes at most its horizon ahead of the
  // plant (planner/src/planner_node.hpp): 2 s by default = 10,000 samples = 100 chunks of 100 at
  // ARROW's 0.2 ms (50 at SPIDER4's 0.4 ms), plus the chunk the plant is in: 101 chunks. 128 keeps
  // those and 27 more (0.54 s of ARROW behind the plant), so a controller that joins late (a live
  // swap) still gets every chunk from the plant's current time on. At most 128 × ~36 KB ≈ 4.7 MB
  // per writer. The planner refuses a horizon that needs more (ARROW 2.54 s, SPIDER4 5.08 s).
  p.history = History::keep_last;
  p.depth = 128;
  // The planner writes its horizon in one burst at start (up to 101 chunks of ~36 KB). Cyclone
  // starts a writer's unacknowledged-data limit at 30 kB (WhcHighInit) and grows it as acks come,
  // so every chunk of the burst waits for acks; on a loaded 2-core machine a wait past the 100 ms
  // default failed a write (seen in the interop test: "WRITTEN ok=0", one of two chunks arrived).
  p.max_blocking = std::chrono::seconds(2);
  return p;
}

QosProfile contact_wrench() {
  // Milling segments come in bursts (one per tooth pass and quarter, for the whole horizon the
  // planner has published): none may be dropped, or lockstep runs stop being deterministic.
  QosProfile p;
  p.reliability = Reliability::reliable;
  p.history = History::keep_all;
  // A whole horizon's burst the plant has not yet acknowledged never waits.
  p.keep_all_samples = 65536;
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
  p.keep_acknowledged = true;  // the hole seen most often, in a controller's and the plant's writer
  p.liveliness = Liveliness::manual_by_topic;
  p.lease = std::chrono::seconds(2);
  return p;
}

}  // namespace hil::dds::profiles
