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
// The step itself (wrench, records, arbiter, apply or hold, integrate) is PlantLoop's
// (plant_loop.hpp), which the batch runner drives in one process; this node paces it and owns the
// endpoints, run control and status.

#include "plant_loop.hpp"
#include "hil/dds/node.hpp"
#include "hil/dds/run_protocol.hpp"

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

// The plant's command line (PlantOptions: plant_loop.hpp), and the options as that command line
// (what add_plant_options parses back into the same values).
void add_plant_options(CLI::App& app, PlantOptions& options);
std::vector<std::string> plant_arguments(const PlantOptions& options);

// Percentiles of the realtime loop's wake-up lateness.
struct JitterSummary {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  std::size_t samples = 0;
};
JitterSummary summarize_jitter(std::vector<double> lateness_us);

class PlantNode final : public dds::RunComponent {
 public:
  // Builds the simulator (throws std::invalid_argument naming the option) and the endpoints.
  PlantNode(const PlantOptions& options, const dds::NodeOptions& node_options);
  ~PlantNode() override;
  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  // Runs the protocol until RUN_SHUTDOWN or a stop signal. Returns the exit code (dds::ExitCode).
  int run();

 private:
  // The run protocol's verbs a plant answers; between steps and while idle alike.
  void start(double duration_s) override;
  void stop() override;
  void rearm() override;
  void shutdown() override;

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
  // After PlantLoop::step: the SAFE_STOP report when a safe stop latched in it.
  void after_step(bool latched);
  // Fills and publishes the NodeStatus; unless forced, at most every 100 ms.
  void update_status(bool force = false);
  void on_wrench_data();
  void finish_run(std::uint64_t steps);
  [[nodiscard]] std::string counters_text();

  PlantOptions options_;
  dds::LoopTiming timing_;
  PlantLoop loop_;
  bool lockstep_ = true;

  dds::Node node_;
  dds::RunProtocol protocol_{node_, *this};
  std::uint64_t pending_steps_ = 0;  // a RUN_START taken, to step once the command queue is read
  bool stop_stepping_ = false;  // a RUN_STOP taken during the run
  std::unique_ptr<dds::Writer<wire::JointState>> joint_writer_;
  std::unique_ptr<dds::Writer<wire::PlantTruth>> truth_writer_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> command_reader_;
  std::unique_ptr<dds::Reader<wire::ContactWrench>> wrench_reader_;

  // Wrenches are taken on the middleware thread as they arrive, so a burst of segments larger
  // than the reader's history is not lost while the loop is busy.
  std::mutex wrench_mutex_;
  std::condition_variable wrench_cv_;
  // (the schedule itself is the loop's: loop_.wrenches())
  std::atomic<dds::Reader<wire::ContactWrench>*> wrench_reader_ready_{nullptr};
  // Set by the middleware thread when contact wrenches arrive; the main thread takes them.
  std::atomic<bool> wrench_pending_{true};
  std::atomic<std::int64_t> last_command_arrival_ns_{0};
  std::atomic<double> now_sim_s_{0.0};  // for wrenches with apply_time < 0 ("from now")

  wire::TorqueCommand command_msg_;  // filled in place (no allocation in the loop once sized)
  std::int64_t batch_newest_source_ns_ = 0;  // of the commands taken since the last decision
  std::uint64_t last_published_ = 0;
  std::atomic<std::uint64_t> refused_wrenches_{0};  // contact wrenches WrenchSchedule refused
  bool writers_gone_ = false;  // lockstep: a step timed out with no live command writer

  // Counters of the run (the step's own are the loop's).
  std::uint64_t overruns_ = 0;
  std::uint64_t write_failures_ = 0;
  std::uint64_t offered_deadline_base_ = 0;
  std::uint64_t requested_deadline_base_ = 0;
  std::vector<double> lateness_us_;
  std::vector<double> work_us_;  // realtime: wake-up to ready-to-sleep, per period
  JitterSummary jitter_;
  bool ran_ = false;
  bool running_ = false;
  std::int64_t last_status_ns_ = 0;
  std::int64_t last_idle_state_ns_ = 0;
};

}  // namespace hil::plant
