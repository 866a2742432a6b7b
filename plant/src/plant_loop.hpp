#pragma once
// The plant's step, transport-free: the simulated machine (PlantSimulator), its contact-wrench
// schedule, whose answer to apply (CommandArbiter) and the records of each step (JointState for
// the controllers, PlantTruth for the supervisor). PlantNode (plant_node.hpp) paces it over DDS,
// in lockstep or on the wall clock; the batch runner (supervisor/src/batch_run.cpp) drives the
// same object in one process, so a run without DDS gives the DDS lockstep run's numbers.
//
// One step k, whoever drives it:
//   set_wrench(k) → fill_records(k) (publish them) → offer() every command that came →
//   if in safe stop: ignore(); else decide() → apply() or count_late() → step().

#include "command_arbiter.hpp"
#include "hil/dds/wire.hpp"
#include "hil/plant/machine.hpp"
#include "hil/plant/plant.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hil::plant {

// The plant's own options (the launcher's contract: plant_node.cpp puts them on the command line).
struct PlantOptions {
  std::string robot = "arrow";
  std::string timing = "lockstep";
  unsigned long long seed = 1;
  double step_timeout_s = 1.0;
  MachineOptions machine;  // the scenario's `plant:` parameters (hil/plant/machine.hpp)
  bool wait_wrench_horizon = false;
  std::vector<double> start_pose;  // operational coordinates (m, rad); empty: home
  int rt_priority = 0;  // realtime: SCHED_FIFO priority of the stepping thread (0: normal scheduling)
  // Lockstep: before step 0, wait (at most the step timeout) until this controller's commands
  // reach the plant, so that the first step is the strongest one's.
  std::string first_owner;
};

// The simulator's configuration from the options: robot defaults, mismatch and encoder seeded by
// --seed. Throws std::invalid_argument naming the option at fault.
PlantConfig make_plant_config(const PlantOptions& options);
// The simulated machine the plant steps, as hil-plant builds it; throws std::invalid_argument
// naming the option (and the scenario key) at fault.
PlantSimulator build_simulator(const PlantOptions& options);

// Contact-wrench segments received from the supervisor (or a tool), and the horizon up to which
// its schedule is complete. Segment semantics (SYSTEM contract):
//   active at t  ⇔  apply_time ≤ t  and  (duration > 0 ? t < apply_time + duration
//                                                      : no later duration-0 segment of the same
//                                                        source has started by t — "until replaced")
// A segment with the id of a stored one replaces it. apply_time < 0 means "from the plant's
// current time". Times are compared with a 1 ns tolerance, since the supervisor and the plant
// compute k·period in different ways. Not thread-safe by itself (PlantNode guards it).
class WrenchSchedule {
 public:
  static constexpr double kTimeTolerance = 1e-9;  // s
  static constexpr std::size_t kSourceLength = 32;

  WrenchSchedule();
  // False (and nothing stored) for a non-finite segment, a negative duration, or one beyond the
  // bounds of robots::kMaxContact* (force, torque, duration).
  bool add(std::uint64_t id, double apply_time, double duration, const hil::robots::Wrench& wrench,
           std::string_view source, double now_s);
  // A contact-wrench message as it comes off the wire: a segment, or a "horizon".
  bool add(const wire::ContactWrench& message, double now_s);
  // A "horizon" message: the schedule is complete for every t < horizon_s.
  void extend_horizon(double horizon_s);
  [[nodiscard]] double horizon() const noexcept { return horizon_; }
  // True once every segment that can be active at t is known.
  [[nodiscard]] bool complete_at(double t) const noexcept { return horizon_ > t + kTimeTolerance; }
  // Sum of the segments active at t.
  [[nodiscard]] hil::robots::Wrench at(double t) const noexcept;
  // Forgets segments that can no longer be active at any time ≥ t.
  void prune(double t);
  [[nodiscard]] std::size_t size() const noexcept { return segments_.size() - first_; }

 private:
  struct Segment {
    std::uint64_t id = 0;
    double start = 0.0;
    double duration = 0.0;
    hil::robots::Wrench wrench = hil::robots::Wrench::Zero();
    std::array<char, kSourceLength + 1> source{};
    bool drop = false;  // prune's decision
  };
  [[nodiscard]] bool active(const Segment& s, double t) const noexcept;
  std::vector<Segment> segments_;  // by start time; [0, first_) are dropped ones not yet let go of
  std::size_t first_ = 0;
  double horizon_ = -1.0 / 0.0;
};

class PlantLoop {
 public:
  // Builds the simulator and its initial state (throws std::invalid_argument naming the option).
  // `lease_ns`: a controller silent this long is not live (the arbiter's lease).
  PlantLoop(const PlantOptions& options, std::int64_t lease_ns);

  [[nodiscard]] const PlantSimulator& sim() const noexcept { return sim_; }
  [[nodiscard]] const PlantState& state() const noexcept { return state_; }
  [[nodiscard]] bool safe_stop() const noexcept { return state_.safe_stop(); }
  [[nodiscard]] double sim_time(std::uint64_t k) const noexcept { return static_cast<double>(k) * sim_.period_s(); }
  [[nodiscard]] std::uint64_t steps_done() const noexcept { return steps_done_; }
  // RUN_REARM: clears a latched safe stop; false if there was none.
  bool rearm() { return sim_.rearm(state_); }
  void reset_run() { arbiter_.reset_run(); }

