#pragma once
// The record of one run, transport-free: the plant's records (PlantTruth) and the plan
// (trajectory chunks) in, the papers' criteria, the swap and failover windows, events,
// signals.csv and summary.json out. hil-supervisor feeds it from DDS; the batch runner
// (batch_run.hpp) from the plant loop in the same process, so both write the same results.

#include "hil/dds/wire.hpp"
#include "hil/supervisor/metrics.hpp"
#include "hil/supervisor/plan_matcher.hpp"
#include "hil/supervisor/run_outcome.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/topic_record.hpp"
#include "hil/robots/robot.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hil::supervisor {

struct EventRecord {
  double time;
  std::string what;
};

// What only the transport knows, for summary.json: the nodes' last status, the middleware's
// counters, who else was on the domain, where the run ran (the wall-clock keys, record.hpp), and
// the plant's own counts of late and rejected commands.
struct RunFacts {
  std::string run_id;
  int domain = -1;
  nlohmann::json nodes = nlohmann::json::object();
  std::uint64_t deadline_misses = 0;
  std::uint64_t rejected_commands = 0;  // the plant's
  std::uint64_t late_commands = 0;      // the plant's
  nlohmann::json foreign_participants = nlohmann::json::array();
  nlohmann::json joined_controllers = nlohmann::json::array();
  nlohmann::json scheduling = nullptr;
  nlohmann::json security = nullptr;  // the DDS Security folder of a secured run
  nlohmann::json refused_chunks = nullptr;  // trajectory chunks the supervisor refused, by reason (PlanIntake)
  double wall_time_s = 0.0;
  // A run that did not complete was stopped on purpose (Ctrl-C, a signal, a shutdown request),
  // not by a fault: summary.json's outcome (run_outcome.hpp).
  bool interrupted = false;
};

class RunRecorder {
 public:
  // Opens OUT/signals.csv (throws std::runtime_error naming it) unless `signals_csv` is false,
  // and, with `record_topics`, OUT/record.sqlite (RecordError).
  RunRecorder(const Scenario& scenario, const std::string& out, bool record_topics = true, bool signals_csv = true);
  ~RunRecorder();

  // Every topic of the run (OUT/record.sqlite, unless the scenario or the batch runner turned it
  // off): the truths and chunks given here go in as they come; the transport adds what only it
  // sees.
  void record_command(const wire::TorqueCommand& c) {
    if (topics_) topics_->command(c);
  }
  void record_wrench(const wire::ContactWrench& w) {
    if (topics_) topics_->wrench(w);
  }
  void record_run_control(const wire::RunControl& rc, bool sent) {
    if (topics_) topics_->run_control(rc, sent);
  }
  void record_status(const wire::NodeStatus& s) {
    if (topics_) topics_->status(s);
  }

  // ---- the plan
  void add_chunk(const wire::TrajectoryChunk& chunk);
  [[nodiscard]] double step() const { return plan_.step(); }

  // ---- the run
  // The run's length: expected samples = round(duration / step).
  void start(double duration_s);
  // One plant record, in order. Scheduled swaps are recorded at their step.
  void record(const wire::PlantTruth& truth);
  // A hand-over to `name` at the current time, at `strength`: scheduled (at its step) or
  // requested (by a tool, when the request arrived; `at_s` > 0: for the step at that time).
  void swap_to(const std::string& name, bool requested, int strength, double at_s = 0.0);
  // Whether a requested swap to `name` has taken effect (the plant applies it).
  [[nodiscard]] bool swap_effective(const std::string& name) const { return owner_ == name; }
  // Something seen on the wall clock (node states, requests): observed_events.
  void observe(const std::string& what) { observed_events_.push_back({sim_time_, what}); }
  void injected_wrench() { ++injected_wrenches_; }
  void set_milling_segments(std::size_t n) { milling_segments_ = n; }

