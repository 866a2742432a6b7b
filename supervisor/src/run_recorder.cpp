#include "hil/supervisor/run_recorder.hpp"

#include "hil/supervisor/record.hpp"
#include "hil/controller/law.hpp"
#include "hil/robots/forward_kinematics.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace hil::supervisor {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kSwapWindowS = 0.5;  // the transient after a swap is measured over this

}  // namespace

// ---------------------------------------------------------------- the plan

// ---------------------------------------------------------------- the run

RunRecorder::RunRecorder(const Scenario& scenario, const std::string& out, bool record_topics, bool signals_csv)
    : scenario_(scenario),
      out_(out),
      metrics_(error_definition_for(scenario.robot)),
      encoder_metrics_(error_definition_for(scenario.robot)),
      nominal_(robots::make_robot(scenario.robot)),
      plan_([this](const wire::PlantTruth& t, const wire::TrajectorySample* d) { process(t, d); }) {
  for (const auto& c : scenario_.controllers) {
    strengths_[c.name] = c.strength;
    // The names of its law's internals, from the law itself (its gains decide which there are).
    try {
      const auto law = controller::make_law(scenario_.robot, c.law, c.gains, *nominal_);
      diagnostics_[c.name] = {c.law, law->diagnostic_names(), {}, {}, 0, {}, {}};
    } catch (const std::exception& e) {
      spdlog::warn("controller {}: the names of law {}'s diagnostics are unknown ({}); recorded as diag<i>", c.name,
                   c.law, e.what());
    }
  }
  fs::create_directories(out_);
  if (signals_csv) {
    csv_.open(fs::path(out_) / "signals.csv");
    if (!csv_) throw std::runtime_error("cannot write " + (fs::path(out_) / "signals.csv").string());
  }
  if (!record_topics || !scenario_.record.topics) return;
  json controllers = json::array();
  for (const auto& c : scenario_.controllers) {
    controllers.push_back({{"name", c.name}, {"law", c.law}, {"strength", c.strength}, {"gains", c.gains}});
  }
  json edits = json::object();
  for (const auto& o : scenario_.overrides) edits[o.key] = o.value;
  topics_ = std::make_unique<TopicRecord>(
      (fs::path(out_) / kRecordFile).string(),
      RecordLayout{scenario_.robot, nominal_->info().actuators, nominal_->info().dof},
      std::map<std::string, std::string>{{"scenario", scenario_.file},
                                         {"scenario_set", edits.dump()},
                                         {"timing", scenario_.timing},
                                         {"controllers", controllers.dump()}});
}

RunRecorder::~RunRecorder() = default;

void RunRecorder::add_chunk(const wire::TrajectoryChunk& chunk) {
  if (topics_) topics_->chunk(chunk);
  plan_.add_chunk(chunk);
}

void RunRecorder::start(double duration_s) {
  duration_ = duration_s;
  expected_steps_ = static_cast<std::uint64_t>(std::llround(duration_ / plan_.step()));
}

void RunRecorder::swap_to(const std::string& name, bool requested, int strength, double at_s) {
  strengths_[name] = strength;
  SwapRecord r;
  r.time = sim_time_;
  r.from = owner_;
  r.to = name;
  r.requested = requested;
  if (at_s > 0.0) r.at = at_s;
  swaps_.push_back(r);
  // A requested swap happens when the request arrives (wall clock); a scheduled one at its step.
  std::string what = "swap to " + name + " (strength " + std::to_string(strength) + ")";
  if (at_s > 0.0) what.append(" from the step at t = ").append(fmt::format("{}", at_s)).append(" s");
  (requested ? observed_events_ : events_).push_back({sim_time_, what});
  spdlog::info("t={:.3f} s: swap {} -> {}", sim_time_, owner_, name);
}

