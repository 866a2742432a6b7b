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
};

enum class Pick { owner, failover, none };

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

  // Every sample taken from the wire, answers and idle commands alike. Returns false for an
  // answer of the current owner to a step before `step` (a stale answer, for the plant to count).
  bool offer(const wire::TorqueCommand& command, std::int64_t arrival_ns, std::int64_t source_ns, std::uint64_t step);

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
  };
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
