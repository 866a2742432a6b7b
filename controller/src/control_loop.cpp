#include "control_loop.hpp"

#include <algorithm>
#include <chrono>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hil::controller {

namespace {

using Clock = std::chrono::steady_clock;

double microseconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

}  // namespace

ScheduledSwap parse_scheduled_swap(const std::string& text) {
  const auto first = text.find(':');
  const auto last = text.rfind(':');
  const std::string expected = "expected T:NAME:STRENGTH, e.g. 0.5:ctl-b:30";
  if (first == std::string::npos || first == last) {
    throw std::invalid_argument("--swap-at '" + text + "': " + expected);
  }
  ScheduledSwap s;
  s.to = text.substr(first + 1, last - first - 1);
  const std::string at = text.substr(0, first), strength = text.substr(last + 1);
  std::size_t used = 0;
  try {
    s.at_s = std::stod(at, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != at.size() || at.empty() || !std::isfinite(s.at_s) || s.at_s <= 0.0) {
    throw std::invalid_argument("--swap-at '" + text + "': time '" + at + "' is not a positive number of seconds");
  }
  if (s.to.empty() || s.to.size() > wire::kNameLength) {
    throw std::invalid_argument("--swap-at '" + text + "': the controller name must have 1 to " +
                                std::to_string(wire::kNameLength) + " characters");
  }
  long long v = -1;
  try {
    v = std::stoll(strength, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != strength.size() || strength.empty() || v < 0 || v > std::numeric_limits<std::int32_t>::max()) {
    throw std::invalid_argument("--swap-at '" + text + "': strength '" + strength + "' is not an integer in 0.." +
                                std::to_string(std::numeric_limits<std::int32_t>::max()));
  }
  s.strength = static_cast<int>(v);
  return s;
}

SwapSchedule::SwapSchedule(std::vector<ScheduledSwap> swaps, std::string name, double period_s)
    : swaps_(std::move(swaps)), name_(std::move(name)), half_step_(0.5 * period_s) {}

void SwapSchedule::add(const ScheduledSwap& swap) {
  const auto later = std::upper_bound(swaps_.begin() + static_cast<std::ptrdiff_t>(next_), swaps_.end(), swap.at_s,
                                      [](double at, const ScheduledSwap& s) { return at < s.at_s; });
  swaps_.insert(later, swap);
}

bool SwapSchedule::before_answer(double sim_time, ControlLoop& loop) noexcept {
  bool withhold = false;
  // Hand-overs due at this step: only their controller answers it.
  while (next_ < swaps_.size() && sim_time + half_step_ >= swaps_[next_].at_s) {
    const ScheduledSwap& s = swaps_[next_++];
    if (s.to == name_) {
      loop.set_strength(static_cast<std::uint32_t>(s.strength));
    } else {
      withhold = true;
    }
  }
  return withhold;
}

void to_reference(const wire::TrajectorySample& s, Reference& out) noexcept {
  out.q = s.q;
  out.qd = s.qd;
  out.qdd = s.qdd;
  out.x = s.pose;
  out.xd = s.pose_velocity;
  out.xdd = s.pose_acceleration;
}

// ---------------------------------------------------------------------------------------------

ReferenceBuffer::ReferenceBuffer(std::size_t capacity, int actuators, int pose) {
  const std::size_t size = std::bit_ceil(std::max<std::size_t>(capacity, 1));
  slots_.resize(size);
  tags_.assign(size, kNone);
  mask_ = size - 1;
  for (Reference& r : slots_) {
    for (ActuatorVector* v : {&r.q, &r.qd, &r.qdd}) v->setZero(actuators);
    for (PoseVector* v : {&r.x, &r.xd, &r.xdd}) v->setZero(pose);
  }
}

std::size_t ReferenceBuffer::insert(const wire::TrajectoryChunk& chunk) noexcept {
  std::size_t stored = 0;
  const std::size_t n = chunk.samples.size();
  if (chunk.last && n > 0) {
    end_ = chunk.first_sample + n;
    to_reference(chunk.samples[n - 1], final_);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t k = chunk.first_sample + i;
    if (k < floor_) {
      ++dropped_old_;
      continue;
    }
    if (k - floor_ >= slots_.size()) {
      if (anchored_) {
        ++overflowed_;
        continue;
      }
      drop_before(k - slots_.size() + 1);  // a late joiner's history: keep the newest
    }
    const std::size_t slot = static_cast<std::size_t>(k & mask_);
    to_reference(chunk.samples[i], slots_[slot]);
    tags_[slot] = k;
    ++stored;
  }
  received_ += n;
  return stored;
}

const Reference* ReferenceBuffer::find(std::uint64_t k) const noexcept {
  if (end_ != kNone && k + 1 >= end_) return &final_;
  const std::size_t slot = static_cast<std::size_t>(k & mask_);
  return tags_[slot] == k && k >= floor_ ? &slots_[slot] : nullptr;
}

void ReferenceBuffer::advance_to(std::uint64_t k) noexcept {
  anchored_ = true;
  drop_before(k);
}

void ReferenceBuffer::drop_before(std::uint64_t k) noexcept {
  if (k <= floor_) return;
  // Invalidate the slots passed over (at most the whole ring once).
  const std::uint64_t count = std::min<std::uint64_t>(k - floor_, slots_.size());
  for (std::uint64_t j = 0; j < count; ++j) {
    const std::size_t slot = static_cast<std::size_t>((floor_ + j) & mask_);
    if (tags_[slot] != kNone && tags_[slot] < k) tags_[slot] = kNone;
  }
  floor_ = k;
}

std::size_t ReferenceBuffer::held() const noexcept {
  return static_cast<std::size_t>(std::count_if(tags_.begin(), tags_.end(), [this](std::uint64_t t) {
    return t != kNone && t >= floor_;
  }));
}

// ---------------------------------------------------------------------------------------------

ControlLoop::ControlLoop(const ControlLaw& law, const std::string& controller_id, std::uint32_t strength)
    : law_(law), state_(law.make_state()) {
  command_.controller_id = controller_id;
  command_.law = std::string(law.name());
  command_.strength = strength;
  const int n = law.robot_info().actuators;
  command_.forces.setZero(n);
  command_.diagnostics.setZero(0);
  measurement_.q.setZero(n);
}

bool ControlLoop::answer(const wire::JointState& js, const Reference& reference) noexcept {
  const Clock::time_point start = Clock::now();
  const Eigen::Index n = law_.robot_info().actuators;
  if (js.positions.size() != n || reference.q.size() != n) return false;
  // Hot standby when the plant applied another controller's command over the last step.
  const bool standby = !js.applied_owner.empty() && js.applied_owner != command_.controller_id &&
                       js.applied_command.size() == n;
  // A non-finite reading would stay in the law's integrators and filters for the rest of the
  // run: refused before it reaches them (counted by the node, the plant holds and counts).
  if (!js.positions.allFinite() || !std::isfinite(js.sim_time) || (standby && !js.applied_command.allFinite())) {
    return false;
  }
  standby_ = standby;
  measurement_.time_s = js.sim_time;
  measurement_.q = js.positions;
  // A command the plant held (the owner's answer came late) is not the owner's law's output for
  // this step: back-calculated onto it, a standby's integral took up the difference at every held
  // step and carried it into its take-over (a real-time hand-over runs through held steps: the old
  // owner withholds its answer while the plant has not yet applied the new one). Over a held step
  // the standby advances as the owner does, and follows the applied command again once one comes.
  const bool follows_applied = standby_ && (js.flags & wire::kFlagCommandHeld) == 0;
  const Command c = follows_applied ? law_.track(*state_, measurement_, reference, js.applied_command)
                                    : law_.step(*state_, measurement_, reference);
  saturated_ = c.saturated_actuators > 0;
  command_.answers_sequence = js.sequence_number;
  command_.forces = c.force;
  law_.diagnostics(*state_, diagnostics_);
  command_.diagnostics = diagnostics_;
  command_.compute_time_us = microseconds_between(start, Clock::now());
  return true;
}

// ---------------------------------------------------------------------------------------------
}  // namespace hil::controller
