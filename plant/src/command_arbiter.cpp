// The plant's choice of whose answer to apply (rules: command_arbiter.hpp).

#include "command_arbiter.hpp"

#include <algorithm>

namespace hil::plant {

CommandArbiter::CommandArbiter(ArbiterConfig config) : config_(config) { slots_.reserve(kMaxControllers); }

bool CommandArbiter::deaf(const Slot& s) const noexcept {
  const auto grace = static_cast<std::uint64_t>(std::max(config_.failover_after_missing, 1));
  return !s.has_answer && latest_step_ > s.first_heard_step + grace;
}

CommandArbiter::Slot& CommandArbiter::slot_for(const std::string& id, std::uint64_t step) {
  for (Slot& s : slots_) {
    if (s.latest.controller_id == id) return s;
  }
  if (slots_.size() < kMaxControllers) {
    slots_.emplace_back();
    slots_.back().first_heard_step = step;
    return slots_.back();
  }
  // Full: the newcomer takes the place of the longest-silent controller (a stranger cycling
  // through names cannot push out a live owner while fewer than kMaxControllers are live).
  auto quietest = std::min_element(slots_.begin(), slots_.end(),
                                   [](const Slot& a, const Slot& b) { return a.heard_ns < b.heard_ns; });
  *quietest = Slot{};
  quietest->first_heard_step = step;
  return *quietest;
}

const char* intake_name(Intake i) noexcept {
  switch (i) {
    case Intake::accepted: return "accepted";
    case Intake::stale: return "stale";
    case Intake::malformed: return "malformed";
    case Intake::future: return "an answer to a step not yet published";
    case Intake::duplicate: return "a duplicated answer";
    case Intake::forged: return "a controller_id another live writer speaks as";
  }
  return "?";
}

bool CommandArbiter::forces_fit(const wire::TorqueCommand& c) const noexcept {
  return (config_.actuators == 0 || c.forces.size() == config_.actuators) && c.forces.allFinite();
}

Intake CommandArbiter::check(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::uint64_t step,
                             std::uint64_t writer) const noexcept {
  if (command.controller_id.empty()) return Intake::malformed;
  const bool answer = command.answers_sequence != wire::kAnswersNothing;
  if (answer && command.answers_sequence > step) return Intake::future;
  bool known = false;  // a live controller, heard from this writer
  for (const Slot& s : slots_) {
    if (s.latest.controller_id != command.controller_id) continue;
    if (writer != 0 && s.writer != 0 && s.writer != writer && live(s, arrival_ns)) return Intake::forged;
    if (answer && s.has_answer && s.answer.answers_sequence == command.answers_sequence && (writer == 0 || s.writer == writer)) {
      return Intake::duplicate;
    }
    known = live(s, arrival_ns);
    break;
  }
  // Bad forces from a controller the plant knows are its answer all the same: the plant rejects it
  // when it applies it (the step is held and flagged, not waited for). From a sender it does not
  // know, they are refused here: they never bring a controller in.
  if (answer && !known && !forces_fit(command)) return Intake::malformed;
  return Intake::accepted;
}

Intake CommandArbiter::offer(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::int64_t source_ns,
                             std::uint64_t step, std::uint64_t writer) {
  latest_step_ = std::max(latest_step_, step);
  if (const Intake refused = check(command, arrival_ns, step, writer); refused != Intake::accepted) return refused;
  const bool was_owner = owner(arrival_ns) == command.controller_id;
  Slot& s = slot_for(command.controller_id, step);
  // A known controller's bad answer does not change its strength: only good samples do.
  if (forces_fit(command) || command.answers_sequence == wire::kAnswersNothing) {
    s.latest = command;  // copy-assignment reuses the slot's capacity: no allocation once warm
  }
  s.heard_ns = arrival_ns;
  s.heard_step = step;
  s.writer = writer;
  if (command.answers_sequence == wire::kAnswersNothing) return Intake::accepted;
  // Answers arrive in order per writer; an older one never replaces a newer one.
  if (!s.has_answer || command.answers_sequence >= s.answer.answers_sequence) {
    s.answer = command;
    s.has_answer = true;
    s.answer_arrival_ns = arrival_ns;
    s.answer_source_ns = source_ns;
  }
  return was_owner && command.answers_sequence < step ? Intake::stale : Intake::accepted;
}

const CommandArbiter::Slot* CommandArbiter::strongest(std::int64_t now, const Slot* except,
                                                      std::uint64_t answering) const {
  const Slot* best = nullptr;
  for (const Slot& s : slots_) {
    if (&s == except || !live(s, now)) continue;
    if (answering != wire::kAnswersNothing && !(s.has_answer && s.answer.answers_sequence == answering)) continue;
    if (deaf(s)) continue;
    if (best == nullptr || s.latest.strength > best->latest.strength ||
        (s.latest.strength == best->latest.strength && s.latest.controller_id < best->latest.controller_id)) {
      best = &s;
    }
  }
  return best;
}

const std::string& CommandArbiter::owner(std::int64_t now) const {
  const Slot* s = strongest(now, nullptr, wire::kAnswersNothing);
  return s != nullptr ? s->latest.controller_id : kNobody;
}

bool CommandArbiter::owner_answered(std::uint64_t k, std::int64_t now) const {
  const Slot* s = strongest(now, nullptr, wire::kAnswersNothing);
  return s != nullptr && s->has_answer && s->answer.answers_sequence == k;
}

Decision CommandArbiter::decide(std::uint64_t k, std::int64_t now, bool allow_failover_now) {
  latest_step_ = std::max(latest_step_, k);
  Decision d;
  const Slot* owner = strongest(now, nullptr, wire::kAnswersNothing);
  if (owner == nullptr) {
    ++missing_run_;
    return d;
  }
  if (owner->has_answer && owner->answer.answers_sequence == k) {
    missing_run_ = 0;
    d.pick = Pick::owner;
    d.command = &owner->answer;
    d.arrival_ns = owner->answer_arrival_ns;
    d.source_ns = owner->answer_source_ns;
    return d;
  }
  ++missing_run_;
  // Silent: nothing at all from the owner in the last failover_after_missing periods (a late
  // answer to an earlier step counts as a sign of life).
  const bool silent = config_.failover_after_missing > 0 && missing_run_ >= config_.failover_after_missing &&
                      k >= owner->heard_step + static_cast<std::uint64_t>(config_.failover_after_missing);
  const bool fail_over = allow_failover_now || silent;
  if (!fail_over) return d;
  const Slot* standby = strongest(now, owner, k);
  if (standby == nullptr) return d;
  ++failover_steps_;
  d.pick = Pick::failover;
  d.command = &standby->answer;
  d.arrival_ns = standby->answer_arrival_ns;
  d.source_ns = standby->answer_source_ns;
  return d;
}

std::size_t CommandArbiter::live_controllers(std::int64_t now) const {
  return static_cast<std::size_t>(std::count_if(slots_.begin(), slots_.end(), [&](const Slot& s) { return live(s, now); }));
}

void CommandArbiter::reset_run() {
  missing_run_ = 0;
  failover_steps_ = 0;
  latest_step_ = 0;
  for (Slot& s : slots_) {
    s.has_answer = false;
    s.first_heard_step = 0;
  }
}

}  // namespace hil::plant
