#include "hil/supervisor/live_view.hpp"

#include "hil/controller/law.hpp"
#include "hil/robots/robot.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hil::supervisor {

namespace {
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// RunRecorder's: a truth whose desired sample has not come after this much simulated time is
// recorded without it (a dead planner).
// The round-trip histogram: logarithmic bins from 1 us to 1 s.
constexpr int kBinsPerDecade = 20;
constexpr int kDecades = 6;

std::vector<double> to_vector(const auto& v) {
  std::vector<double> out(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = v[i];
  return out;
}

// The names of a law's internals, from the law itself (its gains decide which there are).
std::optional<std::vector<std::string>> law_names(const std::string& robot, const std::string& law,
                                                  const std::string& gains) {
  try {
    const auto nominal = robots::make_robot(robot);
    return controller::make_law(robot, law, gains, *nominal)->diagnostic_names();
  } catch (const std::exception& e) {
    spdlog::debug("the names of law {}'s diagnostics are unknown ({})", law, e.what());
    return std::nullopt;
  }
}
}  // namespace

LiveViewConfig live_view_config(const Scenario& s, const std::string& run_name, const std::string& run_id) {
  LiveViewConfig c;
  c.run_name = run_name;
  c.run_id = run_id;
  c.robot = s.robot;
  c.duration_s = s.duration_s;
  c.settle_s = s.settle_s;
  for (const auto& ctl : s.controllers) {
    c.laws[ctl.name] = ctl.law;
    if (auto names = law_names(s.robot, ctl.law, ctl.gains)) c.diagnostic_names[ctl.name] = *names;
  }
  return c;
}

// ---------------------------------------------------------------- the store

LiveStore::LiveStore(LiveViewConfig config)
    : config_(std::move(config)),
      plan_([this](const wire::PlantTruth& t, const wire::TrajectorySample* d) { process(t, d); }),
      metrics_(error_definition_for(config_.robot)),
      latency_bins_(static_cast<std::size_t>(kBinsPerDecade * kDecades), 0) {}

void LiveStore::add_chunk(const wire::TrajectoryChunk& c) {
  std::lock_guard lock(mutex_);
  plan_.add_chunk(c);
}

void LiveStore::add_truth(const wire::PlantTruth& t) {
  std::lock_guard lock(mutex_);
  ++truth_samples_;
  sim_time_ = t.sim_time;
  // RunRecorder's matching (plan_matcher.hpp), so the figures are summary.json's.
  plan_.add_truth(t);
}

void LiveStore::process(const wire::PlantTruth& t, const wire::TrajectorySample* d) {
  double cart = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd joint_err;
  if (d != nullptr) {
    const Eigen::VectorXd pose_err = d->pose - t.pose;
    joint_err = d->q - t.joint_positions;
    metrics_.add(pose_err, joint_err);  // every sample, in order: summary.json's figures
    cart = pose_err.head(3).norm();
  } else {
    ++without_desired_;
  }
  if (t.command_latency_us > 0) {
    latency_.add(t.command_latency_us);
    const double decade = std::log10(std::max(t.command_latency_us, 1.0));
    const auto bin = std::min<std::size_t>(latency_bins_.size() - 1, static_cast<std::size_t>(decade * kBinsPerDecade));
    ++latency_bins_[bin];
  }
  // RunRecorder's rule: only a fresh command applied as the owner's shows a new owner.
  if (t.applied_owner != owner_ && !(t.flags & (wire::kFlagFailover | wire::kFlagCommandHeld))) {
    event(t.sim_time, owner_.empty() ? "owner " + t.applied_owner : "owner " + owner_ + " -> " + t.applied_owner);
    owner_ = t.applied_owner;
  }
  const bool safe_stop = (t.flags & wire::kFlagSafeStop) != 0;
  if (safe_stop != in_safe_stop_) event(t.sim_time, safe_stop ? "plant safe stop" : "safe stop cleared");
  in_safe_stop_ = safe_stop;
  const bool failover = (t.flags & wire::kFlagFailover) != 0;
  if (failover != in_failover_) {
    event(t.sim_time, failover ? "failover: a standby's answer applied (" + t.applied_owner + ")" : "failover ended");
  }
  in_failover_ = failover;
  if (t.flags & wire::kFlagSaturated) ++saturated_;
  flags_ = t.flags;

  // A plot row per 1/plot_rate_hz of simulated time.
  if (t.sim_time + 1e-12 < next_row_time_ && !rows_.empty()) return;
  const double period = 1.0 / config_.plot_rate_hz;
  next_row_time_ = std::max(next_row_time_ + period, t.sim_time);
  Row r;
  r.id = next_row_id_++;
  r.t = t.sim_time;
  r.cart_um = cart * 1e6;
  if (joint_err.size() > 0) r.joint = to_vector(joint_err);
  r.command = to_vector(t.applied_command);
  r.wrench.assign(t.contact_wrench.data(), t.contact_wrench.data() + 6);
  r.diag = to_vector(t.applied_diagnostics);
  r.latency_us = t.command_latency_us;
  r.owner = t.applied_owner;
  rows_.push_back(std::move(r));
  while (rows_.size() > config_.plot_capacity) rows_.pop_front();
}

void LiveStore::event(double t, const std::string& what) {
  events_.push_back({{"t", t}, {"wall_s", std::chrono::duration<double>(Clock::now() - created_).count()},
                     {"what", what}});
  ++event_count_;
  while (events_.size() > config_.event_capacity) events_.pop_front();
}

void LiveStore::note(const std::string& what) {
  std::lock_guard lock(mutex_);
  event(sim_time_, what);
}

void LiveStore::add_status(const wire::NodeStatus& s) {
  std::lock_guard lock(mutex_);
  if (!config_.run_id.empty() && !s.run_id.empty() && s.run_id != config_.run_id) return;  // another run's
  auto [it, fresh] = nodes_.try_emplace(s.node);
  NodeView& n = it->second;
  if (fresh) {
    event(sim_time_, s.node + " (" + wire::role_name(s.role) + ", " + s.vendor + ") " + wire::state_name(s.state));
  } else if (n.last.state != s.state) {
    event(sim_time_, s.node + " " + wire::state_name(n.last.state) + " -> " + wire::state_name(s.state));
  }
  // The supervisor answers requests in its message (hil swap's, the page's): each once.
  if (s.role == wire::NodeRole::supervisor && s.message != n.last.message && !s.message.empty()) {
    event(sim_time_, "supervisor: " + s.message);
  }
  // The plan's length: the planner says it once its whole plan is out.
  if (s.role == wire::NodeRole::planner && s.sim_time > 0) plan_duration_ = s.sim_time;
  n.last = s;
  n.seen = Clock::now();
}

void LiveStore::add_command(const wire::TorqueCommand& c) {
  std::lock_guard lock(mutex_);
  auto& v = controllers_[c.controller_id];
  if (v.law.empty()) event(sim_time_, "controller " + c.controller_id + " (" + c.law + ") on the command topic");
  v.law = c.law;
  v.strength = c.strength;
  if (c.answers_sequence != wire::kAnswersNothing) {
    v.compute_us = c.compute_time_us;
    ++v.commands;
  }
}

void LiveStore::add_wrench(const wire::ContactWrench& w) {
  std::lock_guard lock(mutex_);
  ++wrenches_by_source_[w.source];
  if (w.source != "milling") {
    char text[200];
    std::snprintf(text, sizeof text, "wrench %s: %.1f %.1f %.1f N, %.2f %.2f %.2f N·m for %.3f s", w.source.c_str(),
                  w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2], w.duration);
    event(sim_time_, text);
  }
}

