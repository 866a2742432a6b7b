#pragma once
// What each vendor backend provides to participant.cpp. Private to dds/.

#include "hil/dds/participant.hpp"

#define HIL_FOR_EACH_WIRE_TYPE(X) \
  X(::hil::wire::JointState)      \
  X(::hil::wire::PlantTruth)      \
  X(::hil::wire::TorqueCommand)   \
  X(::hil::wire::TrajectoryChunk) \
  X(::hil::wire::ContactWrench)   \
  X(::hil::wire::RunControl)      \
  X(::hil::wire::NodeStatus)

#define HIL_DECLARE_BACKEND(ns)                                                                                \
  namespace hil::dds::ns {                                                                                     \
  std::unique_ptr<Participant> create_participant(const ParticipantOptions& options);                         \
  template <class T>                                                                                           \
  std::unique_ptr<Writer<T>> create_writer(Participant& participant, const Topic<T>& topic,                  \
                                           const QosProfile& qos, EventHandler on_event);                    \
  template <class T>                                                                                           \
  std::unique_ptr<Reader<T>> create_reader(Participant& participant, const Topic<T>& topic,                  \
                                           const QosProfile& qos, EventHandler on_event,                     \
                                           std::function<void()> on_data);                                   \
  }

HIL_DECLARE_BACKEND(fastdds)
HIL_DECLARE_BACKEND(cyclonedds)
#undef HIL_DECLARE_BACKEND