void RunRecorder::add_diagnostics(const wire::PlantTruth& t) {
  if (t.applied_owner.empty()) return;
  DiagnosticRange& d = diagnostics_[t.applied_owner];
  const auto widen = [](std::vector<double>& lo, std::vector<double>& hi, const auto& values) {
    const auto n = static_cast<std::size_t>(values.size());
    if (lo.size() < n) {
      lo.resize(n, std::numeric_limits<double>::infinity());
      hi.resize(n, -std::numeric_limits<double>::infinity());
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double v = values[static_cast<Eigen::Index>(i)];
      lo[i] = std::min(lo[i], v);
      hi[i] = std::max(hi[i], v);
    }
  };
  const auto n = static_cast<std::size_t>(t.applied_diagnostics.size());
  for (std::size_t i = d.names.size(); i < n; ++i) d.names.push_back("diag" + std::to_string(i));
  widen(d.min, d.max, t.applied_diagnostics);
  widen(d.command_min, d.command_max, t.applied_command);
  ++d.steps;
}

void RunRecorder::record(const wire::PlantTruth& t) {
  if (topics_) topics_->truth(t);
  ++truth_samples_;
  sim_time_ = t.sim_time;
  plan_.add_truth(t);
}

void RunRecorder::process(const wire::PlantTruth& t, const wire::TrajectorySample* d) {
  // At the step the controllers hand over (the first at or after the scheduled time, as they
  // reckon it), before this truth's owner is looked at.
  while (next_scheduled_swap_ < scenario_.swaps.size() &&
         t.sim_time + 0.5 * plan_.step() >= scenario_.swaps[next_scheduled_swap_].at_s) {
    const auto& sw = scenario_.swaps[next_scheduled_swap_++];
    swap_to(sw.to, false, sw.strength);
  }
  // Events and counters from every truth; errors where the desired sample is known (all but the
  // truths still waiting at the end of the run, or given up on).
  double cart = 0.0;
  if (d != nullptr) {
    const Eigen::VectorXd pose_err = d->pose - t.pose;
    const Eigen::VectorXd joint_err = d->q - t.joint_positions;
    metrics_.add(pose_err, joint_err);
    cart = pose_err.head(3).norm();
    add_encoder_errors(t, *d);
    recent_errors_.emplace_back(t.sim_time, cart);
    while (!recent_errors_.empty() && recent_errors_.front().first < t.sim_time - kSwapWindowS) {
      recent_errors_.pop_front();
    }
  } else {
    ++truths_without_desired_;
  }
  track_failover(t, cart);
  add_diagnostics(t);
  // Only a fresh command applied as the owner's can show a new owner: a held step holds
  // whoever's command came last (a standby's, after a failover step).
  if (t.applied_owner != owner_ && !(t.flags & (wire::kFlagFailover | wire::kFlagCommandHeld))) {
    if (!owner_.empty()) events_.push_back({t.sim_time, "owner " + owner_ + " -> " + t.applied_owner});
    // Asked for: a swap (scheduled, requested, or a forced retirement's hand-over) to it.
    const bool asked = owner_.empty() || std::any_of(swaps_.begin(), swaps_.end(), [&](const SwapRecord& sw) {
                         return !sw.effective && sw.to == t.applied_owner;
                       });
    if (!asked) {
      ++unrequested_owner_changes_;
      if (unrequested_owner_changes_ <= 20) {
        unrequested_changes_.push_back(owner_ + " -> " + t.applied_owner + " at t = " + std::to_string(t.sim_time) + " s");
      }
    }
    owner_ = t.applied_owner;
    // The hand-over is measured from the step the plant first applies the new owner: the
    // window before it is the old owner's, the window after it the transient.
    for (auto& sw : swaps_) {
      if (!sw.effective && sw.to == owner_) {
        sw.effective = t.sim_time;
        for (const auto& [when, e] : recent_errors_) {
          if (when < t.sim_time) sw.peak_cartesian_error_before = std::max(sw.peak_cartesian_error_before, e);
        }
      }
    }
  }
  for (auto& sw : swaps_) {
    if (sw.effective && t.sim_time >= *sw.effective && t.sim_time <= *sw.effective + kSwapWindowS) {
      sw.peak_cartesian_error = std::max(sw.peak_cartesian_error, cart);
      if (previous_command_.size() == t.applied_command.size()) {
        sw.peak_command_jump =
            std::max(sw.peak_command_jump, (t.applied_command - previous_command_).cwiseAbs().maxCoeff());
      }
    }
  }
  if (t.command_latency_us > 0) latency_us_.add(t.command_latency_us);
  if (!(t.flags & wire::kFlagLockstep)) {
    if (t.tick_lateness_us > worst_tick_lateness_us_) {
      worst_tick_lateness_us_ = t.tick_lateness_us;
      worst_tick_lateness_at_s_ = t.sim_time;
    }
    tick_lateness_us_.add(t.tick_lateness_us);
  }
  if (t.flags & wire::kFlagSaturated) ++saturation_count_;
  if ((t.flags & wire::kFlagSafeStop) && !in_safe_stop_) {
    in_safe_stop_ = true;
    ++safe_stops_;
    events_.push_back({t.sim_time, "plant safe stop"});
    spdlog::warn("t={:.3f} s: plant braked to a safe stop", t.sim_time);
  } else if (!(t.flags & wire::kFlagSafeStop)) {
    in_safe_stop_ = false;
  }
  previous_command_ = t.applied_command;
  if (d == nullptr) return;
  write_csv(t, *d);
}