void LiveStore::set_summary(const json& summary) {
  std::lock_guard lock(mutex_);
  plan_.finish();
  summary_ = summary;
  event(sim_time_, std::string("summary.json written: ") + (summary.value("ok", false) ? "ok" : "NOT ok"));
}

std::uint64_t LiveStore::samples() const {
  std::lock_guard lock(mutex_);
  return truth_samples_;
}
double LiveStore::rmse_cartesian() const {
  std::lock_guard lock(mutex_);
  return metrics_.rmse_cartesian();
}
bool LiveStore::has_summary() const {
  std::lock_guard lock(mutex_);
  return summary_.has_value();
}

double LiveStore::duration() const {
  if (config_.duration_s) return *config_.duration_s;
  return plan_duration_ ? *plan_duration_ + config_.settle_s : 0.0;
}

std::vector<std::string> LiveStore::names_for(const std::string& controller, std::size_t n) const {
  std::vector<std::string> names;
  if (const auto it = config_.diagnostic_names.find(controller); it != config_.diagnostic_names.end()) names = it->second;
  for (std::size_t i = names.size(); i < n; ++i) names.push_back("diag" + std::to_string(i));
  names.resize(std::max(n, names.size()));
  return names;
}

json LiveStore::state(std::uint64_t since_row) const {
  std::lock_guard lock(mutex_);
  json s;
  s["run"] = config_.run_name;
  s["robot"] = config_.robot;
  s["wall_s"] = std::chrono::duration<double>(Clock::now() - created_).count();
  s["sim_time"] = sim_time_;
  const double dur = duration();
  s["duration"] = dur;
  s["expected_samples"] =
      plan_.step() > 0 && dur > 0 ? static_cast<std::uint64_t>(std::llround(dur / plan_.step())) : 0;
  s["samples"] = truth_samples_;
  s["lost_samples"] = plan_.lost();
  s["waiting_samples"] = plan_.waiting();
  s["samples_without_desired"] = without_desired_;
  s["metric_samples"] = metrics_.samples();
  s["rmse_cartesian_m"] = metrics_.rmse_cartesian();
  s["mse_cartesian_m"] = metrics_.mse_cartesian();
  s["rmse_joint"] = metrics_.rmse_joint();
  s["mse_joint"] = metrics_.mse_joint();
  s["max_cartesian_error_m"] = metrics_.max_cartesian();
  if (config_.robot == "arrow") s["rmse_rotational_deg"] = metrics_.rmse_rotational() * 180.0 / 3.14159265358979323846;
  s["owner"] = owner_;
  s["flags"] = {{"safe_stop", (flags_ & wire::kFlagSafeStop) != 0},
                {"failover", (flags_ & wire::kFlagFailover) != 0},
                {"saturated", (flags_ & wire::kFlagSaturated) != 0},
                {"held", (flags_ & wire::kFlagCommandHeld) != 0},
                {"lockstep", (flags_ & wire::kFlagLockstep) != 0}};
  s["saturated_steps"] = saturated_;
  json ctl = json::array();
  for (const auto& [name, c] : controllers_) {
    const auto node = nodes_.find(name);
    ctl.push_back({{"name", name},
                   {"law", c.law},
                   {"strength", c.strength},
                   {"compute_us", c.compute_us},
                   {"commands", c.commands},
                   {"state", node == nodes_.end() ? "" : wire::state_name(node->second.last.state)}});
  }
  s["controllers"] = ctl;
  json nodes = json::array();
  for (const auto& [name, n] : nodes_) {
    nodes.push_back({{"name", name},
                     {"role", wire::role_name(n.last.role)},
                     {"state", wire::state_name(n.last.state)},
                     {"vendor", n.last.vendor},
                     {"sim_time", n.last.sim_time},
                     {"message", n.last.message},
                     {"silent_s", std::chrono::duration<double>(Clock::now() - n.seen).count()}});
  }
  s["nodes"] = nodes;
  json events = json::array();
  for (const auto& e : events_) events.push_back(e);
  s["events"] = events;
  s["event_count"] = event_count_;
  s["wrenches"] = wrenches_by_source_;
  const Percentiles p = latency_.percentiles();
  json bins = json::array();
  for (std::size_t i = 0; i < latency_bins_.size(); ++i) {
    if (latency_bins_[i] == 0) continue;
    bins.push_back({std::pow(10.0, static_cast<double>(i) / kBinsPerDecade), latency_bins_[i]});
  }
  s["latency_us"] = {{"p50", p.p50}, {"p99", p.p99}, {"p999", p.p999}, {"max", p.max}, {"samples", p.count},
                     {"bins", bins}, {"bins_per_decade", kBinsPerDecade}};
  const std::size_t n_diag = rows_.empty() ? 0 : rows_.back().diag.size();
  s["diag_names"] = names_for(owner_, n_diag);
  s["diag_owner"] = owner_;
  // The rows the page has not got yet (it says the id of the next one it wants).
  json rows = {{"t", json::array()}, {"cart_um", json::array()}, {"joint", json::array()}, {"command", json::array()},
               {"wrench", json::array()}, {"diag", json::array()}, {"latency_us", json::array()},
               {"owner", json::array()}};
  const std::uint64_t first = rows_.empty() ? next_row_id_ : rows_.front().id;
  const auto nan_to_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (std::size_t i = since_row > first ? since_row - first : 0; i < rows_.size(); ++i) {
    const Row& r = rows_[i];
    rows["t"].push_back(r.t);
    rows["cart_um"].push_back(nan_to_null(r.cart_um));
    rows["joint"].push_back(r.joint);
    rows["command"].push_back(r.command);
    rows["wrench"].push_back(r.wrench);
    rows["diag"].push_back(r.diag);
    rows["latency_us"].push_back(r.latency_us);
    rows["owner"].push_back(r.owner);
  }
  rows["first_id"] = std::max(first, since_row);
  rows["next_id"] = next_row_id_;
  s["rows"] = rows;
  s["summary"] = summary_ ? *summary_ : json(nullptr);
  return s;
}

// ---------------------------------------------------------------- paced feeding

PacedFeed::PacedFeed(std::function<std::optional<double>()> next, double speed) {
  thread_ = std::thread([this, next = std::move(next), speed] {
    const auto start = Clock::now();
    std::optional<double> first;
    while (!stop_) {
      const auto t = next();
      if (!t) break;
      if (!first) first = *t;
      if (speed > 0) {
        // Ahead of the wall clock: wait until the record's time has come.
        const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>((*t - *first) / speed));
        while (!stop_ && Clock::now() < due) {
          std::this_thread::sleep_for(std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(20)));
        }
      }
    }
    done_ = true;
  });
}

PacedFeed::~PacedFeed() { stop(); }

void PacedFeed::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

}  // namespace hil::supervisor
