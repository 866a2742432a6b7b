#include "plant_node.hpp"

#include "hil/dds/topics.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <limits>
#include <stdexcept>
#include <thread>

namespace hil::plant {

using hil::robots::ActuatorVector;
using hil::robots::Wrench;
using namespace std::chrono_literals;

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kStatusIntervalNs = 100'000'000;  // node.hpp: about every 100 ms
constexpr std::int64_t kIdleStateIntervalNs = 50'000'000;
constexpr std::int64_t kLogIntervalNs = 1'000'000'000;   // rate limit of per-command warnings
constexpr std::chrono::milliseconds kPollSlice{10};      // run control is looked at this often while waiting

// CLOCK_MONOTONIC, the clock clock_nanosleep ticks on (steady_clock is the same clock on Linux).
std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// Rate limiting: true when this occurrence may be logged; `suppressed` then holds how many
// occurrences were not logged since the previous one.
bool may_log(std::int64_t& last_ns, std::uint64_t& suppressed, std::uint64_t& report_suppressed) noexcept {
  const std::int64_t now = now_ns();
  if (last_ns != 0 && now - last_ns < kLogIntervalNs) {
    ++suppressed;
    return false;
  }
  report_suppressed = suppressed;
  suppressed = 0;
  last_ns = now;
  return true;
}

// The config validator names its fields; the user typed options.
std::string with_option_names(std::string message) {
  static constexpr std::pair<const char*, const char*> kFields[] = {
      {"mismatch.mass_scale", "--mass-scale"},
      {"mismatch.inertia_scale", "--inertia-scale"},
      {"mismatch.geometry_offset_m", "--geometry-offset"},
      {"encoder.noise_counts", "--encoder-noise"},
      {"watchdog_periods", "--watchdog-periods"},
      {"start_pose", "--start-pose"},
      {"robot", "--robot"},
  };
  for (const auto& [field, option] : kFields) {
    if (message.find(std::string("'") + field + "'") != std::string::npos) return std::string(option) + ": " + message;
  }
  return message;
}

PlantSimulator build_simulator(const PlantOptions& options) {
  const PlantConfig config = make_plant_config(options);
  try {
    return PlantSimulator(config);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(with_option_names(e.what()));
  }
}

PlantState build_initial_state(const PlantSimulator& sim) {
  try {
    return sim.initial_state();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--start-pose: ") + e.what());
  }
}

std::string pose_text(const hil::robots::RobotInfo& info, const hil::robots::PoseVector& x) {
  std::string s;
  for (int i = 0; i < info.dof; ++i) {
    s += (i ? ", " : "") + info.pose_names[static_cast<std::size_t>(i)] + " " + fmt::format("{:.6g}", x[i]);
  }
  return s;
}

// CLI11's own range checks print the whole double range; say what is expected instead.
CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& v) {
        double x = 0.0;
        if (!CLI::detail::lexical_cast(v, x) || !std::isfinite(x) || x <= 0.0) {
          return "expected a positive number, got '" + v + "'";
        }
        return std::string();
      },
      "POSITIVE");
}
CLI::Validator non_negative() {
  return CLI::Validator(
      [](std::string& v) {
        double x = 0.0;
        if (!CLI::detail::lexical_cast(v, x) || !std::isfinite(x) || x < 0.0) {
          return "expected a number >= 0, got '" + v + "'";
        }
        return std::string();
      },
      "NONNEGATIVE");
}

}  // namespace

// ---------------------------------------------------------------- options

void add_plant_options(CLI::App& app, PlantOptions& o) {
  app.add_option("--robot", o.robot, "robot to simulate")->check(CLI::IsMember({"arrow", "spider4"}))->capture_default_str();
  app.add_option("--timing", o.timing, "lockstep (wait for each answer) or realtime (wall-clock ticks)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the geometry mismatch and the encoder noise")->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s, "lockstep: s to wait for the answer to a joint state")
      ->check(positive())
      ->capture_default_str();
  app.add_option("--first-owner", o.first_owner,
                 "lockstep: before step 0, wait (at most the step timeout) until this controller's commands reach "
                 "the plant (the strongest one: ownership has then settled)");
  app.add_option("--failover-after", o.failover_after_missing,
                 "apply a hot standby's answer once the owner has sent nothing for this many periods (0: never; "
                 "hold the owner's last command until its liveliness lease runs out)")
      ->check(CLI::Range(0, 1'000'000))
      ->capture_default_str();
  app.add_option("--mass-scale", o.mass_scale, "true masses = nominal × this")->check(positive())->capture_default_str();
  app.add_option("--inertia-scale", o.inertia_scale, "true inertias = nominal × this")
      ->check(positive())
      ->capture_default_str();
  app.add_option("--geometry-offset", o.geometry_offset_m, "m, standard deviation of attachment-point offsets")
      ->check(non_negative())
      ->capture_default_str();
  app.add_option("--encoder-noise", o.encoder_noise_counts, "encoder noise, standard deviation in counts")
      ->check(non_negative())
      ->capture_default_str();
  app.add_flag("--no-friction", o.no_friction, "no actuator friction (the papers' idealisation)");
  app.add_flag("--wait-wrench-horizon", o.wait_wrench_horizon,
               "lockstep: before stepping at t, wait until the contact-wrench schedule is complete past t");
  app.add_option("--start-pose", o.start_pose, "start pose, comma-separated operational coordinates (m, rad)")
      ->delimiter(',');
  app.add_option("--rt-priority", o.rt_priority,
                 "realtime: SCHED_FIFO priority 1-99 of the stepping thread, memory locked (0: normal scheduling)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_option("--watchdog-periods", o.watchdog_periods,
                 "safe stop after this many periods without a command (0: 5 in lockstep, 25 ms of periods in realtime)")
      ->check(CLI::Range(0, 1'000'000))
      ->capture_default_str();
}

