#include "hil/planner/wire_chunk.hpp"

#include <algorithm>

namespace hil::planner {

void to_wire(const TrajectoryChunk& core, std::uint32_t index, const std::string& plan_id, wire::TrajectoryChunk& out) {
  out.index = index;
  out.start_time = core.start_time;
  out.step = core.step;
  out.first_sample = core.first_index;
  out.last = core.last;
  out.plan_id = plan_id;
  out.samples.resize(core.samples.size());
  for (std::size_t i = 0; i < core.samples.size(); ++i) {
    const TrajectorySample& s = core.samples[i];
    wire::TrajectorySample& w = out.samples[i];
    w.q = s.q;
    w.qd = s.qd;
    w.qdd = s.qdd;
    w.pose = s.x;
    w.pose_velocity = s.xd;
    w.pose_acceleration = s.xdd;
    w.gcode_line = static_cast<std::uint32_t>(std::max(s.line, 0));
  }
}

}  // namespace hil::planner
