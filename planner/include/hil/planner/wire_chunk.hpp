#pragma once
// The planner's chunks as they go on the wire (wire::TrajectoryChunk): what hil-planner
// publishes and what the batch runner hands to the controllers and the recorder in-process.

#include "hil/dds/wire.hpp"
#include "hil/planner/trajectory_stream.hpp"

#include <cstdint>
#include <string>

namespace hil::planner {

void to_wire(const TrajectoryChunk& core, std::uint32_t index, const std::string& plan_id, wire::TrajectoryChunk& out);

}  // namespace hil::planner
