#pragma once
// The plant process: PlantSimulator (the transport-free machine) behind DDS.
//
// One run, as the supervisor drives it (dds/include/hil/dds/node.hpp, the run protocol):
//   READY (matched_writers = torque-command writers matched) → RUN_START(value = duration s)
//   → RUNNING / SAFE_STOP while stepping k = 0 .. round(duration / period) − 1 → DONE, then the
//   status keeps going until RUN_SHUTDOWN or SIGINT/SIGTERM.
//
// Per step k the plant publishes JointState k and PlantTruth k (the state at t_k = k·period and
// what was applied over the step k−1 → k), obtains the command that answers k, applies it through
// PlantSimulator::apply_command (validated, saturated, held) and steps to k+1.
// Whose answer: the CommandArbiter's (command_arbiter.hpp), fed every command on the wire.
//   lockstep: waits until the owner has answered k (older answers are discarded) up to
//             --step-timeout; then a standby's answer to k stands in (a failover step), or the
//             previous command is held and counted late. No wait when no command writer is
//             matched; at most one liveliness lease when every matched writer has lost its
//             liveliness after one had been alive (a dead controller must not cost a full timeout
//             per step, but a standby needs a step to be seen alive).
//   realtime: steps on CLOCK_MONOTONIC ticks (clock_nanosleep, TIMER_ABSTIME) at the robot's
//             period and applies the owner's answer to the last published state present at the
//             tick; none → held and counted late, and once the owner has been silent for
//             --failover-after periods a standby's answer stands in. Overruns and wake-up jitter
//             are measured.
// In safe stop the plant ignores commands and does not wait for them.

#include "command_arbiter.hpp"
#include "hil/dds/node.hpp"
#include "hil/plant/plant.hpp"

#include <CLI/CLI.hpp>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace hil::plant {

// The plant's own command-line options (the launcher's contract; the node options come from
// dds::add_node_options).
struct PlantOptions {
  std::string robot = "arrow";
  std::string timing = "lockstep";
  unsigned long long seed = 1;
  double step_timeout_s = 1.0;
  double mass_scale = 1.0;
  double inertia_scale = 1.0;
  double geometry_offset_m = 0.0;
  double encoder_noise_counts = 0.0;
  bool no_friction = false;
  bool wait_wrench_horizon = false;
  std::vector<double> start_pose;  // operational coordinates (m, rad); empty: home
  int watchdog_periods = 0;  // 0: the default for the timing (default_watchdog_periods)
  int rt_priority = 0;  // realtime: SCHED_FIFO priority of the stepping thread (0: normal scheduling)
  // Lockstep: before step 0, wait (at most the step timeout) until this controller's commands
  // reach the plant, so that the first step is the strongest one's.
  std::string first_owner;
  // The standby's answer replaces the owner's missing one from this many consecutive missing
  // answers on (command_arbiter.hpp); 0: never, the owner's last command is held until its lease.
  int failover_after_missing = 2;
};

void add_plant_options(CLI::App& app, PlantOptions& options);

// The simulator's configuration from the options: robot defaults, mismatch and encoder seeded by
// --seed. Throws std::invalid_argument naming the option at fault.
PlantConfig make_plant_config(const PlantOptions& options);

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
  // False (and nothing stored) for a non-finite segment or a negative duration.
  bool add(std::uint64_t id, double apply_time, double duration, const hil::robots::Wrench& wrench,
           std::string_view source, double now_s);
  // A "horizon" message: the schedule is complete for every t < horizon_s.
  void extend_horizon(double horizon_s);
  [[nodiscard]] double horizon() const noexcept { return horizon_; }
  // True once every segment that can be active at t is known.
  [[nodiscard]] bool complete_at(double t) const noexcept { return horizon_ > t + kTimeTolerance; }
  // Sum of the segments active at t.
  [[nodiscard]] hil::robots::Wrench at(double t) const noexcept;
  // Forgets segments that can no longer be active at any time ≥ t.
  void prune(double t);
  [[nodiscard]] std::size_t size() const noexcept { return segments_.size(); }

 private:
  struct Segment {
    std::uint64_t id = 0;
    double start = 0.0;
    double duration = 0.0;
    hil::robots::Wrench wrench = hil::robots::Wrench::Zero();
    std::array<char, kSourceLength + 1> source{};
  };
  [[nodiscard]] bool active(const Segment& s, double t) const noexcept;
  std::vector<Segment> segments_;
  double horizon_ = -1.0 / 0.0;
};

// Percentiles of the realtime loop's wake-up lateness.
struct JitterSummary {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  std::size_t samples = 0;
};
JitterSummary summarize_jitter(std::vector<double> lateness_us);

class PlantNode {
 public:
  // Builds the simulator (throws std::invalid_argument naming the option) and the endpoints.
  PlantNode(const PlantOptions& options, const dds::NodeOptions& node_options);
  ~PlantNode();
  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  // Runs the protocol until RUN_SHUTDOWN or a stop signal. Returns the exit code (0).
  int run();

