#pragma once
// Topic names of the system, and the message type each carries. The only place they are spelled.

#include "hil/dds/wire.hpp"

#include <string_view>

namespace hil::dds {

template <class T>
struct Topic {
  std::string_view name;
};

namespace topics {
inline constexpr Topic<wire::JointState> joint_state{"hil/joint_state"};
inline constexpr Topic<wire::PlantTruth> plant_truth{"hil/plant_truth"};
inline constexpr Topic<wire::TorqueCommand> torque_command{"hil/torque_command"};
inline constexpr Topic<wire::TrajectoryChunk> trajectory{"hil/trajectory"};
inline constexpr Topic<wire::ContactWrench> contact_wrench{"hil/contact_wrench"};
inline constexpr Topic<wire::RunControl> run_control{"hil/run_control"};
inline constexpr Topic<wire::NodeStatus> node_status{"hil/node_status"};
}  // namespace topics

}  // namespace hil::dds