  // ---- the wrench of the step
  [[nodiscard]] WrenchSchedule& wrenches() noexcept { return wrenches_; }
  // The schedule's wrench at step k applied over the next step (the caller holds any lock on it).
  void set_wrench(std::uint64_t k);

  // ---- the records of step k (the state at t_k and what was applied over k−1 → k)
  void fill_records(std::uint64_t k, bool lockstep);
  // Only the joint state, e.g. wire::kNoStep between runs.
  void fill_joint_state(std::uint64_t k, double t, std::uint32_t flags);
  [[nodiscard]] const wire::JointState& joint_state() const noexcept { return joint_msg_; }
  [[nodiscard]] const wire::PlantTruth& truth() const noexcept { return truth_msg_; }

  // ---- whose answer
  // Every command that came (`step`: the newest step published; `writer`: the middleware's id of
  // its writer, 0 unknown). An answer of the owner to a step before `step` is counted stale; what
  // the arbiter refuses (Intake) is counted, logged (rate-limited) and never applied.
  void offer(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::int64_t source_ns, std::uint64_t step,
             std::uint64_t writer = 0);
  [[nodiscard]] const CommandArbiter& arbiter() const noexcept { return arbiter_; }
  [[nodiscard]] bool owner_answered(std::uint64_t k, std::int64_t now_ns) const { return arbiter_.owner_answered(k, now_ns); }
  [[nodiscard]] Decision decide(std::uint64_t k, std::int64_t now_ns, bool allow_failover_now = false) {
    return arbiter_.decide(k, now_ns, allow_failover_now);
  }

  // ---- what the step applies
  // The decided command (validated, saturated, or refused and the previous one held).
  // `latency_us` is recorded with it when it is applied; `now_ns` only names the owner in a log line.
  void apply(const Decision& decision, double latency_us, std::int64_t now_ns);
  // No answer: the previous command is held and the step counted late.
  void count_late(std::uint64_t k, bool lockstep, double step_timeout_s);
  // In safe stop: a decided command (if any) is counted ignored, nothing is applied.
  void ignore(const Decision& decision);
  // Integrates one period. True when a safe stop latched in it.
  bool step();
  // Real time: how late the loop woke for the step being taken (PlantTruth.tick_lateness_us of the
  // state it makes). Lockstep never sets it.
  void note_tick_lateness(double us) noexcept { tick_lateness_us_ = us; }

  // ---- counters of the run
  [[nodiscard]] std::uint64_t late() const noexcept { return late_; }
  [[nodiscard]] std::uint64_t failover() const noexcept { return failover_; }
  [[nodiscard]] std::uint64_t stale() const noexcept { return stale_; }
  // Refused at intake (malformed, future, duplicate, forged) or at application (not finite, sizes).
  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return refused_ + state_.counters.commands_rejected_non_finite + state_.counters.commands_rejected_size;
  }
  [[nodiscard]] std::uint64_t refused(Intake why) const noexcept { return refused_by_[static_cast<std::size_t>(why)]; }
  [[nodiscard]] std::uint64_t saturated() const noexcept { return state_.counters.commands_saturated; }
  // The counters as the plant's log and final status say them.
  [[nodiscard]] std::string counters_text() const;
  // The SAFE_STOP report of a latched safe stop.
  [[nodiscard]] std::string safe_stop_text() const;

 private:
  void hold();

  PlantOptions options_;
  PlantSimulator sim_;
  PlantState state_;
  WrenchSchedule wrenches_;
  CommandArbiter arbiter_;

  // Samples, filled in place (no allocation in the loop once sized).
  wire::JointState joint_msg_;
  wire::PlantTruth truth_msg_;

  // What the last step applied, for the flags and the wire.
  std::uint64_t applied_answer_ = 0;
  std::string applied_owner_;
  wire::DiagnosticValues applied_diagnostics_;  // the applied command's, held with it
  double applied_latency_us_ = 0.0;
  double tick_lateness_us_ = 0.0;
  bool last_step_held_ = false;
  bool last_step_failover_ = false;  // a standby's answer stood in for the owner's
  bool was_failing_over_ = false;

  std::uint64_t late_ = 0;      // steps the owner's answer missed (held, or a failover step)
  std::uint64_t failover_ = 0;  // of those, steps a standby's answer was applied
  std::uint64_t stale_ = 0;
  std::uint64_t refused_ = 0;
  std::array<std::uint64_t, 6> refused_by_{};  // by Intake
  std::uint64_t steps_done_ = 0;

  // Rate limiting of per-command warnings: the first at once, then one summary per second.
  struct RateLimit {
    std::int64_t last_ns = 0;
    std::uint64_t suppressed = 0;
  };
  RateLimit reject_log_;
  RateLimit refuse_log_;
  RateLimit saturate_log_;
  RateLimit late_log_;
};

}  // namespace hil::plant
