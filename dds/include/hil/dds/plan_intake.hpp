#pragma once
// Which trajectory chunks a reader of the plan takes: the controllers' and the supervisor's one
// rule. The plan is one writer's (the planner's), in order and without holes. Without DDS Security
// any participant may write on the topic; a chunk that another writer sends, or that leaves a hole
// or goes back in time, would otherwise replace samples a controller tracks. Refused chunks are
// counted by reason and never reach the plan. Transport-free: the writer is the middleware's
// identity (dds::SampleInfo::writer), 0 where there is none (one process).

#include "hil/dds/wire.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace hil::dds {

class PlanIntake {
 public:
  enum class Verdict { accepted, foreign_writer, other_plan, hole, backwards, count };

  PlanIntake() { plan_id_.reserve(wire::kPlanIdLength); }  // no allocation at the first chunk

  [[nodiscard]] static constexpr const char* name(Verdict v) noexcept {
    switch (v) {
      case Verdict::accepted: return "accepted";
      case Verdict::foreign_writer: return "from a writer other than the plan's";
      case Verdict::other_plan: return "of another plan_id";
      case Verdict::hole: return "leaving a hole after the last sample";
      case Verdict::backwards: return "going back over samples already taken";
      case Verdict::count: break;
    }
    return "?";
  }

  // The first chunk binds the plan's writer and plan_id; each later one must be theirs and
  // start at the sample after the last one taken.
  Verdict check(const wire::TrajectoryChunk& c, std::uint64_t writer) noexcept {
    const Verdict v = judge(c, writer);
    ++counts_[static_cast<std::size_t>(v)];
    if (v == Verdict::accepted) {
      if (!bound_) {
        bound_ = true;
        writer_ = writer;
        plan_id_ = c.plan_id;
      }
      next_ = c.first_sample + c.samples.size();
    }
    return v;
  }

  [[nodiscard]] std::uint64_t refused() const noexcept {
    std::uint64_t n = 0;
    for (std::size_t i = 1; i < counts_.size(); ++i) n += counts_[i];
    return n;
  }
  [[nodiscard]] std::uint64_t count(Verdict v) const noexcept { return counts_[static_cast<std::size_t>(v)]; }

 private:
  [[nodiscard]] Verdict judge(const wire::TrajectoryChunk& c, std::uint64_t writer) const noexcept {
    if (!bound_) return Verdict::accepted;
    if (writer != 0 && writer_ != 0 && writer != writer_) return Verdict::foreign_writer;
    if (c.plan_id != plan_id_) return Verdict::other_plan;
    if (c.first_sample > next_) return Verdict::hole;
    if (c.first_sample < next_) return Verdict::backwards;
    return Verdict::accepted;
  }

  bool bound_ = false;
  std::uint64_t writer_ = 0;
  std::string plan_id_;
  std::uint64_t next_ = 0;
  std::array<std::uint64_t, static_cast<std::size_t>(Verdict::count)> counts_{};
};

}  // namespace hil::dds