void RunRecorder::track_failover(const wire::PlantTruth& t, double cart) {
  const bool failover = (t.flags & wire::kFlagFailover) != 0;
  if (failover) {
    ++failover_steps_;
    if (!in_failover_) {
      in_failover_ = true;
      FailoverRecord f;
      f.at_s = t.sim_time;
      f.owner = owner_;
      f.standby = t.applied_owner;
      f.held_before = held_run_;
      f.silent_from_s = held_run_ > 0 ? held_from_s_ : t.sim_time;
      f.peak_cartesian_error = held_peak_;
      failovers_.push_back(f);
      events_.push_back({t.sim_time, "failover: " + owner_ + " missed " + std::to_string(held_run_ + 1) +
                                         " answer(s) in a row; " + t.applied_owner + "'s answers applied"});
    }
    failovers_.back().steps++;
  } else if (in_failover_ && (!(t.flags & wire::kFlagCommandHeld) || (t.flags & wire::kFlagSafeStop))) {
    // Held steps inside the episode (nobody answered in time) belong to it; it ends at the
    // first fresh command applied as an owner's, or at a safe stop.
    in_failover_ = false;
    FailoverRecord& f = failovers_.back();
    f.until_s = t.sim_time;
    if (t.flags & wire::kFlagSafeStop) {
      f.ended = "safe stop";
    } else if (f.owner.empty()) {
      f.ended = "the first owner answered";  // before step 0's owner was ever applied
    } else if (t.applied_owner == f.owner) {
      f.ended = "the owner answered again";
    } else {
      f.ended = t.applied_owner + " became the owner";
    }
    failover_peak_until_ = t.sim_time + kSwapWindowS;
  }
  if (!failovers_.empty() && (in_failover_ || t.sim_time <= failover_peak_until_)) {
    failovers_.back().peak_cartesian_error = std::max(failovers_.back().peak_cartesian_error, cart);
  }
  // The error from the first missing answer on belongs to the episode that may follow.
  if (t.flags & wire::kFlagCommandHeld) {
    held_peak_ = held_run_ == 0 ? cart : std::max(held_peak_, cart);
    if (held_run_ == 0) held_from_s_ = t.sim_time;
    ++held_run_;
  } else {
    held_run_ = 0;
    held_peak_ = 0;
  }
}


void RunRecorder::add_encoder_errors(const wire::PlantTruth& t, const wire::TrajectorySample& d) {
  if (t.encoder_positions.size() != d.q.size()) {
    ++encoder_kinematics_failures_;
    return;
  }
  if (!encoder_pose_valid_) encoder_pose_ = d.pose;
  const robots::ForwardKinematicsResult r = robots::forward_kinematics(*nominal_, t.encoder_positions, encoder_pose_);
  encoder_kinematics_iterations_ = std::max(encoder_kinematics_iterations_, r.iterations);
  encoder_pose_valid_ = r.converged;
  if (!r.converged) {
    if (encoder_kinematics_failures_++ == 0) {
      spdlog::warn("t={:.4f} s: the nominal kinematics found no pose for the encoder readings (residual {:.3g}); "
                   "the step is left out of the encoder-based criteria",
                   t.sim_time, r.residual);
    }
    return;
  }
  encoder_metrics_.add(d.pose - encoder_pose_, d.q - t.encoder_positions);
}