PlantConfig make_plant_config(const PlantOptions& o) {
  std::unique_ptr<hil::robots::Robot> nominal;
  try {
    nominal = hil::robots::make_robot(o.robot);
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--robot '") + o.robot + "': " + e.what());
  }
  const auto& info = nominal->info();
  PlantConfig c = default_plant_config(info);
  c.robot = o.robot;
  c.mismatch.mass_scale = o.mass_scale;
  c.mismatch.inertia_scale = o.inertia_scale;
  c.mismatch.geometry_offset_m = o.geometry_offset_m;
  c.mismatch.seed = static_cast<unsigned long>(o.seed);
  c.friction.enabled = !o.no_friction;
  c.encoder.noise_counts.assign(static_cast<std::size_t>(info.actuators), o.encoder_noise_counts);
  c.encoder.seed = o.seed;
  c.watchdog_periods =
      o.watchdog_periods > 0 ? o.watchdog_periods : default_watchdog_periods(info.period_s, o.timing == "realtime");
  if (!o.start_pose.empty() && static_cast<int>(o.start_pose.size()) != info.dof) {
    std::string names;
    for (const auto& n : info.pose_names) names += (names.empty() ? "" : ",") + n;
    throw std::invalid_argument("--start-pose: " + std::to_string(o.start_pose.size()) + " values given, " +
                                info.name + " expects " + std::to_string(info.dof) + " (" + names + ")");
  }
  c.start_pose = o.start_pose;
  return c;
}

// ---------------------------------------------------------------- wrench schedule

WrenchSchedule::WrenchSchedule() : horizon_(-std::numeric_limits<double>::infinity()) { segments_.reserve(4096); }

bool WrenchSchedule::add(std::uint64_t id, double apply_time, double duration, const Wrench& wrench,
                         std::string_view source, double now_s) {
  if (!wrench.allFinite() || !std::isfinite(apply_time) || !std::isfinite(duration) || duration < 0.0) return false;
  Segment s;
  s.id = id;
  s.start = apply_time < 0.0 ? now_s : apply_time;
  s.duration = duration;
  s.wrench = wrench;
  const std::size_t n = std::min(source.size(), kSourceLength);
  std::memcpy(s.source.data(), source.data(), n);
  s.source[n] = '\0';
  for (auto& existing : segments_) {
    if (existing.id == id) {
      existing = s;
      return true;
    }
  }
  segments_.push_back(s);
  return true;
}

void WrenchSchedule::extend_horizon(double horizon_s) {
  if (!std::isnan(horizon_s)) horizon_ = std::max(horizon_, horizon_s);
}

bool WrenchSchedule::active(const Segment& s, double t) const noexcept {
  if (s.start > t + kTimeTolerance) return false;
  if (s.duration > 0.0) return t + kTimeTolerance < s.start + s.duration;
  // Until replaced: by a later-starting (or, at the same start, later-received) duration-0
  // segment of the same source that has begun by t.
  for (const auto& other : segments_) {
    if (&other == &s || other.duration > 0.0 || other.start > t + kTimeTolerance) continue;
    if (std::strcmp(other.source.data(), s.source.data()) != 0) continue;
    if (other.start > s.start || (other.start == s.start && other.id > s.id)) return false;
  }
  return true;
}

Wrench WrenchSchedule::at(double t) const noexcept {
  Wrench sum = Wrench::Zero();
  for (const auto& s : segments_) {
    if (active(s, t)) sum += s.wrench;
  }
  return sum;
}

void WrenchSchedule::prune(double t) {
  // A timed segment that has ended, or a duration-0 one already replaced, stays inactive for
  // every later time (replacements only accumulate as t grows).
  std::erase_if(segments_, [&](const Segment& s) {
    if (s.start > t + kTimeTolerance) return false;
    if (s.duration > 0.0) return !(t + kTimeTolerance < s.start + s.duration);
    return !active(s, t);
  });
}