 private:
  enum class Control { proceed, stop_stepping, shutdown };
  struct Answer {
    bool found = false;
    bool interrupted = false;
    Control control = Control::proceed;
  };

  void run_steps(std::uint64_t steps);
  void run_lockstep(std::uint64_t steps);
  void await_first_owner();
  void run_realtime(std::uint64_t steps);
  // Run control during a run (REARM, STOP, SHUTDOWN; signals); START is refused while running.
  Control service_control();
  void publish_step(std::uint64_t k);
  // While no run steps: a joint state numbered wire::kNoStep, every 50 ms (see wire.hpp).
  void publish_idle_state();
  void fill_joint_state(std::uint64_t k, double t, std::uint32_t flags);
  // Every command on the wire into the arbiter; the owner's answers to steps before `step`
  // are counted stale.
  void take_commands(std::uint64_t step);
  // When the decided answer arrived, on this process's clock (command_latency_us).
  [[nodiscard]] std::int64_t arrival_of(const Decision& d) const;
  // Sets the wrench of step k from the schedule (after waiting for its horizon in lockstep).
  bool prepare_wrench(std::uint64_t k, Control& control);
  Answer wait_for_answer(std::uint64_t k, std::int64_t published_ns);
  // Applies one command answering k (or counts it ignored in safe stop) and logs the verdict.
  void apply(const Decision& decision, std::int64_t published_ns);
  void drain_ignored_commands(std::uint64_t k);
  void count_late(std::uint64_t k);
  // Bookkeeping after PlantSimulator::step: counters, and the SAFE_STOP report when it latched.
  void after_step(bool was_safe_stop);
  // Fills and publishes the NodeStatus; unless forced, at most every 100 ms.
  void update_status(bool force = false);
  void on_wrench_data();
  void finish_run(std::uint64_t steps);
  [[nodiscard]] std::string counters_text();
  [[nodiscard]] double sim_time(std::uint64_t k) const { return static_cast<double>(k) * sim_.period_s(); }

  PlantOptions options_;
  PlantSimulator sim_;
  PlantState state_;
  dds::LoopTiming timing_;
  bool lockstep_ = true;

  dds::Node node_;
  std::unique_ptr<dds::Writer<wire::JointState>> joint_writer_;
  std::unique_ptr<dds::Writer<wire::PlantTruth>> truth_writer_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> command_reader_;
  std::unique_ptr<dds::Reader<wire::ContactWrench>> wrench_reader_;

  // Wrenches are taken on the middleware thread as they arrive, so a burst of segments larger
  // than the reader's history is not lost while the loop is busy.
  std::mutex wrench_mutex_;
  std::condition_variable wrench_cv_;
  WrenchSchedule wrenches_;
  std::atomic<dds::Reader<wire::ContactWrench>*> wrench_reader_ready_{nullptr};
  // Set by the middleware thread when contact wrenches arrive; the main thread takes them.
  std::atomic<bool> wrench_pending_{true};
  std::atomic<std::int64_t> last_command_arrival_ns_{0};
  std::atomic<double> now_sim_s_{0.0};  // for wrenches with apply_time < 0 ("from now")

  // Samples, filled in place (no allocation in the loop once sized).
  wire::JointState joint_msg_;
  wire::PlantTruth truth_msg_;
  wire::TorqueCommand command_msg_;
  CommandArbiter arbiter_;
  std::int64_t batch_newest_source_ns_ = 0;  // of the commands taken since the last decision
  hil::robots::ActuatorVector command_forces_;

  // What the last step applied, for the flags and the wire.
  std::uint64_t applied_answer_ = 0;
  std::string applied_owner_;
  wire::DiagnosticValues applied_diagnostics_;  // the applied command's, held with it
  double applied_latency_us_ = 0.0;
  bool last_step_held_ = false;
  bool last_step_failover_ = false;  // a standby's answer stood in for the owner's
  bool was_failing_over_ = false;
  bool seen_alive_writer_ = false;

  // Counters of the run.
  std::uint64_t late_ = 0;       // steps the owner's answer missed (held, or a failover step)
  std::uint64_t failover_ = 0;   // of those, steps a standby's answer was applied
  std::uint64_t stale_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t write_failures_ = 0;
  std::uint64_t steps_done_ = 0;
  std::uint64_t offered_deadline_base_ = 0;
  std::uint64_t requested_deadline_base_ = 0;
  std::vector<double> lateness_us_;
  std::vector<double> work_us_;  // realtime: wake-up to ready-to-sleep, per period
  JitterSummary jitter_;
  bool ran_ = false;
  bool running_ = false;
  bool shutdown_requested_ = false;
  std::int64_t last_status_ns_ = 0;
  std::int64_t last_idle_state_ns_ = 0;

  // Rate limiting of per-command warnings: the first at once, then one summary per second.
  struct RateLimit {
    std::int64_t last_ns = 0;
    std::uint64_t suppressed = 0;
  };
  RateLimit reject_log_;
  RateLimit saturate_log_;
  RateLimit late_log_;
};

}  // namespace hil::plant
