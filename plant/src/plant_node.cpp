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

// The loop topics' timing (deadline, lease) of the robot's period.
dds::LoopTiming lease_timing(const PlantOptions& o) {
  double period_s = 0.0;
  try {
    period_s = hil::robots::make_robot(o.robot)->info().period_s;
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("--robot '") + o.robot + "': " + e.what());
  }
  return dds::loop_timing(o.timing, period_s, o.step_timeout_s);
}

}  // namespace

// ---------------------------------------------------------------- options

namespace {

// The machine's parameters, from their one table.
void add_machine_options(CLI::App& app, MachineOptions& m) {
  for (const MachineParameter& p : kMachineParameters) {
    const std::string flag(p.flag);
    const std::string help(p.help);
    if (p.on != nullptr) {
      app.add_flag_callback(flag, [&m, on = p.on] { m.*on = false; }, help);
      continue;
    }
    // The table's own range check, so a bad option reads as a bad scenario key does.
    const CLI::Validator in_range(
        [&p](std::string& text) {
          double v = 0.0;
          if (!CLI::detail::lexical_cast(text, v)) return "expected a number, got '" + text + "'";
          return out_of_range(p, v);
        },
        p.range == MachineRange::positive       ? "POSITIVE"
        : p.range == MachineRange::non_negative ? "NONNEGATIVE"
                                                : "INT in [" + std::to_string(p.min) + " - " + std::to_string(p.max) + "]");
    CLI::Option* option = p.real != nullptr ? app.add_option(flag, m.*p.real, help) : app.add_option(flag, m.*p.count, help);
    option->check(in_range)->capture_default_str();
  }
}

}  // namespace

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
  add_machine_options(app, o.machine);
  app.add_flag("--wait-wrench-horizon", o.wait_wrench_horizon,
               "lockstep: before stepping at t, wait until the contact-wrench schedule is complete past t");
  app.add_option("--start-pose", o.start_pose, "start pose, comma-separated operational coordinates (m, rad)")
      ->delimiter(',');
  app.add_option("--rt-priority", o.rt_priority,
                 "realtime: SCHED_FIFO priority 1-99 of the stepping thread, memory locked (0: normal scheduling)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
}

std::vector<std::string> plant_arguments(const PlantOptions& o) {
  // 17 significant digits: the value parses back bit for bit.
  const auto exact = [](double v) { return fmt::format("{:.17g}", v); };
  std::vector<std::string> a{"--robot",         o.robot,
                             "--timing",        o.timing,
                             "--seed",          std::to_string(o.seed),
                             "--step-timeout",  exact(o.step_timeout_s)};
  for (const MachineParameter& p : kMachineParameters) {
    if (p.real != nullptr) a.insert(a.end(), {std::string(p.flag), exact(o.machine.*p.real)});
    if (p.count != nullptr) a.insert(a.end(), {std::string(p.flag), std::to_string(o.machine.*p.count)});
    if (p.on != nullptr && !(o.machine.*p.on)) a.emplace_back(p.flag);
  }
  if (o.wait_wrench_horizon) a.emplace_back("--wait-wrench-horizon");
  if (!o.first_owner.empty()) a.insert(a.end(), {"--first-owner", o.first_owner});
  if (o.rt_priority > 0) a.insert(a.end(), {"--rt-priority", std::to_string(o.rt_priority)});
  if (!o.start_pose.empty()) {
    std::string pose;
    for (const double v : o.start_pose) pose += (pose.empty() ? "" : ",") + exact(v);
    a.insert(a.end(), {"--start-pose", pose});
  }
  return a;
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
      timing_(lease_timing(options)),
      loop_(options, static_cast<std::int64_t>(timing_.ownership_lease.count())),
      lockstep_(options.timing == "lockstep"),
      node_(node_options, wire::NodeRole::plant) {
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
  const auto& sim = loop_.sim();
  const auto& info = sim.info();
  spdlog::info("plant {}: {} timing, period {} ms, {} RK4 sub-steps, step timeout {} s, watchdog {} periods{}{}",
               info.name, options_.timing, sim.period_s() * 1e3, sim.substeps(), options_.step_timeout_s,
               sim.config().watchdog_periods, options_.machine.friction ? "" : ", no friction",
               options_.wait_wrench_horizon ? ", waits for the wrench horizon" : "");
  spdlog::info("plant {}: mismatch mass ×{} inertia ×{} geometry σ {} m (seed {}), encoder noise {} counts; start at {}",
               info.name, options_.machine.mass_scale, options_.machine.inertia_scale, options_.machine.geometry_offset_m,
               options_.seed, options_.machine.encoder_noise_counts, pose_text(info, loop_.state().pose));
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
    const bool horizon = w.source == "horizon";
    if (!loop_.wrenches().add(w, now_sim_s_.load(std::memory_order_relaxed))) {
      if (refused_wrenches_.fetch_add(1, std::memory_order_relaxed) < 20) {
        spdlog::warn("contact wrench {} from '{}' refused: non-finite, a negative duration, or beyond {} N, {} N·m or "
                     "{} s; never applied",
                     w.id, w.source, robots::kMaxContactForceN, robots::kMaxContactTorqueNm,
                     robots::kMaxContactDurationS);
      }
    } else if (!horizon) {
      spdlog::debug("contact wrench {} from '{}': t {} s for {} s", w.id, w.source, w.apply_time, w.duration);
    }
  }
  if (any) wrench_cv_.notify_all();
}