JitterSummary summarize_jitter(std::vector<double> v) {
  JitterSummary j;
  j.samples = v.size();
  if (v.empty()) return j;
  auto quantile = [&](double q) {
    const auto idx = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1),
                                                               std::ceil(q * static_cast<double>(v.size())) - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(idx), v.end());
    return v[idx];
  };
  j.p50_us = quantile(0.50);
  j.p99_us = quantile(0.99);
  j.max_us = *std::max_element(v.begin(), v.end());
  return j;
}

// ---------------------------------------------------------------- the node

PlantNode::PlantNode(const PlantOptions& options, const dds::NodeOptions& node_options)
    : options_(options),
      sim_(build_simulator(options)),
      state_(build_initial_state(sim_)),
      timing_(dds::loop_timing(options.timing, sim_.period_s(), options.step_timeout_s)),
      lockstep_(options.timing == "lockstep"),
      node_(node_options, wire::NodeRole::plant),
      arbiter_(ArbiterConfig{static_cast<std::int64_t>(timing_.liveliness_lease.count()),
                             options.failover_after_missing}) {
  auto& p = node_.participant();
  joint_writer_ = p.create_writer(dds::topics::joint_state, dds::profiles::joint_state(timing_));
  truth_writer_ = p.create_writer(dds::topics::plant_truth, dds::profiles::plant_truth());
  command_reader_ = p.create_reader(
      dds::topics::torque_command, dds::profiles::torque_command_plant_reader(timing_),
      [](const dds::Event& e) {
        if (e.kind == dds::EventKind::liveliness_changed) {
          spdlog::info("torque commands: {} live writer(s) ({:+d})", e.total, e.change);
        } else if (e.kind == dds::EventKind::subscription_matched) {
          spdlog::info("torque commands: {} writer(s) matched ({:+d})", e.total, e.change);
        } else if (e.kind == dds::EventKind::requested_incompatible_qos) {
          spdlog::error("torque commands: a writer offers incompatible QoS (total {})", e.total);
        }
      },
      [this] { last_command_arrival_ns_.store(now_ns(), std::memory_order_relaxed); });
  // The middleware thread only signals: it calls this with the reader's own lock held (Fast DDS),
  // so taking samples there while the main thread holds wrench_mutex_ and takes would deadlock.
  wrench_reader_ = p.create_reader(dds::topics::contact_wrench, dds::profiles::contact_wrench(), {}, [this] {
    wrench_pending_.store(true, std::memory_order_release);
    wrench_cv_.notify_all();
  });
  {
    std::lock_guard lock(wrench_mutex_);
    wrench_reader_ready_.store(wrench_reader_.get());
  }
  const auto& info = sim_.info();
  joint_msg_.positions.setZero(info.actuators);
  command_forces_.setZero(info.actuators);
  spdlog::info("plant {}: {} timing, period {} ms, {} RK4 sub-steps, step timeout {} s, watchdog {} periods{}{}",
               info.name, options_.timing, sim_.period_s() * 1e3, sim_.substeps(), options_.step_timeout_s,
               sim_.config().watchdog_periods, options_.no_friction ? ", no friction" : "",
               options_.wait_wrench_horizon ? ", waits for the wrench horizon" : "");
  spdlog::info("plant {}: mismatch mass ×{} inertia ×{} geometry σ {} m (seed {}), encoder noise {} counts; start at {}",
               info.name, options_.mass_scale, options_.inertia_scale, options_.geometry_offset_m, options_.seed,
               options_.encoder_noise_counts, pose_text(info, state_.pose));
  if (!lockstep_ && options_.wait_wrench_horizon) {
    spdlog::warn("--wait-wrench-horizon has no effect in realtime timing (the wall clock does not wait)");
  }
}

PlantNode::~PlantNode() {
  {
    std::lock_guard lock(wrench_mutex_);
    wrench_reader_ready_.store(nullptr);
  }
  // The readers' callbacks use members declared after them: delete the readers first.
  wrench_reader_.reset();
  command_reader_.reset();
}

void PlantNode::on_wrench_data() {
  if (!wrench_pending_.exchange(false, std::memory_order_acq_rel)) return;
  std::lock_guard lock(wrench_mutex_);
  auto* reader = wrench_reader_ready_.load();
  if (reader == nullptr) return;
  wire::ContactWrench w;
  bool any = false;
  while (reader->take(w)) {
    any = true;
    if (w.source == "horizon") {
      wrenches_.extend_horizon(w.apply_time);
      continue;
    }
    Wrench v;
    v << w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2];
    if (!wrenches_.add(w.id, w.apply_time, w.duration, v, w.source, now_sim_s_.load(std::memory_order_relaxed))) {
      spdlog::warn("contact wrench {} from '{}' refused: non-finite values or negative duration", w.id, w.source);
    } else {
      spdlog::debug("contact wrench {} from '{}': t {} s for {} s", w.id, w.source, w.apply_time, w.duration);
    }
  }
  if (any) wrench_cv_.notify_all();
}

