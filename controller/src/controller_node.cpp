#include "controller_node.hpp"

#include "hil/dds/qos.hpp"
#include "hil/dds/topics.hpp"
#include "hil/robots/robot.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace hil::controller {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// While waiting (for a joint state or a trajectory sample) the writer asserts its liveliness at
// least this often: the lockstep lease is 200 ms, the real-time one 50 ms.
constexpr auto kLivelinessInterval = 20ms;
constexpr auto kHousekeepingInterval = 10ms;
constexpr auto kStatusInterval = 100ms;

double microseconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

}  // namespace


AnswerDelay parse_answer_delay(const std::string& text) {
  const std::string expected = "expected K:MICROSECONDS, e.g. 500:1200";
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) {
    throw std::invalid_argument("--delay-answer '" + text + "': " + expected);
  }
  // Digits only: std::stoull would take "-1" (wrapping) and " 5".
  auto integer = [](const std::string& part, unsigned long long& out) {
    if (part.empty() || part.size() > 19 || !std::all_of(part.begin(), part.end(), [](char c) {
          return c >= '0' && c <= '9';
        })) {
      return false;
    }
    out = std::stoull(part);
    return true;
  };
  const std::string k = text.substr(0, colon), us = text.substr(colon + 1);
  unsigned long long sequence = 0, delay = 0;
  if (!integer(k, sequence)) {
    throw std::invalid_argument("--delay-answer '" + text + "': sequence number '" + k +
                                "' is not a non-negative integer; " + expected);
  }
  if (!integer(us, delay) || delay < 1 || delay > static_cast<unsigned long long>(kMaxAnswerDelayUs)) {
    throw std::invalid_argument("--delay-answer '" + text + "': delay '" + us + "' is not an integer in 1.." +
                                std::to_string(kMaxAnswerDelayUs) + " microseconds");
  }
  return AnswerDelay{sequence, std::chrono::microseconds(static_cast<long long>(delay))};
}

