#pragma once
// The controller process (hil-controller): one control law of the papers on DDS.
//
// Endpoints
//   JointState reader       profiles::joint_state(loop_timing(timing, period, step timeout)),
//                           in lockstep with a history of 4096 samples so that a standby that
//                           lags the owner still sees every joint state (controller_node.cpp)
//   TrajectoryChunk reader  profiles::trajectory(): reliable, transient-local, so a controller
//                           started late (a swap) gets the plan from the plant's time on
//   TorqueCommand writer    profiles::torque_command(timing): shared; the strength rides in each
//                           command and the plant picks the strongest live one (command_arbiter.hpp)
//   NodeStatus + RunControl through dds::Node (the run protocol of hil/dds/node.hpp)
//
// One sample (the per-sample path; no allocation, no logging, no exceptions):
//   JointState k arrives → the reference is trajectory sample k (chunk.first_sample + i; after
//   the plan's last sample, the last one is held). In lockstep, a sample that has not arrived
//   yet is waited for, at most the step timeout, asserting liveliness meanwhile; if it still has
//   not come (and always in real time) the previous reference is held and the gap counted.
//   If JointState.applied_owner names another controller this one is a HOT STANDBY: it runs
//   law.track(applied_command), which advances every filter and adaptive gain as if owning and
//   back-calculates the integral state so that its output equals the command the plant applied
//   (see ControlLaw::track): when ownership passes to it, its first command continues from the
//   applied one. Otherwise (its own command was applied, or none yet) it runs law.step. Either
//   way it publishes a TorqueCommand answering k: the plant applies the owner's, and a standby's
//   stands in for the owner's missing ones (a failover step), so a standby always answers.
//
// Scheduled swaps (--swap-at T:NAME:STRENGTH, the same list given to every controller of a run):
// at the first joint state with sim_time >= T, only controller NAME answers: every other one
// withholds that one answer (it still computes it, so its filters and standby state advance),
// and NAME raises its strength to STRENGTH before answering. The plant then has exactly one answer
// to that step, the new owner's (whose raised strength rides in it), so the hand-over happens at
// the same step on every run, loaded machine or not. A RUN_SWAP received while running (hil swap)
// has no such guarantee: it takes effect at the first raised answer that reaches the plant.
//
// Between samples (housekeeping, at most every 10 ms): run control (RUN_SWAP / RUN_SET_STRENGTH
// addressed to this node change the strength its commands carry, live; RUN_SHUTDOWN ends the
// process with code 0), status (about every 100 ms) and the log lines of owner changes.
//
// Status: STARTING until the endpoints exist and the first trajectory chunk arrived, then READY;
// RUNNING while the plant applies this controller's commands, STANDBY while it applies another's;
// FAILED (exit code 3) when --rt-insist and a real-time setting was refused.
//   sim_time  = time of the last joint state answered; samples = joint states answered
//   offered/requested_deadline_missed = the torque writer's / joint-state reader's counts
//   late_commands = answers given while a newer joint state was already waiting (real time)
//   saturated_commands = commands with at least one actuator at its limit
//   matched_writers = joint-state writers (plants) matched
//   message = law, strength, owner, trajectory gaps and the law's diagnostics
//
// Trajectory memory: a ring of fixed capacity (profiles::trajectory().depth chunks of
// kMaxChunkSamples samples, rounded up to a power of two), filled from each chunk; samples older
// than the current step are dropped (their slots are reused).

#include "control_loop.hpp"
#include "realtime.hpp"

#include "hil/controller/law.hpp"
#include "hil/dds/plan_intake.hpp"
#include "hil/dds/node.hpp"
#include "hil/dds/participant.hpp"
#include "hil/dds/run_protocol.hpp"
#include "hil/dds/wire.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hil::controller {

// Fault injection (--delay-answer K:MICROSECONDS): the answer to joint state K is published that
// much later, so that tests can make a known step late. Not for runs.
struct AnswerDelay {
  std::uint64_t sequence = 0;
  std::chrono::microseconds delay{0};
};

// "K:MICROSECONDS" (K >= 0, MICROSECONDS in 1..kMaxAnswerDelayUs); throws std::invalid_argument.
inline constexpr long long kMaxAnswerDelayUs = 10'000'000;
AnswerDelay parse_answer_delay(const std::string& text);

struct ControllerOptions {
  std::string robot;               // "arrow" or "spider4"
  std::string law;                 // one of law_names(robot)
  std::string gains;               // empty: the shipped controller/gains/<robot>/<law>.yaml
  std::string robot_parameters;    // nominal model; empty: the shipped robots/<robot>/<robot>.yaml
  int strength = 10;               // ownership strength, carried by every command
  std::string timing = "lockstep";
  double step_timeout_s = 1.0;     // as the plant's --step-timeout: the lockstep deadline derives from it
  RealtimeOptions realtime;
  std::vector<ScheduledSwap> swaps;  // in time order
  std::vector<AnswerDelay> answer_delays;  // by sequence number, each at most once
};

