#pragma once
// The live view's store (transport-free): a run's records in, what the page polls out.
//   - every sample goes through the papers' criteria (TrackingMetrics) matched with its desired
//     sample exactly as RunRecorder matches them, so the live RMSE is summary.json's;
//   - the plots get rows decimated in simulated time (50 Hz by default) in a bounded ring;
//   - ownership, flags, node states and requests become events.
// hil-view feeds it from DDS; a replay can feed it from a record (PacedFeed paces it). Every
// method may be called from any thread.

#include "hil/dds/wire.hpp"
#include "hil/supervisor/metrics.hpp"
#include "hil/supervisor/plan_matcher.hpp"
#include "hil/supervisor/scenario.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace hil::supervisor {

struct LiveViewConfig {
  std::string run_name;              // shown on the page
  std::string run_id;                // non-empty: statuses of other runs are left out
  std::string robot = "spider4";
  std::optional<double> duration_s;  // the scenario's; else the plan's (the planner's status) + settle
  double settle_s = 0.5;
  std::map<std::string, std::string> laws;  // controller -> law, as the scenario names them
  // The names of each controller's law internals (TorqueCommand.diagnostics), as summary.json's.
  std::map<std::string, std::vector<std::string>> diagnostic_names;
  double plot_rate_hz = 50.0;        // decimated rows per simulated second
  std::size_t plot_capacity = 15000; // rows kept (5 min of simulated time at 50 Hz)
  std::size_t event_capacity = 500;
};
// The view of a scenario's run: robot, duration, laws and their diagnostic names.
LiveViewConfig live_view_config(const Scenario& scenario, const std::string& run_name, const std::string& run_id);

class LiveStore {
 public:
  explicit LiveStore(LiveViewConfig config);

  void add_truth(const wire::PlantTruth& truth);
  void add_chunk(const wire::TrajectoryChunk& chunk);
  void add_status(const wire::NodeStatus& status);
  void add_command(const wire::TorqueCommand& command);
  void add_wrench(const wire::ContactWrench& wrench);
  // Something the viewer did or saw (a button's request and its answer).
  void note(const std::string& what);
  // The run's summary.json: the truths still waiting for their desired sample are recorded
  // without it, as RunRecorder::finish does, and the page shows the verdict.
  void set_summary(const nlohmann::json& summary);

  // What the page polls: the figures, and the plot rows with id >= since_row.
  [[nodiscard]] nlohmann::json state(std::uint64_t since_row) const;
  [[nodiscard]] std::uint64_t samples() const;
  [[nodiscard]] double rmse_cartesian() const;
  [[nodiscard]] bool has_summary() const;

 private:
  struct Row {
    std::uint64_t id;
    double t, cart_um;
    std::vector<double> joint, command, wrench, diag;
    double latency_us;
    std::string owner;
  };
  struct NodeView {
    wire::NodeStatus last;
    std::chrono::steady_clock::time_point seen;
  };
  struct ControllerView {
    std::string law;
    std::uint32_t strength = 0;
    double compute_us = 0;
    std::uint64_t commands = 0;
  };

  void process(const wire::PlantTruth& t, const wire::TrajectorySample* d);
  void event(double t, const std::string& what);
  [[nodiscard]] std::vector<std::string> names_for(const std::string& controller, std::size_t n) const;
  [[nodiscard]] double duration() const;

  const LiveViewConfig config_;
  mutable std::mutex mutex_;
  PlanMatcher plan_;
  TrackingMetrics metrics_;
  LatencyHistogram latency_;
  std::vector<std::uint64_t> latency_bins_;  // logarithmic, kBinsPerDecade from 1 us
  std::uint64_t truth_samples_ = 0, without_desired_ = 0;
  double sim_time_ = 0, next_row_time_ = 0;
  std::string owner_;
  bool in_safe_stop_ = false, in_failover_ = false;
  std::uint32_t flags_ = 0;
  std::uint64_t saturated_ = 0;
  std::deque<Row> rows_;
  std::uint64_t next_row_id_ = 0;
  std::deque<nlohmann::json> events_;
  std::uint64_t event_count_ = 0;
  std::map<std::string, NodeView> nodes_;
  std::map<std::string, ControllerView> controllers_;
  std::map<std::string, std::uint64_t> wrenches_by_source_;
  std::optional<double> plan_duration_;
  std::optional<nlohmann::json> summary_;
  const std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
};

// Feeds a store from a thread of its own at a chosen pace: `next` adds one record to it and
// returns that record's simulated time (nullopt: no more). speed 1: simulated time runs at the
// wall clock's pace; 2: twice as fast; 0: as fast as `next` goes.
class PacedFeed {
 public:
  PacedFeed(std::function<std::optional<double>()> next, double speed);
  ~PacedFeed();  // stops the thread
  PacedFeed(const PacedFeed&) = delete;
  PacedFeed& operator=(const PacedFeed&) = delete;
  [[nodiscard]] bool done() const { return done_; }
  void stop();

 private:
  std::atomic<bool> stop_{false}, done_{false};
  std::thread thread_;
};

}  // namespace hil::supervisor