void RunRecorder::write_csv(const wire::PlantTruth& t, const wire::TrajectorySample& d) {
  if (!csv_.is_open()) return;
  // At most 1 kHz in the file unless the scenario asks for every step; metrics use every sample.
  const auto every = scenario_.record.every_step
                         ? std::uint64_t{1}
                         : std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-3 / plan_.step())));
  if (t.sequence_number % every != 0) return;
  if (!csv_header_) {
    csv_header_ = true;
    csv_ << "t,owner";
    for (Eigen::Index i = 0; i < d.pose.size(); ++i) csv_ << ",x" << i << "_des,x" << i << "_act";
    for (Eigen::Index i = 0; i < d.q.size(); ++i) csv_ << ",q" << i << "_des,q" << i << "_act";
    for (Eigen::Index i = 0; i < t.encoder_positions.size(); ++i) csv_ << ",q" << i << "_enc";
    for (Eigen::Index i = 0; i < t.applied_command.size(); ++i) csv_ << ",u" << i;
    csv_ << ",fx,fy,fz,mx,my,mz,latency_us,tick_late_us,flags";
    for (int i = 0; i < wire::kMaxDiagnostics; ++i) csv_ << ",diag" << i;
    csv_ << "\n";
    csv_.precision(scenario_.record.every_step ? std::numeric_limits<double>::max_digits10 : 10);
  }
  csv_ << t.sim_time << "," << t.applied_owner;
  for (Eigen::Index i = 0; i < d.pose.size(); ++i) csv_ << "," << d.pose[i] << "," << t.pose[i];
  for (Eigen::Index i = 0; i < d.q.size(); ++i) csv_ << "," << d.q[i] << "," << t.joint_positions[i];
  for (Eigen::Index i = 0; i < t.encoder_positions.size(); ++i) csv_ << "," << t.encoder_positions[i];
  for (Eigen::Index i = 0; i < t.applied_command.size(); ++i) csv_ << "," << t.applied_command[i];
  for (int i = 0; i < 6; ++i) csv_ << "," << t.contact_wrench[i];
  csv_ << "," << t.command_latency_us << "," << t.tick_lateness_us << "," << t.flags;
  // The internals of the law whose command this step applied (the plant says which).
  for (int i = 0; i < wire::kMaxDiagnostics; ++i) {
    csv_ << ",";
    if (i < t.applied_diagnostics.size()) csv_ << t.applied_diagnostics[i];
  }
  csv_ << "\n";
}


json RunRecorder::criteria(const TrackingMetrics& m) const {
  json c;
  c["rmse_cartesian_m"] = m.rmse_cartesian();
  c["mse_cartesian_m"] = m.mse_cartesian();
  c["rmse_joint"] = m.rmse_joint();
  c["mse_joint"] = m.mse_joint();
  if (scenario_.robot == "arrow") {
    c["rmse_rotational_deg"] = m.rmse_rotational() * 180.0 / std::numbers::pi;
    c["rmse_turntable_joint_rad"] = m.rmse_secondary_joint();
  }
  c["max_cartesian_error_m"] = m.max_cartesian();
  return c;
}