int PlantNode::run() {
  auto& status = node_.status();
  status.state = wire::NodeState::ready;
  status.message = "ready: " + loop_.sim().info().name + ", " + options_.timing;
  update_status(true);
  on_wrench_data();
  try {
    while (protocol_.poll()) {
      if (pending_steps_ > 0) {
        run_steps(std::exchange(pending_steps_, 0));
        if (!protocol_.poll()) break;
      }
      // Nothing is stepping: keep the queue empty so a new run starts from fresh answers, and
      // the arbiter up to date on who is live and how strong.
      take_commands(last_published_);  // between runs: the last run's late answers are not future ones
      publish_idle_state();
      on_wrench_data();
      update_status();
      std::this_thread::sleep_for(kPollSlice);
    }
    spdlog::info(protocol_.shutdown_requested() ? "RUN_SHUTDOWN: exiting" : "stop signal: exiting");
  } catch (const std::exception& e) {
    spdlog::error("plant failed: {}", e.what());
    status.state = wire::NodeState::failed;
    status.message = std::string("failed: ") + e.what();
    update_status(true);
    return dds::exit_failed;
  }
  return dds::exit_ok;
}

void PlantNode::run_steps(std::uint64_t steps) {
  ran_ = true;
  running_ = true;
  offered_deadline_base_ = joint_writer_->status().offered_deadline_missed;
  requested_deadline_base_ = command_reader_->status().requested_deadline_missed;
  auto& status = node_.status();
  status.state = loop_.safe_stop() ? wire::NodeState::safe_stop : wire::NodeState::running;
  status.message = fmt::format("running: {} steps of {} us, {}", steps, loop_.sim().period_s() * 1e6, options_.timing);
  spdlog::info("RUN_START: {} steps ({} s simulated), {}", steps, static_cast<double>(steps) * loop_.sim().period_s(),
               options_.timing);
  update_status(true);
  loop_.reset_run();
  last_published_ = 0;
  if (lockstep_) {
    run_lockstep(steps);
  } else {
    run_realtime(steps);
  }
  finish_run(steps);
}

PlantNode::Control PlantNode::service_control() {
  if (!protocol_.poll()) return Control::shutdown;
  return std::exchange(stop_stepping_, false) ? Control::stop_stepping : Control::proceed;
}