void add_controller_options(CLI::App& app, ControllerOptions& o) {
  app.add_option("--robot", o.robot, "robot the law drives")->required()->check(CLI::IsMember({"arrow", "spider4"}));
  app.add_option("--law", o.law,
                 "control law: arrow: pid, pidff; spider4: pid, pid_ff, rise, rise_ff, rise_ff_ag")
      ->required()
      ->check(CLI::IsMember({"pid", "pidff", "pid_ff", "rise", "rise_ff", "rise_ff_ag"}));
  app.add_option("--gains", o.gains, "gains YAML (default: the shipped controller/gains/<robot>/<law>.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--robot-parameters", o.robot_parameters,
                 "nominal robot parameter YAML (default: the shipped robots/<robot>/<robot>.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--strength", o.strength,
                 "ownership strength, sent in every command: the plant applies the strongest live controller")
      ->check(CLI::Range(0, std::numeric_limits<std::int32_t>::max()))
      ->capture_default_str();
  app.add_option("--timing", o.timing, "lockstep (the plant waits for every answer) or realtime")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s,
                 "lockstep: seconds the plant waits for an answer; must equal the plant's (deadlines derive "
                 "from it), and bounds how long a missing trajectory sample is waited for")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rt-policy", o.realtime.policy, "scheduling policy of the control thread: fifo, rr or other")
      ->check(CLI::IsMember({"fifo", "rr", "other"}))
      ->capture_default_str();
  app.add_option("--rt-priority", o.realtime.priority, "priority for --rt-policy fifo or rr")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  app.add_flag("--lock-memory", o.realtime.lock_memory, "lock all current and future pages in RAM (mlockall)");
  app.add_option("--cpu", o.realtime.cpu, "pin the control thread to this CPU")->check(CLI::NonNegativeNumber);
  app.add_flag("--rt-once-tracking", o.realtime.once_tracking,
               "take the real-time settings once the controller tracks the plant, not at start, and the policy for "
               "every thread of the process: how a controller joins a running real-time run (hil node --run adds it)");
  app.add_option_function<std::vector<std::string>>(
         "--swap-at",
         [&o](const std::vector<std::string>& texts) {
           o.swaps.clear();
           for (const auto& t : texts) {
             try {
               o.swaps.push_back(parse_scheduled_swap(t));
             } catch (const std::invalid_argument& e) {
               throw CLI::ValidationError(e.what());
             }
           }
           std::stable_sort(o.swaps.begin(), o.swaps.end(),
                            [](const ScheduledSwap& a, const ScheduledSwap& b) { return a.at_s < b.at_s; });
         },
         "T:NAME:STRENGTH (repeatable): at simulated time T, controller NAME takes over with STRENGTH; give "
         "every controller of the run the same list (see controller_node.hpp)")
      ->take_all();
  app.add_option_function<std::vector<std::string>>(
         "--delay-answer",
         [&o](const std::vector<std::string>& texts) {
           o.answer_delays.clear();
           for (const auto& t : texts) {
             try {
               o.answer_delays.push_back(parse_answer_delay(t));
             } catch (const std::invalid_argument& e) {
               throw CLI::ValidationError(e.what());
             }
           }
           std::stable_sort(o.answer_delays.begin(), o.answer_delays.end(),
                            [](const AnswerDelay& a, const AnswerDelay& b) { return a.sequence < b.sequence; });
           for (std::size_t i = 1; i < o.answer_delays.size(); ++i) {
             if (o.answer_delays[i].sequence == o.answer_delays[i - 1].sequence) {
               throw CLI::ValidationError("--delay-answer: joint state " +
                                          std::to_string(o.answer_delays[i].sequence) + " is given twice");
             }
           }
         },
         "K:MICROSECONDS (repeatable; fault injection for tests, not for runs): sleep that long before publishing "
         "the answer to the joint state with sequence number K, e.g. 500:1200")
      ->take_all();
  app.add_flag("--rt-insist", o.realtime.insist,
               "refuse to start (exit 3) if any requested real-time setting is refused; otherwise each refusal "
               "is reported and the controller carries on without it");
}


namespace {

std::unique_ptr<robots::Robot> build_nominal(const ControllerOptions& o) {
  return robots::make_robot(o.robot, {}, o.robot_parameters);
}

std::size_t ring_capacity() {
  // Every chunk the trajectory QoS can hold at once fits: a late joiner's history included.
  return static_cast<std::size_t>(dds::profiles::trajectory().depth) * wire::kMaxChunkSamples;
}

}  // namespace

