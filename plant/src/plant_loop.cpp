#include "plant_loop.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>
#include <stdexcept>

namespace hil::plant {

using hil::robots::Wrench;

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kLogIntervalNs = 1'000'000'000;  // rate limit of per-command warnings

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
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
      {"integrator.substeps", "plant.integrator_substeps (--substeps)"},
      {"start_pose", "--start-pose"},
      {"robot", "--robot"},
  };
  for (const auto& [field, option] : kFields) {
    if (message.find(std::string("'") + field + "'") != std::string::npos) return std::string(option) + ": " + message;
  }
  return message;
}

PlantState build_initial_state(const PlantSimulator& sim) {
  try {
    return sim.initial_state();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--start-pose: ") + e.what());
  }
}


}  // namespace

PlantSimulator build_simulator(const PlantOptions& options) {
  const PlantConfig config = make_plant_config(options);
  try {
    return PlantSimulator(config);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(with_option_names(e.what()));
  }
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
  const MachineOptions& m = o.machine;
  c.mismatch.mass_scale = m.mass_scale;
  c.mismatch.inertia_scale = m.inertia_scale;
  c.mismatch.geometry_offset_m = m.geometry_offset_m;
  c.mismatch.seed = static_cast<unsigned long>(o.seed);
  c.friction.enabled = m.friction;
  c.substeps = m.integrator_substeps;
  c.encoder.noise_counts.assign(static_cast<std::size_t>(info.actuators), m.encoder_noise_counts);
  c.encoder.seed = o.seed;
  if (m.gearhead_backlash_arcmin > 0.0 && !(m.gearhead_stiffness_nm_per_arcmin > 0.0)) {
    throw std::invalid_argument("plant.gearhead_backlash_arcmin (--gear-backlash) is " +
                                std::to_string(m.gearhead_backlash_arcmin) +
                                " but plant.gearhead_stiffness_nm_per_arcmin is 0 (rigid): backlash needs a stiffness");
  }
  if (m.gearhead_stiffness_nm_per_arcmin > 0.0) {
    constexpr double kRadPerArcmin = std::numbers::pi / (180.0 * 60.0);
    hil::robots::ActuatorVector rotor;
    nominal->rotor_inertia(rotor);
    c.gearhead.stiffness.assign(static_cast<std::size_t>(info.actuators), 0.0);
    c.gearhead.backlash.assign(static_cast<std::size_t>(info.actuators), 0.0);
    for (int i = 0; i < info.actuators; ++i) {
      if (!(rotor[i] > 0.0)) continue;
      c.gearhead.stiffness[static_cast<std::size_t>(i)] = m.gearhead_stiffness_nm_per_arcmin / kRadPerArcmin;
      c.gearhead.backlash[static_cast<std::size_t>(i)] = m.gearhead_backlash_arcmin * kRadPerArcmin;
    }
    if (!c.gearhead.compliant()) {
      throw std::invalid_argument("plant.gearhead_stiffness_nm_per_arcmin (--gear-stiffness): robot '" + info.name +
                                  "' has no geared actuator (its model gives no rotor inertia behind a gearhead)");
    }
  }
  c.gearhead.damping_ratio = m.gearhead_damping_ratio;
  c.watchdog_periods =
      m.watchdog_periods > 0 ? m.watchdog_periods : default_watchdog_periods(info.period_s, o.timing == "realtime");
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
  if (duration > robots::kMaxContactDurationS || wrench.head<3>().norm() > robots::kMaxContactForceN ||
      wrench.tail<3>().norm() > robots::kMaxContactTorqueNm) {
    return false;
  }
  Segment s;
  s.id = id;
  s.start = apply_time < 0.0 ? now_s : apply_time;
  s.duration = duration;
  s.wrench = wrench;
  const std::size_t n = std::min(source.size(), kSourceLength);
  std::memcpy(s.source.data(), source.data(), n);
  s.source[n] = '\0';
  // Kept in order of start time (equal starts in the order received), so that a step looks only at
  // the segments that have begun: the batch hands the plan, and with it the milling schedule, out a
  // second ahead, and scanning every future segment at each step took 15 % of a run.
  const auto live = segments_.begin() + static_cast<std::ptrdiff_t>(first_);
  if (const auto same = std::find_if(live, segments_.end(), [&](const Segment& e) { return e.id == id; });
      same != segments_.end()) {
    segments_.erase(same);
  }
  const auto at = std::upper_bound(segments_.begin() + static_cast<std::ptrdiff_t>(first_), segments_.end(), s.start,
                                   [](double start, const Segment& other) { return start < other.start; });
  segments_.insert(at, s);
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
  for (auto other_it = segments_.begin() + static_cast<std::ptrdiff_t>(first_); other_it != segments_.end(); ++other_it) {
    const Segment& other = *other_it;
    if (other.start > t + kTimeTolerance) break;
    if (&other == &s || other.duration > 0.0) continue;
    if (std::strcmp(other.source.data(), s.source.data()) != 0) continue;
    if (other.start > s.start || (other.start == s.start && other.id > s.id)) return false;
  }
  return true;
}