// Adds the controller's own options (not the node options) to a command line.
void add_controller_options(CLI::App& app, ControllerOptions& options);

class ControllerNode final : public dds::RunComponent {
 public:
  // Builds the nominal model, the law (gains validated) and the endpoints. Throws
  // std::invalid_argument / GainsError / std::runtime_error with a message naming the problem.
  ControllerNode(const dds::NodeOptions& node_options, const ControllerOptions& options);
  ~ControllerNode() override;

  // Applies the real-time settings (with --rt-once-tracking, once it tracks the plant), then serves
  // joint states until RUN_SHUTDOWN or a signal. Returns the exit code: exit_ok, or
  // exit_realtime_refused when --rt-insist and a setting was refused.
  int run();

  // The pieces of run(), public so that tests can drive the node in-process.
  // Takes every trajectory chunk available into the reference memory. Real-time safe after the
  // first chunk (the ring never grows).
  std::size_t intake_trajectory() noexcept;
  // The per-sample path: takes every joint state available and answers each; returns how many.
  // It is take_and_answer() then publish_answer(), as long as joint states are waiting.
  std::size_t serve_pending() noexcept;
  // Takes the next joint state and computes its answer (reference lookup, law); false if none
  // is waiting. No allocation once the first sample has been through the middleware.
  bool take_and_answer() noexcept;
  // Writes the answer just computed. No allocation in this code; the middleware's write is
  // allocation-free with Cyclone DDS 0.10 and allocates with Fast DDS 2.9 in its default
  // configuration (measured by test_node_no_alloc).
  void publish_answer() noexcept;
  // Run control and status; returns false once RUN_SHUTDOWN was received.
  bool housekeeping();

  [[nodiscard]] const ReferenceBuffer& references() const noexcept { return references_; }
  [[nodiscard]] const ControlLoop& loop() const noexcept { return *loop_; }
  [[nodiscard]] const std::string& name() const { return node_.name(); }

 private:
  // The run protocol's verbs a controller answers.
  void set_strength(std::uint32_t strength, bool swap) override;
  void timed_swap(const std::string& to, std::uint32_t strength, double at_s) override;
  void shutdown() override;

  const Reference* reference_for(std::uint64_t k) noexcept;
  // Before answering a joint state at `sim_time`: applies the scheduled and timed swaps due by then.
  void apply_swap_schedule(double sim_time) noexcept;
  // While idle: a command answering nothing (wire::kAnswersNothing), so ownership is settled on
  // the strongest controller before a run's first step, and liveliness is asserted.
  void announce();
  void update_status();

  ControllerOptions options_;
  dds::Node node_;
  dds::RunProtocol protocol_{node_, *this};
  std::unique_ptr<robots::Robot> nominal_;
  std::unique_ptr<ControlLaw> law_;
  std::unique_ptr<ControlLoop> loop_;
  dds::LoopTiming timing_;
  bool lockstep_ = true;
  std::unique_ptr<dds::Reader<wire::JointState>> joint_states_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_;
  std::unique_ptr<dds::Writer<wire::TorqueCommand>> commands_;
  ReferenceBuffer references_;
  dds::PlanIntake plan_intake_;  // only the planner's chunks, in order

  // Per-sample scratch, allocated once.
  wire::JointState joint_state_;
  wire::TrajectoryChunk chunk_;
  Reference held_;                  // the reference of the last answer (held over a gap)
  bool have_held_ = false;

  // Counters of the per-sample path (read by housekeeping).
  std::uint64_t answered_ = 0, owned_ = 0, tracked_ = 0, saturated_ = 0, late_ = 0;
  std::uint64_t reference_gaps_ = 0, unanswered_ = 0, refused_writes_ = 0, bad_samples_ = 0;
  std::uint64_t bad_chunks_ = 0, skipped_ = 0, last_sequence_ = 0;
  double last_sim_time_ = 0.0;
  bool seen_joint_state_ = false;
  bool last_standby_ = false;
  SwapSchedule swap_schedule_;  // the scenario's --swap-at, and timed swaps (hil swap --at)
  bool withhold_answer_ = false;    // this answer is the loser's at a scheduled swap
  std::uint64_t withheld_ = 0;
  std::size_t next_delay_ = 0;      // index into options_.answer_delays
  std::uint64_t delayed_ = 0;
  bool reported_standby_ = false, reported_owner_state_ = false;
  // Applies and reports the real-time settings; false when --rt-insist and one was refused.
  bool take_realtime();
  bool realtime_taken_ = false, realtime_refused_ = false;
  std::string plan_id_;
  bool plan_id_changed_ = false;

  std::chrono::steady_clock::time_point last_housekeeping_{}, last_status_{};
};

}  // namespace hil::controller