int PlantNode::run() {
  auto& status = node_.status();
  status.state = wire::NodeState::ready;
  status.message = "ready: " + sim_.info().name + ", " + options_.timing;
  update_status(true);
  on_wrench_data();
  try {
    while (!dds::stop_requested()) {
      wire::RunControl rc;
      while (node_.next_command(rc)) {
        switch (rc.command) {
          case wire::RunCommandKind::start: {
            if (ran_) {
              spdlog::warn("RUN_START ignored: this plant already ran (one run per process)");
              break;
            }
            const double steps = std::round(rc.value / sim_.period_s());
            if (!std::isfinite(rc.value) || rc.value <= 0.0 || steps < 1.0 || steps > 1e12) {
              spdlog::warn("RUN_START ignored: value {} is not a run duration (s, at least one period of {} s)",
                           rc.value, sim_.period_s());
              break;
            }
            run_steps(static_cast<std::uint64_t>(steps));
            if (dds::stop_requested() || shutdown_requested_) return 0;
            break;
          }
          case wire::RunCommandKind::shutdown:
            spdlog::info("RUN_SHUTDOWN: exiting");
            return 0;
          case wire::RunCommandKind::rearm:
            if (sim_.rearm(state_)) {
              spdlog::info("re-armed after the run");
              status.state = ran_ ? wire::NodeState::done : wire::NodeState::ready;
            }
            break;
          default:
            break;
        }
      }
      // Nothing is stepping: keep the queue empty so a new run starts from fresh answers, and
      // the arbiter up to date on who is live and how strong.
      take_commands(0);
      publish_idle_state();
      on_wrench_data();
      update_status();
      std::this_thread::sleep_for(kPollSlice);
    }
    spdlog::info("stop signal: exiting");
  } catch (const std::exception& e) {
    spdlog::error("plant failed: {}", e.what());
    status.state = wire::NodeState::failed;
    status.message = std::string("failed: ") + e.what();
    update_status(true);
    return 1;
  }
  return 0;
}

void PlantNode::run_steps(std::uint64_t steps) {
  ran_ = true;
  running_ = true;
  offered_deadline_base_ = joint_writer_->status().offered_deadline_missed;
  requested_deadline_base_ = command_reader_->status().requested_deadline_missed;
  auto& status = node_.status();
  status.state = state_.safe_stop() ? wire::NodeState::safe_stop : wire::NodeState::running;
  status.message = fmt::format("running: {} steps of {} us, {}", steps, sim_.period_s() * 1e6, options_.timing);
  spdlog::info("RUN_START: {} steps ({} s simulated), {}", steps, static_cast<double>(steps) * sim_.period_s(),
               options_.timing);
  update_status(true);
  arbiter_.reset_run();
  if (lockstep_) {
    run_lockstep(steps);
  } else {
    run_realtime(steps);
  }
  finish_run(steps);
}

PlantNode::Control PlantNode::service_control() {
  if (dds::stop_requested()) {
    shutdown_requested_ = true;
    return Control::shutdown;
  }
  wire::RunControl rc;
  while (node_.next_command(rc)) {
    switch (rc.command) {
      case wire::RunCommandKind::stop:
        spdlog::info("RUN_STOP at t = {:.4f} s: stepping ends", sim_time(steps_done_));
        return Control::stop_stepping;
      case wire::RunCommandKind::shutdown:
        spdlog::info("RUN_SHUTDOWN at t = {:.4f} s", sim_time(steps_done_));
        shutdown_requested_ = true;
        return Control::shutdown;
      case wire::RunCommandKind::rearm:
        if (sim_.rearm(state_)) {
          spdlog::info("RUN_REARM at t = {:.4f} s: safe stop cleared, holding until the next command",
                       sim_time(steps_done_));
          node_.status().state = wire::NodeState::running;
          node_.status().message = fmt::format("running: re-armed at t = {:.4f} s", sim_time(steps_done_));
          update_status(true);
        } else {
          spdlog::info("RUN_REARM ignored: not in safe stop");
        }
        break;
      case wire::RunCommandKind::start:
        spdlog::warn("RUN_START ignored: a run is in progress");
        break;
      default:
        break;
    }
  }
  return Control::proceed;
}