  [[nodiscard]] const std::string& owner() const { return owner_; }
  [[nodiscard]] double sim_time() const { return sim_time_; }
  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] std::uint64_t samples() const { return truth_samples_; }
  [[nodiscard]] std::uint64_t expected_samples() const { return expected_steps_; }
  [[nodiscard]] double rmse_cartesian() const { return metrics_.rmse_cartesian(); }
  // Ownership strength by controller name: the scenario's, then as swaps raised them.
  [[nodiscard]] const std::map<std::string, int>& strengths() const { return strengths_; }

  // Writes summary.json (and closes signals.csv), prints the result lines; returns 0 when the
  // run is ok, 1 otherwise. `failure`: why the run did not complete ("" when it did).
  int finish(bool completed, const std::string& failure, const RunFacts& facts);

 private:
  // A run of steps in which the owner's answers were missing and a hot standby's stood in (the
  // plant's FLAG_FAILOVER), from its first such step to the next step without the flag.
  struct FailoverRecord {
    double at_s = 0;                // sim time of the first step a standby's answer was applied
    double silent_from_s = 0;       // of the first step the owner's answer was missing
    std::string owner, standby;
    std::uint64_t held_before = 0;  // steps held (answer missing) just before it: periods to failover − 1
    std::uint64_t steps = 0;
    std::string ended;              // "the owner answered again", "<standby> became the owner", ...
    std::optional<double> until_s;  // sim time of the step that ended it
    double peak_cartesian_error = 0;  // from the first held step to the swap window after the end
  };

  struct SwapRecord {
    double time = 0;
    std::string from, to;
    double peak_cartesian_error = 0;         // over the swap window after the swap
    double peak_cartesian_error_before = 0;  // over the window before it, under the old owner
    std::optional<double> effective;         // when the plant first applied the new owner's command
    double peak_command_jump = 0;            // largest one-step change of any actuator command
    bool requested = false;                  // by hil swap, not the scenario
    std::optional<double> at;                // hil swap --at: the simulated time asked for
  };

  void track_failover(const wire::PlantTruth& t, double cart);
  void add_encoder_errors(const wire::PlantTruth& t, const wire::TrajectorySample& d);
  // Records one truth with its desired sample (nullptr: it never came), in order (plan_):
  // everything but the counts of what arrived, which record() keeps as it arrives.
  void process(const wire::PlantTruth& t, const wire::TrajectorySample* d);
  void write_csv(const wire::PlantTruth& t, const wire::TrajectorySample& d);
  [[nodiscard]] nlohmann::json criteria(const TrackingMetrics& m) const;

  const Scenario scenario_;
  const std::string out_;
  std::map<std::string, int> strengths_;
  TrackingMetrics metrics_;
  // The papers' way (ARROW eq. 55-58, SPIDER4 eq. 57-60 from the encoders): desired against
  // the encoder readings, and against the pose the nominal kinematics (the controllers' model)
  // make of them; the true-state metrics above are what only a simulation can know.
  TrackingMetrics encoder_metrics_;
  std::unique_ptr<robots::Robot> nominal_;
  robots::PoseVector encoder_pose_;  // last estimate: the next step's start
  bool encoder_pose_valid_ = false;
  std::uint64_t encoder_kinematics_failures_ = 0;
  int encoder_kinematics_iterations_ = 0;  // the most any step needed
  std::vector<SwapRecord> swaps_;
  // The applied law's internals (ControlLaw::diagnostic_names: RISE FF AG's K_s and Λ2, PID's
  // integral, ...) and its commands per actuator (the papers' Figs. 14, 19, 24), their range over
  // the steps each controller's command was applied.
  struct DiagnosticRange {
    std::string law;                 // empty: a controller the scenario does not name
    std::vector<std::string> names;  // the law's; diag<i> where unknown
    std::vector<double> min, max;
    std::uint64_t steps = 0;
    std::vector<double> command_min, command_max;
  };
  std::map<std::string, DiagnosticRange> diagnostics_;  // by controller name
  void add_diagnostics(const wire::PlantTruth& t);
  std::size_t next_scheduled_swap_ = 0;
  std::uint64_t truths_without_desired_ = 0;  // not in the metrics: reported
  std::uint64_t unrequested_owner_changes_ = 0;
  std::vector<std::string> unrequested_changes_;  // the first few, for the summary
  std::vector<FailoverRecord> failovers_;
  std::uint64_t failover_steps_ = 0;
  bool in_failover_ = false;
  std::uint64_t held_run_ = 0;  // consecutive held steps up to the current truth
  double held_peak_ = 0;
  double held_from_s_ = 0;
  double failover_peak_until_ = -1;
  std::vector<EventRecord> events_;           // from the plant's record: the same on every lockstep run
  std::vector<EventRecord> observed_events_;  // as the wall clock brought them: node states, requests
  LatencyHistogram latency_us_;
  LatencyHistogram tick_lateness_us_;  // the plant's, real time only
  double worst_tick_lateness_us_ = -1.0;
  double worst_tick_lateness_at_s_ = 0.0;
  std::deque<std::pair<double, double>> recent_errors_;  // (time, Cartesian error) of the last swap window
  wire::ActuatorValues previous_command_;
  std::ofstream csv_;
  bool csv_header_ = false;
  std::unique_ptr<TopicRecord> topics_;
  // The truths matched with their desired samples, in order; calls process().
  PlanMatcher plan_;
  std::string owner_;
  double sim_time_ = 0.0;
  double duration_ = 0.0;
  std::uint64_t expected_steps_ = 0;
  std::uint64_t truth_samples_ = 0;
  std::uint64_t saturation_count_ = 0;
  int safe_stops_ = 0;
  bool in_safe_stop_ = false;
  std::size_t milling_segments_ = 0;
  std::size_t injected_wrenches_ = 0;
};

}  // namespace hil::supervisor