void PlantNode::start(double duration_s) {
  if (running_) {
    spdlog::warn("RUN_START ignored: a run is in progress");
    return;
  }
  if (ran_ || pending_steps_ > 0) {
    spdlog::warn("RUN_START ignored: this plant already ran (one run per process)");
    return;
  }
  const double steps = std::round(duration_s / loop_.sim().period_s());
  if (steps < 1.0 || steps > 1e12) {
    spdlog::warn("RUN_START ignored: {} s is not a run duration of at least one period of {} s", duration_s,
                 loop_.sim().period_s());
    return;
  }
  pending_steps_ = static_cast<std::uint64_t>(steps);
}

void PlantNode::stop() {
  if (!running_) return;
  spdlog::info("RUN_STOP at t = {:.4f} s: stepping ends", loop_.sim_time(loop_.steps_done()));
  stop_stepping_ = true;
}

void PlantNode::rearm() {
  if (!running_) {
    if (loop_.rearm()) {
      spdlog::info("re-armed after the run");
      node_.status().state = ran_ ? wire::NodeState::done : wire::NodeState::ready;
    }
    return;
  }
  if (loop_.rearm()) {
    spdlog::info("RUN_REARM at t = {:.4f} s: safe stop cleared, holding until the next command",
                 loop_.sim_time(loop_.steps_done()));
    node_.status().state = wire::NodeState::running;
    node_.status().message = fmt::format("running: re-armed at t = {:.4f} s", loop_.sim_time(loop_.steps_done()));
    update_status(true);
  } else {
    spdlog::info("RUN_REARM ignored: not in safe stop");
  }
}

void PlantNode::shutdown() {
  if (running_) spdlog::info("RUN_SHUTDOWN at t = {:.4f} s", loop_.sim_time(loop_.steps_done()));
}

bool PlantNode::prepare_wrench(std::uint64_t k, Control& control) {
  const double t = loop_.sim_time(k);
  on_wrench_data();
  std::unique_lock lock(wrench_mutex_);
  if (lockstep_ && options_.wait_wrench_horizon) {
    const std::int64_t since = now_ns();
    bool told = false;
    while (!loop_.wrenches().complete_at(t)) {
      lock.unlock();
      control = service_control();
      if (control != Control::proceed) return false;
      update_status();
      if (!told && now_ns() - since > kNsPerS) {
        spdlog::info("waiting for the contact-wrench schedule to pass t = {:.4f} s (horizon {:.4f} s)", t,
                     loop_.wrenches().horizon());
        told = true;
      }
      lock.lock();
      wrench_cv_.wait_for(lock, kPollSlice, [this] { return wrench_pending_.load(std::memory_order_acquire); });
      lock.unlock();
      on_wrench_data();
      lock.lock();
    }
  }
  loop_.set_wrench(k);
  return true;
}

void PlantNode::publish_idle_state() {
  const std::int64_t now = now_ns();
  if (now - last_idle_state_ns_ < kIdleStateIntervalNs || joint_writer_->status().matched_readers == 0) return;
  last_idle_state_ns_ = now;
  loop_.fill_joint_state(wire::kNoStep, 0.0, loop_.safe_stop() ? wire::kFlagSafeStop : 0U);
  joint_writer_->write(loop_.joint_state());
}