bool PlantNode::prepare_wrench(std::uint64_t k, Control& control) {
  const double t = sim_time(k);
  on_wrench_data();
  std::unique_lock lock(wrench_mutex_);
  if (lockstep_ && options_.wait_wrench_horizon) {
    const std::int64_t since = now_ns();
    bool told = false;
    while (!wrenches_.complete_at(t)) {
      lock.unlock();
      control = service_control();
      if (control != Control::proceed) return false;
      update_status();
      if (!told && now_ns() - since > kNsPerS) {
        spdlog::info("waiting for the contact-wrench schedule to pass t = {:.4f} s (horizon {:.4f} s)", t,
                     wrenches_.horizon());
        told = true;
      }
      lock.lock();
      wrench_cv_.wait_for(lock, kPollSlice, [this] { return wrench_pending_.load(std::memory_order_acquire); });
      lock.unlock();
      on_wrench_data();
      lock.lock();
    }
  }
  const Wrench w = wrenches_.at(t);
  wrenches_.prune(t);
  lock.unlock();
  sim_.set_wrench(state_, w);  // finite by construction of the schedule
  return true;
}

void PlantNode::publish_idle_state() {
  const std::int64_t now = now_ns();
  if (now - last_idle_state_ns_ < kIdleStateIntervalNs || joint_writer_->status().matched_readers == 0) return;
  last_idle_state_ns_ = now;
  fill_joint_state(wire::kNoStep, 0.0, state_.safe_stop() ? wire::kFlagSafeStop : 0U);
  joint_writer_->write(joint_msg_);
}

void PlantNode::fill_joint_state(std::uint64_t k, double t, std::uint32_t flags) {
  joint_msg_.sequence_number = k;
  joint_msg_.sim_time = t;
  joint_msg_.positions = state_.encoder_position;
  joint_msg_.applied_command = state_.applied_force;
  joint_msg_.applied_answer = applied_answer_;
  joint_msg_.applied_owner = applied_owner_;
  joint_msg_.flags = flags;
}

void PlantNode::take_commands(std::uint64_t step) {
  dds::SampleInfo info;
  while (command_reader_->take(command_msg_, &info)) {
    const std::int64_t now = now_ns();
    batch_newest_source_ns_ = std::max(batch_newest_source_ns_, info.source_timestamp_ns);
    if (!arbiter_.offer(command_msg_, now, info.source_timestamp_ns, step)) ++stale_;
  }
}

std::int64_t PlantNode::arrival_of(const Decision& d) const {
  // The listener stamps the newest arrival, of whichever controller. For the newest-written
  // sample that is its own; an earlier-written one (a standby's, or the owner's when the standby
  // answered after it) arrived that much earlier, assuming the same transit.
  const std::int64_t newest = last_command_arrival_ns_.load(std::memory_order_relaxed);
  return newest - (batch_newest_source_ns_ - d.source_ns);
}

void PlantNode::publish_step(std::uint64_t k) {
  const double t = sim_time(k);
  std::uint32_t flags = 0;
  if (state_.safe_stop()) flags |= wire::kFlagSafeStop;
  if (state_.last_command_saturated) flags |= wire::kFlagSaturated;
  if (state_.last_command_rejected) flags |= wire::kFlagCommandRejected;
  if (last_step_held_) flags |= wire::kFlagCommandHeld;
  if (last_step_failover_) flags |= wire::kFlagFailover;
  if (lockstep_) flags |= wire::kFlagLockstep;

  fill_joint_state(k, t, flags);

  truth_msg_.sequence_number = k;
  truth_msg_.sim_time = t;
  truth_msg_.pose = state_.pose;
  truth_msg_.pose_velocity = state_.velocity;
  truth_msg_.pose_acceleration = state_.acceleration;
  truth_msg_.joint_positions = state_.joint_position;
  truth_msg_.encoder_positions = state_.encoder_position;
  truth_msg_.joint_velocities = state_.joint_velocity;
  truth_msg_.applied_command = state_.applied_force;
  truth_msg_.contact_wrench = state_.wrench;
  truth_msg_.command_latency_us = applied_latency_us_;
  truth_msg_.applied_owner = applied_owner_;
  truth_msg_.flags = flags;
  // Braking applies no law's output: no law internals belong to the step.
  if (state_.safe_stop()) {
    truth_msg_.applied_diagnostics.resize(0);
  } else {
    truth_msg_.applied_diagnostics = applied_diagnostics_;
  }

  // Truth first: the controller's answer to the joint state may not overtake the record of it.
  // KEEP_ALL reliable: a write refused because the supervisor's reader is full is lost, so in
  // lockstep the plant lets itself be flow-controlled and retries (nothing waits on the wall
  // clock); in realtime it counts the loss and goes on.
  while (!truth_writer_->write(truth_msg_)) {
    ++write_failures_;
    if (!lockstep_ || dds::stop_requested()) break;
    if (write_failures_ == 1 || write_failures_ % 100 == 0) {
      spdlog::warn("plant truth {} not accepted by the middleware (a reader is not keeping up); retrying", k);
    }
  }
  if (!joint_writer_->write(joint_msg_)) ++write_failures_;
}

