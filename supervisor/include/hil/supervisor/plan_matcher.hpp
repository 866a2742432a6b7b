#pragma once
// The plant's records matched with their desired samples, in order, transport-free: the run's
// record (run_recorder.hpp) and the live view (live_view.hpp) both measure with it, so the view's
// figures are the summary's. A record can come before the chunk that holds its sample (the
// planner's writer and the plant's are separate, and a loaded machine delivers them in either
// order): it waits for it, so what is measured never depends on that order; after kWaitS of
// later records its sample is given up on (a dead planner) and it goes on without it.

#include "hil/dds/wire.hpp"

#include <cstdint>
#include <deque>
#include <functional>

namespace hil::supervisor {

class PlanMatcher {
 public:
  // Called once per record, in sequence order: with its desired sample, or nullptr when it never
  // came (given up on, or the run ended first).
  using Sink = std::function<void(const wire::PlantTruth& truth, const wire::TrajectorySample* desired)>;
  static constexpr double kWaitS = 5.0;

  explicit PlanMatcher(Sink sink) : sink_(std::move(sink)) {}

  void add_chunk(const wire::TrajectoryChunk& chunk);
  void add_truth(const wire::PlantTruth& truth);
  // The run is over: every record still waiting goes to the sink as it is.
  void finish() { drain(true); }

  [[nodiscard]] double step() const { return step_; }
  // Records missing from the sequence as it arrived (gaps), and those waiting now.
  [[nodiscard]] std::uint64_t lost() const { return lost_; }
  [[nodiscard]] std::size_t waiting() const { return waiting_.size(); }

 private:
  // Sample k, the first one before the plan's start, the last one after its end, nullptr for a
  // sample not yet come.
  [[nodiscard]] const wire::TrajectorySample* at(std::uint64_t k) const;
  void match(const wire::PlantTruth& t);
  void drain(bool everything);

  Sink sink_;
  std::deque<wire::TrajectorySample> samples_;  // only as far back as a record may still need
  std::uint64_t base_ = 0;                      // global index of samples_.front()
  double step_ = 0;
  bool last_seen_ = false;
  std::deque<wire::PlantTruth> waiting_;
  bool gave_up_ = false;
  std::uint64_t records_ = 0, last_sequence_ = 0, lost_ = 0;
};

}  // namespace hil::supervisor
