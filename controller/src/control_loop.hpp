#pragma once
// The controller's per-sample function without transport: the law applied to one joint state
// (ControlLoop), the trajectory as far as it has arrived (ReferenceBuffer) and the scheduled
// hand-overs (SwapSchedule). ControllerNode (controller_node.hpp) serves them over DDS; the batch
// runner (supervisor/src/batch_run.cpp) drives the same objects in one process.

#include "hil/controller/law.hpp"
#include "hil/dds/wire.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hil::controller {

// A hand-over at a simulated time, known in advance to every controller of the run.
struct ScheduledSwap {
  double at_s = 0.0;
  std::string to;    // node name of the controller that takes over
  int strength = 0;  // the strength it raises itself to (above every other)
};

// "T:NAME:STRENGTH" (T > 0 s, STRENGTH in 0..2^31-1); throws std::invalid_argument naming the part.
ScheduledSwap parse_scheduled_swap(const std::string& text);

class ControlLoop;

// Scheduled swaps (--swap-at, the same list given to every controller of a run): at the first
// joint state with sim_time >= T, only controller NAME answers; every other one withholds that
// one answer (it still computes it, so its filters and standby state advance), and NAME raises
// its strength to STRENGTH before answering. The plant then has exactly one answer to that step.
class SwapSchedule {
 public:
  SwapSchedule(std::vector<ScheduledSwap> swaps, std::string name, double period_s);
  // A swap learnt during the run (a timed hil swap), in time order among those still to come.
  // Allocates: not on the stepping path.
  void add(const ScheduledSwap& swap);
  // Real-time safe. Before answering the joint state at `sim_time`: raises the loop's strength
  // when this controller takes over now; true when this answer is to be withheld.
  bool before_answer(double sim_time, ControlLoop& loop) noexcept;

 private:
  std::vector<ScheduledSwap> swaps_;  // in time order
  std::string name_;
  double half_step_;
  std::size_t next_ = 0;
};

// One wire trajectory sample as the laws' Reference. Real-time safe.
void to_reference(const wire::TrajectorySample& sample, Reference& out) noexcept;

// The trajectory as far as it has arrived, from the current step on.
class ReferenceBuffer {
 public:
  // Allocates the ring (capacity rounded up to a power of two) for `actuators` and `pose` sizes.
  ReferenceBuffer(std::size_t capacity, int actuators, int pose);

  // Real-time safe. Stores the chunk's samples with index >= the current step; returns how many.
  // Samples beyond the ring's reach (current step + capacity) are counted as overflowed, once the
  // first step was answered (advance_to). Before, the current step is unknown: a controller that
  // joins a run late is handed the trajectory's history from anywhere in the plan, and the ring
  // keeps its newest samples (the plant's step is at most a planner horizon behind them).
  std::size_t insert(const wire::TrajectoryChunk& chunk) noexcept;
  // Real-time safe. Sample k, or the plan's last sample once k is past the end; nullptr if
  // sample k has not arrived (or was dropped).
  [[nodiscard]] const Reference* find(std::uint64_t k) const noexcept;
  // Real-time safe. Drops every sample before k; k is the current step from now on.
  void advance_to(std::uint64_t k) noexcept;

  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size(); }
  [[nodiscard]] bool any_received() const noexcept { return received_ > 0; }
  [[nodiscard]] std::uint64_t received() const noexcept { return received_; }
  [[nodiscard]] std::uint64_t dropped_old() const noexcept { return dropped_old_; }
  [[nodiscard]] std::uint64_t overflowed() const noexcept { return overflowed_; }
  [[nodiscard]] bool plan_complete() const noexcept { return end_ != kNone; }
  [[nodiscard]] std::uint64_t plan_end() const noexcept { return end_; }  // samples in the plan
  [[nodiscard]] std::uint64_t current() const noexcept { return floor_; }
  // Number of samples held, from the current step on.
  [[nodiscard]] std::size_t held() const noexcept;

 private:
  static constexpr std::uint64_t kNone = ~std::uint64_t{0};
  void drop_before(std::uint64_t k) noexcept;
  bool anchored_ = false;            // a step was answered: floor_ is the plant's step
  std::vector<Reference> slots_;
  std::vector<std::uint64_t> tags_;  // global index stored in each slot, kNone if empty
  std::uint64_t mask_ = 0;
  std::uint64_t floor_ = 0;          // current step: nothing older is kept
  std::uint64_t end_ = kNone;        // one past the plan's last sample, once known
  Reference final_;                  // the plan's last sample, held after the end
  std::uint64_t received_ = 0, dropped_old_ = 0, overflowed_ = 0;
};

// The law applied to one joint state: THE per-sample function of the process, transport-free.
class ControlLoop {
 public:
  ControlLoop(const ControlLaw& law, const std::string& controller_id, std::uint32_t strength);

  // Real-time safe. Fills command() answering `joint_state` against `reference`; false (and no
  // command, the law untouched) if the joint state does not fit the robot or is not finite. Standby (track) when applied_owner names
  // another controller, owner (step) otherwise.
  bool answer(const wire::JointState& joint_state, const Reference& reference) noexcept;

  [[nodiscard]] const wire::TorqueCommand& command() const noexcept { return command_; }
  [[nodiscard]] bool standby() const noexcept { return standby_; }
  [[nodiscard]] bool last_saturated() const noexcept { return saturated_; }
  void set_strength(std::uint32_t strength) noexcept { command_.strength = strength; }
  [[nodiscard]] const ControlLaw& law() const noexcept { return law_; }

 private:
  const ControlLaw& law_;
  std::unique_ptr<LawState> state_;
  wire::TorqueCommand command_;
  Measurement measurement_;
  Diagnostics diagnostics_;
  bool standby_ = false;
  bool saturated_ = false;
};

}  // namespace hil::controller