PlantNode::Answer PlantNode::wait_for_answer(std::uint64_t k, std::int64_t published_ns) {
  Answer a;
  const std::int64_t deadline = published_ns + static_cast<std::int64_t>(options_.step_timeout_s * 1e9);
  for (;;) {
    take_commands(k);
    // Re-read each time: the owner can change while the plant waits (a stronger answer, a lease
    // run out), and then the new owner's answer to k decides.
    if (arbiter_.owner_answered(k, now_ns())) {
      a.found = true;
      return a;
    }
    a.control = service_control();
    if (a.control != Control::proceed) {
      a.interrupted = true;
      return a;
    }
    const dds::ReaderStatus rs = command_reader_->status();
    if (rs.alive_writers > 0) seen_alive_writer_ = true;
    if (rs.matched_writers == 0) return a;  // nobody can answer
    // Every controller has lost its liveliness: wait one lease, not the whole step timeout. Not
    // zero: a standby is reported alive again only once its next sample is delivered (Cyclone
    // DDS readers), so it needs a step to show up; rushing past would trip the watchdog during a
    // hand-over.
    std::int64_t until = deadline;
    if (rs.alive_writers == 0 && seen_alive_writer_) {
      until = std::min(deadline, published_ns + static_cast<std::int64_t>(timing_.liveliness_lease.count()));
    }
    const std::int64_t now = now_ns();
    if (now >= until) {
      if (until < deadline) {
        spdlog::debug("step {}: no live command writer ({} matched): waited one lease", k, rs.matched_writers);
      }
      return a;
    }
    command_reader_->wait(std::min<std::chrono::nanoseconds>(std::chrono::nanoseconds(until - now), kPollSlice));
  }
}