int RunRecorder::finish(bool completed, const std::string& failure_, const RunFacts& facts) {
  plan_.finish();
  csv_.close();

  json summary;
  summary["scenario"] = scenario_.file;
  // The keys changed from the file's (hil run / batch --set, a sets file's `set:`).
  json edits = json::object();
  for (const auto& o : scenario_.overrides) edits[o.key] = o.value;
  summary["scenario_set"] = edits;
  summary["run_id"] = facts.run_id;
  summary["domain"] = facts.domain;
  summary["robot"] = scenario_.robot;
  summary["program"] = scenario_.program;
  summary["feed_mm_min"] = scenario_.feed_mm_min ? json(*scenario_.feed_mm_min) : json(nullptr);
  summary["timing"] = scenario_.timing;
  summary["seed"] = scenario_.seed;
  if (!scenario_.overrides.empty()) {
    json set = json::object();
    for (const auto& o : scenario_.overrides) set[o.key] = o.value;
    summary["set"] = set;  // hil batch --set: what this run changed in the scenario file
  }
  json controllers = json::array();
  for (const auto& c : scenario_.controllers) {
    controllers.push_back({{"name", c.name}, {"law", c.law}, {"strength", c.strength}, {"dds", c.dds}});
  }
  summary["controllers"] = controllers;
  summary["vendors"] = {{"plant", scenario_.plant_dds},
                        {"planner", scenario_.planner_dds},
                        {"supervisor", scenario_.supervisor_dds}};
  summary["samples"] = truth_samples_;
  summary["expected_samples"] = expected_steps_;
  summary["samples_without_desired"] = truths_without_desired_;
  summary["duration_s"] = sim_time_;
  summary["wall_time_s"] = facts.wall_time_s;
  summary.update(criteria(metrics_));
  json from_encoders = criteria(encoder_metrics_);
  from_encoders["samples"] = encoder_metrics_.samples();
  from_encoders["kinematics_failures"] = encoder_kinematics_failures_;
  from_encoders["kinematics_max_iterations"] = encoder_kinematics_iterations_;
  summary["measured_from_encoders"] = from_encoders;
  const std::uint64_t deadline_misses = facts.deadline_misses, rejected = facts.rejected_commands,
                      late = facts.late_commands;
  summary["nodes"] = facts.nodes;
  summary["deadline_misses"] = deadline_misses;
  summary["rejected_commands"] = rejected;
  summary["late_commands"] = late;
  summary["safe_stops"] = safe_stops_;
  json swaps = json::array();
  for (const auto& s : swaps_) {
    swaps.push_back({{"time_s", s.time},
                     {"effective_time_s", s.effective ? json(*s.effective) : json(nullptr)},
                     {"from", s.from},
                     {"to", s.to},
                     {"requested", s.requested},
                     {"at_time_s", s.at ? json(*s.at) : json(nullptr)},
                     {"peak_cartesian_error_m", s.peak_cartesian_error},
                     {"peak_cartesian_error_before_m", s.peak_cartesian_error_before},
                     {"peak_command_jump", s.peak_command_jump}});
  }
  summary["swaps"] = swaps;
  json diagnostics = json::object();
  for (const auto& [name, d] : diagnostics_) {
    if (d.steps == 0) continue;
    json ranges = json::object();
    for (std::size_t i = 0; i < d.min.size(); ++i) ranges[d.names[i]] = {{"min", d.min[i]}, {"max", d.max[i]}};
    json commands = json::array();  // by actuator, in the plant's order
    for (std::size_t i = 0; i < d.command_min.size(); ++i) {
      commands.push_back({{"min", d.command_min[i]}, {"max", d.command_max[i]}});
    }
    diagnostics[name] = {{"law", d.law}, {"steps_applied", d.steps}, {"range", ranges}, {"command_range", commands}};
  }
  summary["diagnostics"] = diagnostics;
  const auto lat = latency_us_.percentiles();
  summary["latency_us"] = {{"p50", lat.p50}, {"p99", lat.p99}, {"p999", lat.p999}, {"max", lat.max},
                           {"samples", lat.count}};
  summary["saturation_count"] = saturation_count_;
  summary["milling_segments"] = milling_segments_;
  summary["injected_wrenches"] = injected_wrenches_;
  const auto event_list = [](const std::vector<EventRecord>& list) {
    json out = json::array();
    for (const auto& e : list) out.push_back({{"time_s", e.time}, {"event", e.what}});
    return out;
  };
  summary["events"] = event_list(events_);
  summary["observed_events"] = event_list(observed_events_);
  summary["foreign_participants"] = facts.foreign_participants;
  summary["joined_controllers"] = facts.joined_controllers;
  summary["scheduling"] = facts.scheduling;
  summary["security"] = facts.security;
  summary["refused_chunks"] = facts.refused_chunks;
  summary["wall_clock_keys"] = json::array();
  for (const auto k : kWallClockSummaryKeys) summary["wall_clock_keys"].push_back(std::string(k));
  summary["wall_clock_csv_columns"] = json::array();
  for (const auto c : kWallClockCsvColumns) summary["wall_clock_csv_columns"].push_back(std::string(c));
  const bool finite = std::isfinite(metrics_.rmse_cartesian()) && std::isfinite(metrics_.rmse_joint());
  // A run that completed can still have been degraded (thresholds: the scenario's `verdict`).
  std::vector<std::string> reasons;
  if (!completed || !failure_.empty()) reasons.push_back(failure_.empty() ? "the run did not complete" : failure_);
  if (!finite) reasons.push_back("the tracking error is not finite");
  if (metrics_.samples() == 0) reasons.push_back("no sample had a desired value to compare with");
  if (safe_stops_ > 0) reasons.push_back(std::to_string(safe_stops_) + " safe stop(s) of the plant");
  const auto& v = scenario_.verdict;
  // Of the steps the run took: a run stopped early (hil stop, a fault) did not take the rest, and
  // a late share of the scenario's duration read 2 % in a stopped real-time run whose held steps
  // were 10-25 % of those it took.
  const std::uint64_t stepped = completed ? expected_steps_ : std::min<std::uint64_t>(truth_samples_, expected_steps_);
  const double late_share = stepped > 0 ? static_cast<double>(late) / static_cast<double>(stepped) : 0.0;
  if (late_share > v.max_late_share) {
    char text[160];
    std::snprintf(text, sizeof text, "%llu late step(s), %.2f %% of %llu, over verdict.max_late_share %.2f %%",
                  static_cast<unsigned long long>(late), 100.0 * late_share,
                  static_cast<unsigned long long>(stepped), 100.0 * v.max_late_share);
    reasons.push_back(text);
  }
  if (unrequested_owner_changes_ > 0 && !v.allow_unrequested_owner_changes) {
    std::string list;
    for (const auto& c : unrequested_changes_) list += (list.empty() ? "" : "; ") + c;
    reasons.push_back(std::to_string(unrequested_owner_changes_) +
                      " ownership change(s) no swap or retirement asked for (" + list +
                      (unrequested_owner_changes_ > unrequested_changes_.size() ? "; ..." : "") + ")");
  }
  const auto tick = tick_lateness_us_.percentiles();
  if (tick.count > 0 && tick.max > 1e3 * v.max_plant_stall_ms) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the plant's loop fell %.1f ms behind real time at t=%.3f s, over verdict.max_plant_stall_ms %.1f ms",
                  tick.max * 1e-3, worst_tick_lateness_at_s_, v.max_plant_stall_ms);
    reasons.push_back(text);
  }
  if (plan_.lost() > v.max_lost_samples) {
    reasons.push_back(std::to_string(plan_.lost()) + " plant record(s) never reached the supervisor, over verdict.max_lost_samples " +
                      std::to_string(v.max_lost_samples));
  }
  const bool ok = reasons.empty();
  summary["unrequested_owner_changes"] = unrequested_owner_changes_;
  // Every episode in which the standby became the owner (a dead, stopped or retired owner);
  // of the others (a late owner that answered again), the first few.
  json first_list = json::array(), takeover_list = json::array();
  std::uint64_t worst_periods = 0;
  for (const auto& f : failovers_) {
    worst_periods = std::max(worst_periods, f.held_before + 1);
    const json e = {{"time_s", f.at_s},
                    {"until_s", f.until_s ? json(*f.until_s) : json(nullptr)},
                    {"owner_silent_from_s", f.silent_from_s},
                    {"owner", f.owner},
                    {"standby", f.standby},
                    {"periods_to_standby", f.held_before + 1},
                    {"steps", f.steps},
                    {"ended", f.ended.empty() ? json("the run ended") : json(f.ended)},
                    {"peak_cartesian_error_m", f.peak_cartesian_error}};
    const bool takeover = !f.ended.empty() && f.ended != "the owner answered again" && f.ended != "safe stop" &&
                          f.ended != "the first owner answered";
    if (takeover && takeover_list.size() < 100) takeover_list.push_back(e);
    if (first_list.size() < 20) first_list.push_back(e);
  }
  summary["failover"] = {{"steps", failover_steps_},
                         {"episodes", failovers_.size()},
                         {"worst_periods_to_standby", worst_periods},
                         {"takeovers", takeover_list},
                         {"first", first_list}};
  summary["lost_samples"] = plan_.lost();
  // Real time only (null in lockstep, where the plant keeps no schedule).
  summary["plant_tick_lateness_us"] =
      tick.count == 0 ? json(nullptr)
                      : json{{"p50", tick.p50}, {"p99", tick.p99}, {"p999", tick.p999}, {"max", tick.max},
                             {"worst_at_s", worst_tick_lateness_at_s_}, {"samples", tick.count}};
  summary["late_share"] = late_share;
  summary["verdict"] = {{"max_late_share", v.max_late_share},
                        {"allow_unrequested_owner_changes", v.allow_unrequested_owner_changes},
                        {"max_lost_samples", v.max_lost_samples},
                        {"max_plant_stall_ms", v.max_plant_stall_ms},
                        {"reasons", reasons}};
  summary["ok"] = ok;
  summary["failure"] = failure_;
  const RunOutcome outcome = completed ? (ok ? RunOutcome::ok : RunOutcome::degraded)
                                       : (facts.interrupted ? RunOutcome::interrupted : RunOutcome::process_fault);
  summary["outcome"] = outcome_name(outcome);
  summary["record"] = nullptr;
  if (topics_) {
    topics_->set_meta("run_id", facts.run_id);
    topics_->set_meta("ok", ok ? "true" : "false");
    topics_->set_meta("failure", failure_);
    try {
      topics_->close();
      summary["record"] = kRecordFile;
    } catch (const RecordError& e) {
      spdlog::error("{}", e.what());
    }
  }
  std::ofstream(fs::path(out_) / "summary.json") << summary.dump(2) << "\n";

  std::string why;
  for (const auto& r : reasons) why += (why.empty() ? "" : "; ") + r;
  std::printf("\n%s: %s\n", scenario_.name.c_str(), ok ? "ok" : ("FAILED: " + why).c_str());
  std::printf("  robot %s, law %s, %s, %llu samples, %.3f s simulated\n", scenario_.robot.c_str(),
              scenario_.controllers.front().law.c_str(), scenario_.timing.c_str(),
              static_cast<unsigned long long>(truth_samples_), sim_time_);
  std::printf("  RMSE Cartesian %.3f um (eq. 55/57), joint %.6g (eq. 57/58), max Cartesian %.3f um\n",
              metrics_.rmse_cartesian() * 1e6, metrics_.rmse_joint(), metrics_.max_cartesian() * 1e6);
  std::printf("  deadline misses %llu, rejected %llu, late %llu, safe stops %d, saturations %llu\n",
              static_cast<unsigned long long>(deadline_misses), static_cast<unsigned long long>(rejected),
              static_cast<unsigned long long>(late), safe_stops_, static_cast<unsigned long long>(saturation_count_));
  std::printf("  command round trip p50 %.1f us, p99 %.1f us, max %.1f us\n", lat.p50, lat.p99, lat.max);
  if (!failovers_.empty()) {
    const auto& f = failovers_.front();
    std::printf("  failover: %zu episode(s), %llu step(s); first at t = %.4f s, %s -> %s after %llu missing answer(s), "
                "peak error %.3f um\n",
                failovers_.size(), static_cast<unsigned long long>(failover_steps_), f.at_s, f.owner.c_str(),
                f.standby.c_str(), static_cast<unsigned long long>(f.held_before + 1), f.peak_cartesian_error * 1e6);
  }
  if (!facts.foreign_participants.empty()) {
    std::string names;
    for (const auto& f : facts.foreign_participants) {
      names += (names.empty() ? "" : ", ") + f.value("run_id", std::string()) + "/" + f.value("node", std::string());
    }
    std::printf("  participants of other runs were on domain %d (run/node): %s\n", facts.domain, names.c_str());
  }
  std::printf("  results in %s\n", out_.c_str());
  std::fflush(stdout);
  return ok ? 0 : 1;
}


}  // namespace hil::supervisor