Wrench WrenchSchedule::at(double t) const noexcept {
  Wrench sum = Wrench::Zero();
  for (auto it = segments_.begin() + static_cast<std::ptrdiff_t>(first_); it != segments_.end(); ++it) {
    if (it->start > t + kTimeTolerance) break;
    if (active(*it, t)) sum += it->wrench;
  }
  return sum;
}

void WrenchSchedule::prune(double t) {
  // A timed segment that has ended, or a duration-0 one already replaced, stays inactive for
  // every later time (replacements only accumulate as t grows).
  const auto live = segments_.begin() + static_cast<std::ptrdiff_t>(first_);
  const auto begun =
      std::find_if(live, segments_.end(), [&](const Segment& s) { return s.start > t + kTimeTolerance; });
  // Decided first, for every begun segment against the schedule as it is; then the kept ones move
  // to the back of the begun range (in order) and the live range starts after the dropped ones,
  // without shifting the future segments at every step.
  bool any = false;
  for (auto it = live; it != begun; ++it) {
    it->drop = it->duration > 0.0 ? !(t + kTimeTolerance < it->start + it->duration) : !active(*it, t);
    any = any || it->drop;
  }
  if (!any) return;
  auto write = begun;
  for (auto read = begun; read != live;) {
    --read;
    if (!read->drop) *--write = *read;
  }
  first_ = static_cast<std::size_t>(write - segments_.begin());
  // The dropped ones are let go of now and then, in one move.
  if (first_ >= 256 && 2 * first_ >= segments_.size()) {
    segments_.erase(segments_.begin(), segments_.begin() + static_cast<std::ptrdiff_t>(first_));
    first_ = 0;
  }
}

bool WrenchSchedule::add(const wire::ContactWrench& w, double now_s) {
  if (w.source == "horizon") {
    extend_horizon(w.apply_time);
    return true;
  }
  Wrench v;
  v << w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2];
  return add(w.id, w.apply_time, w.duration, v, w.source, now_s);
}

// ---------------------------------------------------------------- the step

PlantLoop::PlantLoop(const PlantOptions& options, std::int64_t lease_ns)
    : options_(options),
      sim_(build_simulator(options)),
      state_(build_initial_state(sim_)),
      arbiter_(ArbiterConfig{lease_ns, options.machine.failover_after_missing, sim_.info().actuators}) {
  joint_msg_.positions.setZero(sim_.info().actuators);
}

void PlantLoop::set_wrench(std::uint64_t k) {
  const double t = sim_time(k);
  const Wrench w = wrenches_.at(t);
  wrenches_.prune(t);
  sim_.set_wrench(state_, w);  // finite by construction of the schedule
}

void PlantLoop::fill_joint_state(std::uint64_t k, double t, std::uint32_t flags) {
  joint_msg_.sequence_number = k;
  joint_msg_.sim_time = t;
  joint_msg_.positions = state_.encoder_position;
  joint_msg_.applied_command = state_.applied_force;
  joint_msg_.applied_answer = applied_answer_;
  joint_msg_.applied_owner = applied_owner_;
  joint_msg_.flags = flags;
}