void PlantNode::apply(const Decision& decision, std::int64_t published_ns) {
  const wire::TorqueCommand& command = *decision.command;
  const bool failover = decision.pick == Pick::failover;
  last_step_failover_ = false;
  if (failover) ++late_;  // the owner's answer missed its step all the same
  const CommandVerdict v = sim_.apply_command(state_, command.forces);
  std::uint64_t earlier = 0;
  switch (v.status) {
    case CommandStatus::Applied:
    case CommandStatus::Saturated: {
      applied_answer_ = command.answers_sequence;
      applied_diagnostics_ = command.diagnostics;
      if (failover) {
        ++failover_;
        last_step_failover_ = true;
        if (!was_failing_over_) {
          spdlog::warn("t = {:.4f} s: failover: '{}' missed {} answer(s) in a row; applying '{}' (standby) until it "
                       "answers again or its lease of {} ms runs out",
                       sim_time(steps_done_), arbiter_.owner(now_ns()), arbiter_.consecutive_missing(),
                       command.controller_id, timing_.liveliness_lease.count() / 1'000'000);
        }
      } else if (applied_owner_ != command.controller_id || was_failing_over_) {
        spdlog::info("t = {:.4f} s: applying commands of '{}' (was '{}'{})", sim_time(steps_done_),
                     command.controller_id, applied_owner_, was_failing_over_ ? ", a failover" : "");
      }
      was_failing_over_ = failover;
      applied_owner_ = command.controller_id;
      // An arrival not after the publication cannot be this answer's: then the time it was taken.
      const std::int64_t arrival = arrival_of(decision);
      const std::int64_t received = arrival > published_ns ? arrival : decision.arrival_ns;
      applied_latency_us_ = static_cast<double>(received - published_ns) * 1e-3;
      last_step_held_ = false;
      if (v.status == CommandStatus::Saturated &&
          may_log(saturate_log_.last_ns, saturate_log_.suppressed, earlier)) {
        const int c = v.component;
        spdlog::warn("saturated command from '{}' answering {}: {} component(s) clamped, first {} = {} beyond ±{}{}",
                     command.controller_id, command.answers_sequence, v.saturated_components,
                     sim_.info().actuator_names[static_cast<std::size_t>(c)], v.value, sim_.info().force_limit[c],
                     earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
      }
      break;
    }
    case CommandStatus::RejectedNonFinite:
    case CommandStatus::RejectedSize:
      last_step_held_ = true;
      applied_latency_us_ = 0.0;
      if (may_log(reject_log_.last_ns, reject_log_.suppressed, earlier)) {
        if (v.status == CommandStatus::RejectedSize) {
          spdlog::warn("rejected command from '{}' answering {}: {} forces, expected {}; previous command held{}",
                       command.controller_id, command.answers_sequence, v.received_size, sim_.info().actuators,
                       earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
        } else {
          spdlog::warn("rejected command from '{}' answering {}: {} = {} is not finite; previous command held{}",
                       command.controller_id, command.answers_sequence,
                       sim_.info().actuator_names[static_cast<std::size_t>(v.component)], v.value,
                       earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
        }
      }
      break;
    case CommandStatus::IgnoredSafeStop:
      last_step_held_ = true;
      break;
  }
}

void PlantNode::drain_ignored_commands(std::uint64_t k) {
  take_commands(k);
  const Decision d = arbiter_.decide(k, now_ns(), true);
  if (d.command != nullptr) sim_.apply_command(state_, d.command->forces);  // counted as ignored: latched
  batch_newest_source_ns_ = 0;
}

void PlantNode::count_late(std::uint64_t k) {
  ++late_;
  last_step_held_ = true;
  last_step_failover_ = false;
  applied_latency_us_ = 0.0;
  std::uint64_t earlier = 0;
  if (may_log(late_log_.last_ns, late_log_.suppressed, earlier)) {
    spdlog::warn("no command answering step {} (t = {:.4f} s){}; previous command held{}", k, sim_time(k),
                 lockstep_ ? fmt::format(" within {} s", options_.step_timeout_s) : std::string(" at the tick"),
                 earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
  }
}

void PlantNode::after_step(bool was_safe_stop) {
  ++steps_done_;
  now_sim_s_.store(sim_time(steps_done_), std::memory_order_relaxed);
  if (state_.safe_stop() && !was_safe_stop) {
    auto& status = node_.status();
    status.state = wire::NodeState::safe_stop;
    const char* reason = to_string(state_.safe_stop_reason);
    status.message =
        state_.safe_stop_reason == SafeStopReason::Watchdog
            ? fmt::format("safe stop: {} ({} periods without a command) at t = {:.4f} s", reason,
                          sim_.config().watchdog_periods, sim_time(steps_done_))
            : fmt::format("safe stop: {} at t = {:.4f} s", reason, sim_time(steps_done_));
    spdlog::warn("{}; braking to rest, commands ignored until RUN_REARM", status.message);
    update_status(true);
  }
}

void PlantNode::await_first_owner() {
  // The strongest controller owns the plant once one of its samples reaches this reader; until
  // then a weaker one does. The supervisor's reader having seen the strongest is not enough: a
  // fresh-clone CI run still applied the weaker controller's answers for 7 steps.
  const std::int64_t end = now_ns() + static_cast<std::int64_t>(options_.step_timeout_s * 1e9);
  while (!dds::stop_requested()) {
    take_commands(0);  // idle commands: nothing to answer yet
    if (arbiter_.owner(now_ns()) == options_.first_owner) return;
    if (now_ns() >= end) {
      spdlog::warn("no command from '{}' within {} s before step 0: stepping with whichever controller owns the "
                   "plant",
                   options_.first_owner, options_.step_timeout_s);
      return;
    }
    command_reader_->wait(kPollSlice);
  }
}

void PlantNode::run_lockstep(std::uint64_t steps) {
  if (!options_.first_owner.empty()) await_first_owner();
  for (std::uint64_t k = 0; k < steps; ++k) {
    Control control = service_control();
    if (control != Control::proceed) return;
    if (!prepare_wrench(k, control)) return;
    publish_step(k);
    const std::int64_t published = now_ns();
    update_status();
    const bool was_safe_stop = state_.safe_stop();
    if (was_safe_stop) {
      drain_ignored_commands(k);
      last_step_held_ = true;
      last_step_failover_ = false;
      applied_latency_us_ = 0.0;
    } else {
      const Answer a = wait_for_answer(k, published);
      if (a.interrupted) return;
      // Past the step timeout a standby's answer stands in at once: the timeout is the lockstep
      // plant's whole patience.
      const Decision d = arbiter_.decide(k, now_ns(), /*allow_failover_now=*/true);
      if (state_.safe_stop()) {
        last_step_held_ = true;  // latched while waiting (no such request yet; kept for safety)
      } else if (d.command != nullptr) {
        apply(d, published);
      } else {
        count_late(k);
      }
      batch_newest_source_ns_ = 0;
    }
    sim_.step(state_);
    after_step(was_safe_stop);
  }
  // The last published state is k = steps − 1; the state the last step produced is not a sample.
}

void PlantNode::run_realtime(std::uint64_t steps) {
  if (options_.rt_priority > 0) {
    // Best effort: without CAP_SYS_NICE the loop runs on normal scheduling and says so.
    sched_param param{};
    param.sched_priority = options_.rt_priority;
    if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); err != 0) {
      spdlog::warn("--rt-priority {}: SCHED_FIFO refused ({}); stepping on normal scheduling", options_.rt_priority,
                   std::strerror(err));
    } else {
      spdlog::info("stepping thread on SCHED_FIFO priority {}", options_.rt_priority);
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) spdlog::warn("mlockall refused ({})", std::strerror(errno));
  }
  lateness_us_.clear();
  lateness_us_.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(steps, 50'000'000)));
  work_us_.clear();
  work_us_.reserve(lateness_us_.capacity());
  const auto period_ns = static_cast<std::int64_t>(std::llround(sim_.period_s() * 1e9));
  // Behind by more than this, the loop gives up catching up and re-anchors its ticks.
  const std::int64_t max_backlog_ns = std::max<std::int64_t>(20 * period_ns, 5'000'000);
  Control control = Control::proceed;
  if (!prepare_wrench(0, control)) return;
  publish_step(0);
  std::int64_t published = now_ns();
  std::int64_t tick = published + period_ns;
  for (std::uint64_t k = 0;;) {
    sleep_until_ns(tick);
    const std::int64_t woke = now_ns();
    if (lateness_us_.size() < lateness_us_.capacity()) lateness_us_.push_back(static_cast<double>(woke - tick) * 1e-3);

    take_commands(k);  // the owner's answers to older states, arrived after their tick, are stale
    const Decision d = arbiter_.decide(k, woke);
    const bool was_safe_stop = state_.safe_stop();
    if (was_safe_stop) {
      if (d.command != nullptr) sim_.apply_command(state_, d.command->forces);  // counted as ignored
      last_step_held_ = true;
      last_step_failover_ = false;
      applied_latency_us_ = 0.0;
    } else if (d.command != nullptr) {
      apply(d, published);
    } else {
      count_late(k);
    }
    batch_newest_source_ns_ = 0;
    sim_.step(state_);
    after_step(was_safe_stop);
    if (++k >= steps) return;

    if (service_control() != Control::proceed) return;
    if (!prepare_wrench(k, control)) return;
    publish_step(k);
    published = now_ns();
    update_status();
    tick += period_ns;
    const std::int64_t now = now_ns();
    if (work_us_.size() < work_us_.capacity()) work_us_.push_back(static_cast<double>(now - woke) * 1e-3);
    if (now > tick) {
      ++overruns_;
      if (now - tick > max_backlog_ns) {
        spdlog::warn("realtime loop {:.1f} ms behind at step {}: re-anchoring the ticks", (now - tick) * 1e-6, k);
        tick = now;
      }
    }
  }
}