void PlantNode::take_commands(std::uint64_t step) {
  dds::SampleInfo info;
  while (command_reader_->take(command_msg_, &info)) {
    const std::int64_t now = now_ns();
    batch_newest_source_ns_ = std::max(batch_newest_source_ns_, info.source_timestamp_ns);
    loop_.offer(command_msg_, now, info.source_timestamp_ns, step, info.writer);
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
  last_published_ = k;
  loop_.fill_records(k, lockstep_);
  // Truth first: the controller's answer to the joint state may not overtake the record of it.
  // KEEP_ALL reliable: a write refused because the supervisor's reader is full is lost, so in
  // lockstep the plant lets itself be flow-controlled and retries (nothing waits on the wall
  // clock); in realtime it counts the loss and goes on.
  while (!truth_writer_->write(loop_.truth())) {
    ++write_failures_;
    if (!lockstep_ || dds::stop_requested()) break;
    if (write_failures_ == 1 || write_failures_ % 100 == 0) {
      spdlog::warn("plant truth {} not accepted by the middleware (a reader is not keeping up); retrying", k);
    }
  }
  if (!joint_writer_->write(loop_.joint_state())) ++write_failures_;
}

PlantNode::Answer PlantNode::wait_for_answer(std::uint64_t k, std::int64_t published_ns) {
  Answer a;
  const std::int64_t deadline = published_ns + static_cast<std::int64_t>(options_.step_timeout_s * 1e9);
  for (;;) {
    take_commands(k);
    // Re-read each time: the owner can change while the plant waits (a stronger answer, a lease
    // run out), and then the new owner's answer to k decides.
    if (loop_.owner_answered(k, now_ns())) {
      a.found = true;
      return a;
    }
    a.control = service_control();
    if (a.control != Control::proceed) {
      a.interrupted = true;
      return a;
    }
    // A plant waiting out step timeouts is alive: two in a row had the supervisor take it for silent.
    update_status();
    const dds::ReaderStatus rs = command_reader_->status();
    if (rs.alive_writers > 0) writers_gone_ = false;
    if (rs.matched_writers == 0) return a;  // nobody can answer
    // Every controller has lost its liveliness, and a step already waited out the whole timeout
    // so: they are taken for gone, and each later step waits one lease, not the whole timeout,
    // until a writer is alive again. The first such step waits the whole timeout, because a
    // stalled process (SIGSTOP, a loaded machine) loses its liveliness as a dead one does, and a
    // stall shorter than the timeout must change nothing in lockstep. Not zero: a standby is
    // reported alive again only once its next sample is delivered (Cyclone DDS readers), so it
    // needs a step to show up; rushing past would trip the watchdog during a hand-over.
    std::int64_t until = deadline;
    if (rs.alive_writers == 0 && writers_gone_) {
      until = std::min(deadline, published_ns + static_cast<std::int64_t>(timing_.liveliness_lease.count()));
    }
    const std::int64_t now = now_ns();
    if (now >= until) {
      if (rs.alive_writers == 0) writers_gone_ = true;
      if (until < deadline) {
        spdlog::debug("step {}: no live command writer ({} matched): waited one lease", k, rs.matched_writers);
      }
      return a;
    }
    command_reader_->wait(std::min<std::chrono::nanoseconds>(std::chrono::nanoseconds(until - now), kPollSlice));
  }
}

void PlantNode::apply(const Decision& decision, std::int64_t published_ns) {
  // An arrival not after the publication cannot be this answer's: then the time it was taken.
  const std::int64_t arrival = arrival_of(decision);
  const std::int64_t received = arrival > published_ns ? arrival : decision.arrival_ns;
  loop_.apply(decision, static_cast<double>(received - published_ns) * 1e-3, now_ns());
}

void PlantNode::drain_ignored_commands(std::uint64_t k) {
  take_commands(k);
  loop_.ignore(loop_.decide(k, now_ns(), true));
  batch_newest_source_ns_ = 0;
}

void PlantNode::after_step(bool latched) {
  now_sim_s_.store(loop_.sim_time(loop_.steps_done()), std::memory_order_relaxed);
  if (latched) {
    auto& status = node_.status();
    status.state = wire::NodeState::safe_stop;
    status.message = loop_.safe_stop_text();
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
    if (loop_.arbiter().owner(now_ns()) == options_.first_owner) return;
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
    if (loop_.safe_stop()) {
      drain_ignored_commands(k);
    } else {
      const Answer a = wait_for_answer(k, published);
      if (a.interrupted) return;
      // Past the step timeout a standby's answer stands in at once: the timeout is the lockstep
      // plant's whole patience.
      const Decision d = loop_.decide(k, now_ns(), /*allow_failover_now=*/true);
      if (d.command != nullptr) {
        apply(d, published);
      } else {
        loop_.count_late(k, lockstep_, options_.step_timeout_s);
      }
      batch_newest_source_ns_ = 0;
    }
    after_step(loop_.step());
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
    // Each page locked once touched, as the controllers lock theirs (controller/src/realtime.cpp).
    if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) != 0) spdlog::warn("mlockall refused ({})", std::strerror(errno));
  }
  lateness_us_.clear();
  lateness_us_.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(steps, 50'000'000)));
  work_us_.clear();
  work_us_.reserve(lateness_us_.capacity());
  const auto period_ns = static_cast<std::int64_t>(std::llround(loop_.sim().period_s() * 1e9));
  // Behind by more than this, the loop gives up catching up and re-anchors its ticks.
  const std::int64_t max_backlog_ns = std::max<std::int64_t>(20 * period_ns, 5'000'000);
  Control control = Control::proceed;
  if (!prepare_wrench(0, control)) return;
  loop_.note_tick_lateness(0.0);
  publish_step(0);
  std::int64_t published = now_ns();
  std::int64_t tick = published + period_ns;
  // What a re-anchoring gave up on: the next tick's lateness against the schedule it left, so that
  // a stall (SIGSTOP, the machine) shows in the lateness figures wherever in the step it fell.
  std::int64_t abandoned_ns = 0;
  for (std::uint64_t k = 0;;) {
    sleep_until_ns(tick);
    const std::int64_t woke = now_ns();
    const double lateness_us = static_cast<double>(woke - tick + abandoned_ns) * 1e-3;
    if (lateness_us_.size() < lateness_us_.capacity()) lateness_us_.push_back(lateness_us);
    loop_.note_tick_lateness(lateness_us);
    abandoned_ns = 0;

    take_commands(k);  // the owner's answers to older states, arrived after their tick, are stale
    const Decision d = loop_.decide(k, woke);
    if (loop_.safe_stop()) {
      loop_.ignore(d);
    } else if (d.command != nullptr) {
      apply(d, published);
    } else {
      loop_.count_late(k, lockstep_, options_.step_timeout_s);
    }
    batch_newest_source_ns_ = 0;
    after_step(loop_.step());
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
        abandoned_ns = now - tick;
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
  s.sim_time = loop_.sim_time(loop_.steps_done());
  s.samples = loop_.steps_done();
  s.rejected_commands = static_cast<std::uint32_t>(loop_.rejected());
  s.late_commands = static_cast<std::uint32_t>(loop_.late());
  s.saturated_commands = static_cast<std::uint32_t>(loop_.saturated());
  node_.publish_status(true);
}

