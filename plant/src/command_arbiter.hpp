#pragma once
// Which controller's answer the plant applies at each step: ownership decided by the plant, not
// by the middleware. Transport-free (samples in, a decision out), so it is tested alone.
//
// Every controller publishes on the same SHARED topic (profiles::torque_command), so the plant
// sees the hot standby's answers while the owner lives. The rules:
//   - A controller is live while it was heard from (an answer or an idle command) within the
//     lease. The owner is the strongest live controller by the strength its samples carry; equal
//     strengths go to the lexicographically smaller name. A controller heard from for more than
//     failover_after_missing steps of the run (at least 1) without answering one is deaf and may
//     not own the plant: a stronger one that is only present (its joint-state reader unmatched,
//     say) would make every lockstep step wait out the step timeout for an answer that never
//     comes. The grace lets the owner's first answer come after a standby's at the start. So the owner changes only when a
//     strength changes (a swap), a controller goes quiet for a lease (retired, killed, stopped)
//     or a stronger one appears, never because an answer was late.
//   - The owner's answer to the step is applied when it is there.
//   - A missing answer of the owner is held and counted. Once the owner has been silent (not one
//     sample, not even a late answer) for failover_after_missing periods, the strongest other
//     live controller's answer to the same step is applied instead (a failover step): with the
//     default 2 the standby is applied one period after the first missing answer of a dead or
//     stopped owner, where exclusive ownership waited for the lease (50 ms, 125 periods of
//     SPIDER4). An owner whose answers still come, only late, is held, not replaced: measured
//     with PID FF owning and PID standing by on a VM where 36-83 % of the answers came late,
//     standing in for a late owner ended in 2 safe stops in 3 runs, holding in none of 3 (the
//     two laws' commands alternating). The owner takes the plant back with its next answer.

#include "hil/dds/wire.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace hil::plant {

struct ArbiterConfig {
  std::int64_t lease_ns = 50'000'000;  // silent this long: not live
  int failover_after_missing = 2;      // 0: never fail over (hold until the lease)
  int actuators = 0;                   // an answer's forces must have this many (0: not checked)
};

enum class Pick { owner, failover, none };

// What became of an offered sample. Only `accepted` and `stale` reach the slots: a refused sample
// neither makes its sender live nor can it become the owner's answer, so a stranger on the topic
// (no security) can neither hold the plant nor stall a lockstep step with it.
enum class Intake {
  accepted,
  stale,      // the owner's answer to a step before the plant's current one
  malformed,  // no controller_id, or from a sender not live yet an answer whose forces are not
              // `actuators` finite values (a live controller's bad answer is its answer, rejected
              // when applied)
  future,     // an answer to a step the plant has not published
  duplicate,  // the same writer's second answer to the same step
  forged,     // another writer already speaks as this controller_id, and is live
};
[[nodiscard]] const char* intake_name(Intake i) noexcept;

struct Decision {
  Pick pick = Pick::none;
  const wire::TorqueCommand* command = nullptr;  // valid until the next offer()
  std::int64_t arrival_ns = 0;                   // when the applied answer was taken
  std::int64_t source_ns = 0;                    // its writer's timestamp
};

class CommandArbiter {
 public:
  // Distinct controllers remembered; a newcomer beyond this replaces the longest-silent one.
  static constexpr std::size_t kMaxControllers = 16;

  explicit CommandArbiter(ArbiterConfig config);

  // Every sample taken from the wire, answers and idle commands alike; `step` is the plant's
  // newest published step. `writer` is the middleware's identity of the sample's writer
  // (dds::SampleInfo::writer; 0: unknown, no forgery check): a controller_id belongs to the first
  // writer heard using it until that writer goes quiet for a lease (a restarted controller).
  Intake offer(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::int64_t source_ns, std::uint64_t step,
               std::uint64_t writer = 0);

  // The owner at `now` (empty when nobody is live).
  [[nodiscard]] const std::string& owner(std::int64_t now) const;
  // True when the owner has answered step k.
  [[nodiscard]] bool owner_answered(std::uint64_t k, std::int64_t now) const;
  // The decision for step k, taken once per step: it counts the owner's consecutive missing
  // answers. In lockstep, `allow_failover_now` lets the step timeout fail over at once.
  Decision decide(std::uint64_t k, std::int64_t now, bool allow_failover_now = false);

  [[nodiscard]] std::size_t live_controllers(std::int64_t now) const;
  [[nodiscard]] std::uint64_t failover_steps() const noexcept { return failover_steps_; }
  [[nodiscard]] int consecutive_missing() const noexcept { return missing_run_; }
  void reset_run();

 private:
  struct Slot {
    wire::TorqueCommand latest;  // the newest sample (its strength decides ownership)
    wire::TorqueCommand answer;  // the newest answer to a step
    bool has_answer = false;
    std::int64_t heard_ns = 0;
    std::uint64_t heard_step = 0;  // the plant's step when it was last heard from
    std::int64_t answer_arrival_ns = 0;
    std::int64_t answer_source_ns = 0;
    std::uint64_t first_heard_step = 0;  // the plant's step when it was first heard from this run
    std::uint64_t writer = 0;            // whose controller_id this is (0: unknown)
  };
  [[nodiscard]] bool forces_fit(const wire::TorqueCommand& c) const noexcept;
  [[nodiscard]] Intake check(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::uint64_t step,
                             std::uint64_t writer) const noexcept;
  [[nodiscard]] bool live(const Slot& s, std::int64_t now) const noexcept {
    return now - s.heard_ns <= config_.lease_ns;
  }
  [[nodiscard]] const Slot* strongest(std::int64_t now, const Slot* except, std::uint64_t answering) const;
  Slot& slot_for(const std::string& id, std::uint64_t step);
  [[nodiscard]] bool deaf(const Slot& s) const noexcept;

  ArbiterConfig config_;
  std::vector<Slot> slots_;
  int missing_run_ = 0;
  std::uint64_t latest_step_ = 0;  // the newest step offered or decided
  std::uint64_t failover_steps_ = 0;
  static inline const std::string kNobody;
};

}  // namespace hil::plant