ControllerNode::ControllerNode(const dds::NodeOptions& node_options, const ControllerOptions& options)
    : options_(options),
      node_(node_options, wire::NodeRole::controller),
      nominal_(build_nominal(options)),
      law_(make_law(options.robot, options.law, options.gains, *nominal_)),
      loop_(std::make_unique<ControlLoop>(*law_, node_options.name, static_cast<std::uint32_t>(options.strength))),
      timing_(dds::loop_timing(options.timing, nominal_->info().period_s, options.step_timeout_s)),
      lockstep_(options.timing == "lockstep"),
      references_(ring_capacity(), nominal_->info().actuators, nominal_->info().dof),
      swap_schedule_(options.swaps, node_options.name, nominal_->info().period_s) {
  node_.status().state = wire::NodeState::starting;
  node_.status().message = "law " + options.law + " (" +
                           (options.gains.empty() ? default_gains_file(options.robot, options.law) : options.gains) +
                           ")";
  node_.publish_status(true);

  auto& p = node_.participant();
  // Middleware thread; rare events only. A plant whose joint states cannot be read (its offered
  // deadline is longer than this reader asks: in lockstep the deadline is twice --step-timeout)
  // would leave this controller deaf however long it runs.
  joint_states_ = p.create_reader(dds::topics::joint_state, dds::profiles::joint_state(timing_),
                                  [timing = options.timing, step_timeout = options.step_timeout_s](const dds::Event& e) {
                                    if (e.kind != dds::EventKind::requested_incompatible_qos) return;
                                    spdlog::error("joint state reader: incompatible QoS with a plant ({} total): this "
                                                  "controller hears none of its joint states; it runs {} timing "
                                                  "with --step-timeout {} s: give the plant's timing and step "
                                                  "timeout, or join the run with `hil node --run NAME controller`",
                                                  e.total, timing, step_timeout);
                                  });
  trajectory_ = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
  commands_ = p.create_writer(dds::topics::torque_command, dds::profiles::torque_command(timing_),
                              [](const dds::Event& e) {
                                // Middleware thread; rare events only.
                                if (e.kind == dds::EventKind::offered_incompatible_qos) {
                                  spdlog::error("torque command writer: incompatible QoS with a plant ({} total)",
                                                e.total);
                                }
                              });

  const int n = nominal_->info().actuators;
  const int m = nominal_->info().dof;
  joint_state_.positions.setZero(n);
  joint_state_.applied_command.setZero(n);
  joint_state_.applied_owner.reserve(wire::kNameLength);
  chunk_.samples.reserve(wire::kMaxChunkSamples);
  chunk_.plan_id.reserve(wire::kPlanIdLength);
  plan_id_.reserve(wire::kPlanIdLength);
  for (ActuatorVector* v : {&held_.q, &held_.qd, &held_.qdd}) v->setZero(n);
  for (PoseVector* v : {&held_.x, &held_.xd, &held_.xdd}) v->setZero(m);

  std::string names;
  for (const auto& d : law_->diagnostic_names()) names += (names.empty() ? "" : " ") + d;
  spdlog::info("{} law '{}' on {} ({}), strength {}, {} timing (deadline {} ms, lease {} ms); diagnostics: {}",
               node_.name(), law_->name(), options.robot, nominal_->info().name, options.strength, options.timing,
               std::chrono::duration<double, std::milli>(timing_.period + timing_.deadline_slack).count(),
               std::chrono::duration<double, std::milli>(timing_.liveliness_lease).count(), names);
}

ControllerNode::~ControllerNode() = default;

std::size_t ControllerNode::intake_trajectory() noexcept {
  std::size_t chunks = 0;
  dds::SampleInfo info;
  while (trajectory_->take(chunk_, &info)) {
    ++chunks;
    if (const auto v = plan_intake_.check(chunk_, info.writer); v != dds::PlanIntake::Verdict::accepted) {
      if (plan_intake_.refused() == 1) {
        spdlog::warn("trajectory chunk {} (samples from {}) refused: {}; never tracked", chunk_.index,
                     chunk_.first_sample, dds::PlanIntake::name(v));
      }
      continue;
    }
    const int n = nominal_->info().actuators;
    const bool fits = std::all_of(chunk_.samples.begin(), chunk_.samples.end(), [&](const wire::TrajectorySample& s) {
      return s.q.size() == n && s.qd.size() == n && s.qdd.size() == n && s.pose.size() == nominal_->info().dof &&
             s.pose_velocity.size() == s.pose.size() && s.pose_acceleration.size() == s.pose.size();
    });
    if (!fits || std::abs(chunk_.step - nominal_->info().period_s) > 1e-12) {
      ++bad_chunks_;
      continue;
    }
    if (plan_id_ != chunk_.plan_id) {
      plan_id_changed_ = !plan_id_.empty();
      plan_id_ = chunk_.plan_id;  // within the reserved capacity: no allocation
    }
    references_.insert(chunk_);
  }
  return chunks;
}