void PlantNode::update_status(bool force) {
  const std::int64_t now = now_ns();
  if (!force && now - last_status_ns_ < kStatusIntervalNs) return;
  last_status_ns_ = now;
  auto& s = node_.status();
  const dds::ReaderStatus rs = command_reader_->status();
  s.matched_writers = static_cast<std::uint32_t>(std::max(0, rs.matched_writers));
  s.matched_readers = static_cast<std::uint32_t>(std::max(0, joint_writer_->status().matched_readers));
  if (running_) {
    s.offered_deadline_missed =
        static_cast<std::uint32_t>(joint_writer_->status().offered_deadline_missed - offered_deadline_base_);
    s.requested_deadline_missed = static_cast<std::uint32_t>(rs.requested_deadline_missed - requested_deadline_base_);
  }
  s.sim_time = sim_time(steps_done_);
  s.samples = steps_done_;
  s.rejected_commands = static_cast<std::uint32_t>(state_.counters.commands_rejected_non_finite +
                                                   state_.counters.commands_rejected_size);
  s.late_commands = static_cast<std::uint32_t>(late_);
  s.saturated_commands = static_cast<std::uint32_t>(state_.counters.commands_saturated);
  node_.publish_status(true);
}

std::string PlantNode::counters_text() {
  const auto& c = state_.counters;
  const auto& s = node_.status();
  // The longest silence is what a watchdog must ride through (periods without a fresh command).
  return fmt::format("late {}, failover {}, rejected {}, saturated {}, stale {}, safe stops {}, longest silence {} "
                     "periods, deadline missed offered {} requested {}",
                     late_, failover_, c.commands_rejected_non_finite + c.commands_rejected_size, c.commands_saturated, stale_,
                     c.safe_stops, c.longest_silence, s.offered_deadline_missed, s.requested_deadline_missed);
}

void PlantNode::finish_run(std::uint64_t steps) {
  update_status(true);  // takes the deadline counters of the run
  running_ = false;
  auto& status = node_.status();
  std::string text = fmt::format("done: {} of {} steps ({:.4f} s), {}", steps_done_, steps, sim_time(steps_done_),
                                 counters_text());
  if (!lockstep_) {
    jitter_ = summarize_jitter(lateness_us_);
    text += fmt::format(", overruns {}, jitter p50 {:.1f} us p99 {:.1f} us max {:.1f} us", overruns_, jitter_.p50_us,
                        jitter_.p99_us, jitter_.max_us);
    const JitterSummary work = summarize_jitter(work_us_);
    spdlog::info("realtime loop work per period (step + publish): p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us "
                 "(period {:.1f} us)", work.p50_us, work.p99_us, work.max_us, sim_.period_s() * 1e6);
  }
  if (write_failures_ > 0) text += fmt::format(", {} writes refused (lockstep: retried)", write_failures_);
  spdlog::info("{}", text);
  status.state = wire::NodeState::done;
  status.message = text;
  update_status(true);
}

}  // namespace hil::plant
