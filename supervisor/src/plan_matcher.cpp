#include "hil/supervisor/plan_matcher.hpp"

#include <spdlog/spdlog.h>

namespace hil::supervisor {

void PlanMatcher::add_chunk(const wire::TrajectoryChunk& c) {
  if (step_ == 0) step_ = c.step;
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const std::uint64_t k = c.first_sample + i;
    if (k < base_ + samples_.size()) continue;  // already have it (redelivery)
    if (samples_.empty()) base_ = k;
    samples_.push_back(c.samples[i]);
  }
  if (c.last) last_seen_ = true;
  drain(false);
}

void PlanMatcher::add_truth(const wire::PlantTruth& t) {
  if (records_ > 0 && t.sequence_number > last_sequence_ + 1) lost_ += t.sequence_number - last_sequence_ - 1;
  last_sequence_ = t.sequence_number;
  ++records_;
  if (waiting_.empty() && at(t.sequence_number) != nullptr) {
    match(t);
    return;
  }
  waiting_.push_back(t);
  drain(false);
}

const wire::TrajectorySample* PlanMatcher::at(std::uint64_t k) const {
  if (samples_.empty()) return nullptr;
  if (k < base_) return &samples_.front();
  if (k - base_ < samples_.size()) return &samples_[k - base_];
  if (last_seen_) return &samples_.back();
  return nullptr;
}

void PlanMatcher::match(const wire::PlantTruth& t) {
  sink_(t, at(t.sequence_number));
  // Records come in order: nothing before this one is needed again.
  while (samples_.size() > 1 && base_ < t.sequence_number) {
    samples_.pop_front();
    ++base_;
  }
}

void PlanMatcher::drain(bool everything) {
  while (!waiting_.empty()) {
    const wire::PlantTruth& t = waiting_.front();
    // So far behind the plant that the plan is lost for that step (a dead planner), not late.
    const bool given_up = waiting_.back().sim_time - t.sim_time > kWaitS;
    if (!everything && !given_up && at(t.sequence_number) == nullptr) return;
    if (given_up && !gave_up_) {
      gave_up_ = true;
      spdlog::warn("t={:.3f} s: no trajectory sample {} after {} s of the plant's records: measured without it",
                   t.sim_time, t.sequence_number, kWaitS);
    }
    match(t);
    waiting_.pop_front();
  }
}

}  // namespace hil::supervisor