const Reference* ControllerNode::reference_for(std::uint64_t k) noexcept {
  intake_trajectory();
  const Reference* r = references_.find(k);
  if (r == nullptr && lockstep_) {
    // The plant waits for this answer: wait for the sample, at most the step timeout.
    const Clock::time_point end =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.step_timeout_s));
    while (r == nullptr && Clock::now() < end && !dds::stop_requested()) {
      trajectory_->wait(kLivelinessInterval);
      commands_->assert_liveliness();
      intake_trajectory();
      r = references_.find(k);
    }
  }
  if (r == nullptr) {
    ++reference_gaps_;
    return have_held_ ? &held_ : nullptr;
  }
  return r;
}

bool ControllerNode::take_and_answer() noexcept {
  while (joint_states_->take(joint_state_)) {
    const std::uint64_t k = joint_state_.sequence_number;
    if (k == wire::kNoStep) continue;  // the plant between runs
    // Joint states that never reached this controller (its reader's history overflowed while it
    // was behind): a standby's filters then skip samples.
    if (seen_joint_state_ && k > last_sequence_ + 1) skipped_ += k - last_sequence_ - 1;
    seen_joint_state_ = true;
    last_sequence_ = k;
    const Reference* reference = reference_for(k);
    if (reference == nullptr) {
      ++unanswered_;
      continue;
    }
    apply_swap_schedule(joint_state_.sim_time);
    if (!loop_->answer(joint_state_, *reference)) {
      if (bad_samples_++ == 0) {
        spdlog::warn("joint state {} refused: {} positions (expected {}), not all finite, or a non-finite applied "
                     "command; left unanswered (the plant holds and counts)",
                     k, joint_state_.positions.size(), nominal_->info().actuators);
      }
      continue;
    }
    if (reference != &held_) {
      held_ = *reference;
      have_held_ = true;
    }
    references_.advance_to(k);
    return true;
  }
  return false;
}

void ControllerNode::apply_swap_schedule(double sim_time) noexcept {
  withhold_answer_ = swap_schedule_.before_answer(sim_time, *loop_);
}

void ControllerNode::publish_answer() noexcept {
  // Fault injection: a known late answer (--delay-answer). The list is sorted, so finding the
  // entry is a step along it; no allocation unless a delay fires.
  const auto& delays = options_.answer_delays;
  const std::uint64_t k = joint_state_.sequence_number;
  while (next_delay_ < delays.size() && delays[next_delay_].sequence < k) ++next_delay_;
  Clock::time_point delay_start{};
  const bool delay = next_delay_ < delays.size() && delays[next_delay_].sequence == k;
  if (delay) {
    delay_start = Clock::now();
    std::this_thread::sleep_for(delays[next_delay_].delay);
  }
  if (withhold_answer_) {
    withhold_answer_ = false;
    ++withheld_;
    commands_->assert_liveliness();
  } else if (!commands_->write(loop_->command())) {
    ++refused_writes_;
  }
  ++answered_;
  loop_->standby() ? ++tracked_ : ++owned_;
  if (loop_->last_saturated()) ++saturated_;
  last_standby_ = loop_->standby();
  last_sim_time_ = joint_state_.sim_time;
  if (delay) {
    ++delayed_;
    // After the write, so that the log line does not add to the delay.
    spdlog::info("--delay-answer: answer to joint state {} published {:.0f} us after it was taken (asked {} us)", k,
                 microseconds_between(delay_start, Clock::now()), delays[next_delay_].delay.count());
    ++next_delay_;
  }
}

std::size_t ControllerNode::serve_pending() noexcept {
  std::size_t served = 0;
  while (take_and_answer()) {
    publish_answer();
    ++served;
  }
  // In real time only the newest of several waiting joint states was answered in time.
  if (!lockstep_ && served > 1) late_ += served - 1;
  return served;
}

