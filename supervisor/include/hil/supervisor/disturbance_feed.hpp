#pragma once
// The contact wrenches of a run, transport-free: the scenario's scripted events (step, ramp,
// impulse, sine) and the milling force model fed with the plan as it arrives, as the plant's
// contact-wrench messages (segments and the horizon up to which the schedule is complete).
// hil-supervisor publishes what it emits; the batch runner hands it to the plant loop.

#include "hil/dds/wire.hpp"
#include "hil/supervisor/milling.hpp"
#include "hil/supervisor/scenario.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hil::supervisor {

class DisturbanceFeed {
 public:
  using Sink = std::function<void(const wire::ContactWrench&)>;
  // Reads the program (spindle speeds and directions by line) when milling is on; throws naming
  // the scenario key at fault.
  DisturbanceFeed(const Scenario& scenario, Sink sink);

  // Step, ramp, impulse and sine events of the scenario, as piecewise-constant segments; with no
  // milling, the horizon at infinity (nothing more will come: the plant need not wait).
  void emit_scripted();
  // Milling segments for the chunk's samples not fed before, then the new horizon.
  void add_chunk(const wire::TrajectoryChunk& chunk);

  [[nodiscard]] bool milling() const { return milling_.has_value(); }
  [[nodiscard]] std::size_t milling_segments() const { return milling_segments_; }

 private:
  void emit(double start, double duration, const Eigen::Matrix<double, 6, 1>& w, const std::string& source);
  void emit_horizon(double until);
  // The planner's pose is the robot's operational pose; milling needs the tool tip in the program
  // frame, which the planner placed at the workspace centre: the tool position relative to the
  // first sample's is what the stock box is written in (program coordinates).
  Eigen::Vector3d tool_position(const wire::TrajectorySample& s);

  const Scenario scenario_;
  Sink sink_;
  std::uint64_t wrench_id_ = 0;
  std::optional<MillingModel> milling_;
  std::optional<MillingSchedule> milling_schedule_;
  std::vector<PathSample> path_;
  std::vector<WrenchSegment> segments_;
  std::size_t milling_segments_ = 0;
  std::uint64_t milling_next_sample_ = 0;
  bool milling_finished_ = false;
  std::map<int, std::pair<double, SpindleDirection>> spindle_by_line_;
  std::optional<Eigen::Vector3d> program_origin_;
};

}  // namespace hil::supervisor