std::string PlantNode::counters_text() {
  const auto& s = node_.status();
  const std::uint64_t refused_wrenches = refused_wrenches_.load(std::memory_order_relaxed);
  return fmt::format("{}{}, deadline missed offered {} requested {}", loop_.counters_text(),
                     refused_wrenches > 0 ? fmt::format(", refused wrenches {}", refused_wrenches) : std::string(),
                     s.offered_deadline_missed,
                     s.requested_deadline_missed);
}

void PlantNode::finish_run(std::uint64_t steps) {
  update_status(true);  // takes the deadline counters of the run
  running_ = false;
  auto& status = node_.status();
  std::string text = fmt::format("done: {} of {} steps ({:.4f} s), {}", loop_.steps_done(), steps,
                                 loop_.sim_time(loop_.steps_done()), counters_text());
  if (!lockstep_) {
    jitter_ = summarize_jitter(lateness_us_);
    text += fmt::format(", overruns {}, jitter p50 {:.1f} us p99 {:.1f} us max {:.1f} us", overruns_, jitter_.p50_us,
                        jitter_.p99_us, jitter_.max_us);
    const JitterSummary work = summarize_jitter(work_us_);
    spdlog::info("realtime loop work per period (step + publish): p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us "
                 "(period {:.1f} us)", work.p50_us, work.p99_us, work.max_us, loop_.sim().period_s() * 1e6);
  }
  if (write_failures_ > 0) text += fmt::format(", {} writes refused (lockstep: retried)", write_failures_);
  spdlog::info("{}", text);
  status.state = wire::NodeState::done;
  status.message = text;
  update_status(true);
}

}  // namespace hil::plant