void ControllerNode::update_status() {
  wire::NodeStatus& st = node_.status();
  const bool ready = references_.any_received();
  if (st.state != wire::NodeState::failed) {
    if (!ready) {
      st.state = wire::NodeState::starting;
    } else if (!seen_joint_state_ || answered_ == 0 || joint_state_.applied_owner.empty()) {
      st.state = wire::NodeState::ready;
    } else {
      st.state = last_standby_ ? wire::NodeState::standby : wire::NodeState::running;
    }
  }
  st.sim_time = last_sim_time_;
  st.samples = answered_;
  st.offered_deadline_missed = static_cast<std::uint32_t>(commands_->status().offered_deadline_missed);
  st.requested_deadline_missed = static_cast<std::uint32_t>(joint_states_->status().requested_deadline_missed);
  st.late_commands = static_cast<std::uint32_t>(late_);
  st.saturated_commands = static_cast<std::uint32_t>(saturated_);
  st.rejected_commands = static_cast<std::uint32_t>(refused_writes_);
  st.matched_writers = static_cast<std::uint32_t>(std::max(joint_states_->status().matched_writers, 0));
  if (st.state != wire::NodeState::failed) {
    std::ostringstream msg;
    msg.precision(4);
    msg << law_->name() << " strength " << loop_->command().strength << " owner "
        << (joint_state_.applied_owner.empty() ? "-" : joint_state_.applied_owner) << " owned " << owned_
        << " tracked " << tracked_ << " withheld " << withheld_ << " skipped " << skipped_ << " gaps " << reference_gaps_ << " unanswered "
        << unanswered_;
    if (!options_.answer_delays.empty()) msg << " delayed " << delayed_;
    if (references_.overflowed() > 0 || bad_chunks_ > 0 || plan_intake_.refused() > 0) {
      msg << " trajectory overflow " << references_.overflowed() << " bad chunks " << bad_chunks_ << " refused chunks "
          << plan_intake_.refused();
    }
    msg << " diag";
    const auto& d = loop_->command().diagnostics;
    for (Eigen::Index i = 0; i < d.size(); ++i) msg << ' ' << d[i];
    st.message = msg.str();
  }
}

void ControllerNode::set_strength(std::uint32_t strength, bool swap) {
  // The strength travels in every command; the plant applies the strongest live one.
  const auto previous = loop_->command().strength;
  if (previous == strength) return;
  loop_->set_strength(strength);
  spdlog::info("ownership strength {} -> {} ({})", previous, strength, swap ? "RUN_SWAP" : "RUN_SET_STRENGTH");
}

void ControllerNode::timed_swap(const std::string& to, std::uint32_t strength, double at_s) {
  if (at_s <= last_sim_time_ + 0.5 * nominal_->info().period_s) {
    // Came after its step: the controller it names takes over now, on no particular step.
    spdlog::warn("timed swap to {} at t = {} s came at t = {} s, after its step{}", to, at_s, last_sim_time_,
                 to == node_.name() ? ": taking over now" : "");
    if (to == node_.name()) set_strength(strength, true);
    return;
  }
  swap_schedule_.add({at_s, to, static_cast<int>(strength)});
  spdlog::info("timed swap: at the step at t = {} s {}", at_s,
               to == node_.name() ? fmt::format("this controller takes over (strength {})", strength)
                                  : fmt::format("{} takes over; this controller withholds that answer", to));
}

void ControllerNode::shutdown() { spdlog::info("shutdown requested"); }