void PlantLoop::fill_records(std::uint64_t k, bool lockstep) {
  const double t = sim_time(k);
  std::uint32_t flags = 0;
  if (state_.safe_stop()) flags |= wire::kFlagSafeStop;
  if (state_.last_command_saturated) flags |= wire::kFlagSaturated;
  if (state_.last_command_rejected) flags |= wire::kFlagCommandRejected;
  if (last_step_held_) flags |= wire::kFlagCommandHeld;
  if (last_step_failover_) flags |= wire::kFlagFailover;
  if (lockstep) flags |= wire::kFlagLockstep;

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
  truth_msg_.tick_lateness_us = tick_lateness_us_;
  truth_msg_.applied_owner = applied_owner_;
  truth_msg_.applied_answer = applied_answer_;
  truth_msg_.flags = flags;
  // Braking applies no law's output: no law internals belong to the step.
  if (state_.safe_stop()) {
    truth_msg_.applied_diagnostics.resize(0);
  } else {
    truth_msg_.applied_diagnostics = applied_diagnostics_;
  }
}

void PlantLoop::offer(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::int64_t source_ns,
                      std::uint64_t step, std::uint64_t writer) {
  const Intake i = arbiter_.offer(command, arrival_ns, source_ns, step, writer);
  if (i == Intake::accepted) return;
  if (i == Intake::stale) {
    ++stale_;
    return;
  }
  ++refused_;
  ++refused_by_[static_cast<std::size_t>(i)];
  std::uint64_t earlier = 0;
  if (may_log(refuse_log_.last_ns, refuse_log_.suppressed, earlier)) {
    spdlog::warn("refused a command from '{}' answering {}: {}; never applied{}", command.controller_id,
                 command.answers_sequence, intake_name(i),
                 earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
  }
}

void PlantLoop::apply(const Decision& decision, double latency_us, std::int64_t now) {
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
                       "answers again or its lease runs out",
                       sim_time(steps_done_), arbiter_.owner(now), arbiter_.consecutive_missing(),
                       command.controller_id);
        }
      } else if (applied_owner_ != command.controller_id || was_failing_over_) {
        spdlog::info("t = {:.4f} s: applying commands of '{}' (was '{}'{})", sim_time(steps_done_),
                     command.controller_id, applied_owner_, was_failing_over_ ? ", a failover" : "");
      }
      was_failing_over_ = failover;
      applied_owner_ = command.controller_id;
      applied_latency_us_ = latency_us;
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

void PlantLoop::hold() {
  last_step_held_ = true;
  last_step_failover_ = false;
  applied_latency_us_ = 0.0;
}

void PlantLoop::count_late(std::uint64_t k, bool lockstep, double step_timeout_s) {
  ++late_;
  hold();
  std::uint64_t earlier = 0;
  if (may_log(late_log_.last_ns, late_log_.suppressed, earlier)) {
    spdlog::warn("no command answering step {} (t = {:.4f} s){}; previous command held{}", k, sim_time(k),
                 lockstep ? fmt::format(" within {} s", step_timeout_s) : std::string(" at the tick"),
                 earlier ? fmt::format(" ({} more since the last report)", earlier) : std::string());
  }
}

void PlantLoop::ignore(const Decision& decision) {
  if (decision.command != nullptr) sim_.apply_command(state_, decision.command->forces);  // counted as ignored: latched
  hold();
}

bool PlantLoop::step() {
  const bool was_safe_stop = state_.safe_stop();
  sim_.step(state_);
  ++steps_done_;
  return state_.safe_stop() && !was_safe_stop;
}

std::string PlantLoop::counters_text() const {
  const auto& c = state_.counters;
  // The longest silence is what a watchdog must ride through (periods without a fresh command).
  // The status message is bounded: the intake's breakdown only when something was refused there.
  const std::string intake =
      refused_ == 0 ? std::string()
                    : fmt::format(" (at intake: malformed {}, future {}, duplicate {}, forged {})", refused(Intake::malformed),
                                  refused(Intake::future), refused(Intake::duplicate), refused(Intake::forged));
  return fmt::format("late {}, failover {}, rejected {}{}, saturated {}, stale {}, safe stops {}, longest silence {} "
                     "periods",
                     late_, failover_, rejected(), intake, c.commands_saturated, stale_, c.safe_stops, c.longest_silence);
}

std::string PlantLoop::safe_stop_text() const {
  const char* reason = to_string(state_.safe_stop_reason);
  return state_.safe_stop_reason == SafeStopReason::Watchdog
             ? fmt::format("safe stop: {} ({} periods without a command) at t = {:.4f} s", reason,
                           sim_.config().watchdog_periods, sim_time(steps_done_))
             : fmt::format("safe stop: {} at t = {:.4f} s", reason, sim_time(steps_done_));
}

}  // namespace hil::plant
