#include "hil/dds/participant.hpp"

#include "backends.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace hil::dds {

std::string_view to_string(Vendor vendor) {
  switch (vendor) {
    case Vendor::fastdds: return "fastdds";
    case Vendor::cyclonedds: return "cyclonedds";
  }
  return "?";
}

Vendor parse_vendor(std::string_view text) {
  if (text == "fastdds" || text == "fast") return Vendor::fastdds;
  if (text == "cyclonedds" || text == "cyclone") return Vendor::cyclonedds;
  throw std::invalid_argument("unknown DDS vendor '" + std::string(text) + "': expected 'fastdds' or 'cyclonedds'");
}

int default_domain_id() {
  const char* env = std::getenv("HIL_DOMAIN_ID");
  if (env == nullptr || *env == '\0') return kDefaultDomainId;
  char* end = nullptr;
  const long id = std::strtol(env, &end, 10);
  // DDS domain ids on UDP are 0..232 (the RTPS port mapping overflows above that).
  if (end == env || *end != '\0' || id < 0 || id > 232) {
    throw std::invalid_argument(std::string("HIL_DOMAIN_ID='") + env + "': expected an integer in 0..232");
  }
  return static_cast<int>(id);
}

std::string_view to_string(EventKind kind) {
  switch (kind) {
    case EventKind::offered_deadline_missed: return "offered_deadline_missed";
    case EventKind::requested_deadline_missed: return "requested_deadline_missed";
    case EventKind::liveliness_lost: return "liveliness_lost";
    case EventKind::liveliness_changed: return "liveliness_changed";
    case EventKind::publication_matched: return "publication_matched";
    case EventKind::subscription_matched: return "subscription_matched";
    case EventKind::offered_incompatible_qos: return "offered_incompatible_qos";
    case EventKind::requested_incompatible_qos: return "requested_incompatible_qos";
    case EventKind::sample_lost: return "sample_lost";
  }
  return "?";
}

std::unique_ptr<Participant> Participant::create(Vendor vendor, const ParticipantOptions& options) {
  if (options.security && options.domain_id > kLastSecuredDomain) {
    throw std::invalid_argument("domain " + std::to_string(options.domain_id) + ": a secured participant needs a domain "
                                "of 0.." + std::to_string(kLastSecuredDomain) +
                                " (Cyclone DDS's access control refuses the documents naming higher ones)");
  }
  switch (vendor) {
    case Vendor::fastdds: return fastdds::create_participant(options);
    case Vendor::cyclonedds: return cyclonedds::create_participant(options);
  }
  throw std::invalid_argument("unknown DDS vendor");
}

template <class T>
std::unique_ptr<Writer<T>> Participant::create_writer(const Topic<T>& topic, const QosProfile& qos,
                                                      EventHandler on_event) {
  if (vendor() == Vendor::fastdds) return fastdds::create_writer<T>(*this, topic, qos, std::move(on_event));
  return cyclonedds::create_writer<T>(*this, topic, qos, std::move(on_event));
}

template <class T>
std::unique_ptr<Reader<T>> Participant::create_reader(const Topic<T>& topic, const QosProfile& qos,
                                                      EventHandler on_event, std::function<void()> on_data) {
  if (vendor() == Vendor::fastdds) {
    return fastdds::create_reader<T>(*this, topic, qos, std::move(on_event), std::move(on_data));
  }
  return cyclonedds::create_reader<T>(*this, topic, qos, std::move(on_event), std::move(on_data));
}

#define HIL_INSTANTIATE(T)                                                                                   \
  template std::unique_ptr<Writer<T>> Participant::create_writer<T>(const Topic<T>&, const QosProfile&,    \
                                                                    EventHandler);                         \
  template std::unique_ptr<Reader<T>> Participant::create_reader<T>(const Topic<T>&, const QosProfile&,    \
                                                                    EventHandler, std::function<void()>);
HIL_FOR_EACH_WIRE_TYPE(HIL_INSTANTIATE)
#undef HIL_INSTANTIATE

}  // namespace hil::dds