bool ControllerNode::housekeeping() {
  const Clock::time_point now = Clock::now();
  if (now - last_housekeeping_ < kHousekeepingInterval) return true;
  last_housekeeping_ = now;

  // A stop signal ends the serving loop itself; a shutdown ends it here, saying DONE.
  (void)protocol_.poll();
  const bool keep_running = !protocol_.shutdown_requested();

  if (plan_id_changed_) {
    spdlog::warn("trajectory plan id changed to '{}'", plan_id_);
    plan_id_changed_ = false;
  }
  if (seen_joint_state_ && answered_ > 0 &&
      (!reported_owner_state_ || reported_standby_ != last_standby_)) {
    if (last_standby_) {
      spdlog::info("hot standby: the plant applies '{}' (sample {})", joint_state_.applied_owner,
                   joint_state_.sequence_number);
    } else {
      spdlog::info("owner: the plant applies this controller's commands (sample {})", joint_state_.sequence_number);
    }
    reported_owner_state_ = true;
    reported_standby_ = last_standby_;
  }
  // A joiner's start-up (libraries, discovery, the plan) runs on normal scheduling: on SCHED_FIFO
  // from exec it held a core the run's owner needed (SPIDER4 at 2.5 kHz, 2026-12-22: 16-19 % of
  // the steps of that second held, up to 197 in a row, against 2-4 % and at most 23 this way);
  // once it tracks, its answers need the priority.
  if (options_.realtime.once_tracking && !realtime_taken_ && reported_owner_state_ && !take_realtime()) return false;

  const wire::NodeState before = node_.status().state;
  if (now - last_status_ >= kStatusInterval || before == wire::NodeState::starting) {
    update_status();
    last_status_ = now;
    if (before != node_.status().state) {
      spdlog::info("state {} -> {}", dds::state_name(before), dds::state_name(node_.status().state));
    }
    node_.publish_status(false);
  }
  if (!keep_running) {
    // Leaving on request: say so, so that a supervisor's record of a retired controller ends DONE.
    update_status();
    node_.status().state = wire::NodeState::done;
    node_.publish_status(true);
  }
  return keep_running;
}

void ControllerNode::announce() {
  // Not on the per-sample path: the copy of the names may allocate.
  wire::TorqueCommand presence = loop_->command();
  presence.answers_sequence = wire::kAnswersNothing;
  presence.forces.setZero();
  presence.diagnostics.setZero(0);
  presence.compute_time_us = 0.0;
  if (!commands_->write(presence)) commands_->assert_liveliness();
}

bool ControllerNode::take_realtime() {
  realtime_taken_ = true;
  const auto outcomes = apply_realtime(options_.realtime, options_.realtime.once_tracking);
  for (const auto& o : outcomes) {
    if (o.granted) {
      spdlog::info("real-time {}: {}", o.setting, o.detail);
    } else {
      spdlog::warn("real-time {}: {}{}", o.setting, o.detail,
                   options_.realtime.insist ? "" : "; carrying on without it");
    }
  }
  if (options_.realtime.insist && !all_granted(outcomes)) {
    std::string refused;
    for (const auto& o : outcomes) {
      if (!o.granted) refused += (refused.empty() ? "" : "; ") + o.detail;
    }
    spdlog::error("--rt-insist: refusing to {}: {}", options_.realtime.once_tracking ? "go on" : "start", refused);
    node_.status().state = wire::NodeState::failed;
    node_.status().message = "real-time settings refused: " + refused;
    node_.publish_status(true);
    realtime_refused_ = true;
    return false;
  }
  return true;
}

int ControllerNode::run() {
  if (!options_.realtime.once_tracking && !take_realtime()) return dds::exit_realtime_refused;

  while (!dds::stop_requested()) {
    if (!housekeeping()) break;
    intake_trajectory();
    if (serve_pending() == 0) {
      // Nothing to answer: wait for the next joint state, keeping ownership alive and settled.
      if (!joint_states_->wait(kLivelinessInterval)) {
        announce();
      }
    }
  }
  update_status();
  // Leaving (a shutdown or a signal): the supervisor's record ends DONE, and it stops saying the shutdown.
  if (node_.status().state != wire::NodeState::failed) node_.status().state = wire::NodeState::done;
  node_.publish_status(true);
  spdlog::info("answered {} joint states ({} as owner, {} as standby), {} never received, {} reference gaps, {} "
               "unanswered, {} refused as malformed",
               answered_, owned_, tracked_, skipped_, reference_gaps_, unanswered_, bad_samples_);
  if (!options_.answer_delays.empty()) {
    spdlog::info("--delay-answer: {} of {} answers delayed", delayed_, options_.answer_delays.size());
  }
  return realtime_refused_ ? dds::exit_realtime_refused : 0;
}

}  // namespace hil::controller
