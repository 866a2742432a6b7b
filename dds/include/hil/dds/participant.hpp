#pragma once
// The vendor-neutral publish/subscribe layer. Every process links both backends and picks
// one when it starts (--dds fastdds | cyclonedds); nothing outside dds/src includes a vendor
// header.
//
// Real-time notes: Writer::write, Reader::take and Reader::wait do not log. With Cyclone DDS
// they do not allocate once the first sample of a type has been through them; Fast DDS 2.9
// allocates about ten times per write inside the library, and its generated code decodes
// bounded strings through a temporary (an allocation for names over 15 characters) — measured
// in tests/controller/test_node_no_alloc.cpp. Event and data callbacks run on a middleware
// thread, with Fast DDS holding the reader's lock: keep them short and never take or wait on
// a lock the application holds while it calls take().

#include "hil/dds/qos.hpp"
#include "hil/dds/security.hpp"
#include "hil/dds/topics.hpp"
#include "hil/dds/wire.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace hil::dds {

enum class Vendor { fastdds, cyclonedds };

[[nodiscard]] std::string_view to_string(Vendor vendor);
// Throws std::invalid_argument naming the value and the accepted ones.
[[nodiscard]] Vendor parse_vendor(std::string_view text);

// Default DDS domain of the bench; HIL_DOMAIN_ID overrides it, --domain overrides both.
inline constexpr int kDefaultDomainId = 42;
[[nodiscard]] int default_domain_id();

struct ParticipantOptions {
  ParticipantOptions(int domain = default_domain_id(), std::string participant_name = "hil",
                     std::optional<SecurityFiles> security_files = std::nullopt)
      : domain_id(domain), name(std::move(participant_name)), security(std::move(security_files)) {}
  int domain_id;
  std::string name;
  std::optional<SecurityFiles> security;  // none: an unsecured participant
};

// Where the participant's transport configuration came from (reported at start-up).
enum class ConfigSource {
  loopback_default,  // the bench's own loopback profile (deploy/*-loopback.xml)
  user_environment   // FASTRTPS_DEFAULT_PROFILES_FILE or CYCLONEDDS_URI set by the user
};

enum class EventKind {
  offered_deadline_missed,
  requested_deadline_missed,
  liveliness_lost,       // writer side: this writer failed to assert liveliness in time
  liveliness_changed,    // reader side: a matched writer became alive or not alive
  publication_matched,
  subscription_matched,
  offered_incompatible_qos,
  requested_incompatible_qos,
  sample_lost
};
[[nodiscard]] std::string_view to_string(EventKind kind);

struct Event {
  EventKind kind;
  std::string_view topic;
  std::int32_t total = 0;   // cumulative count of this event (or current count for matched/alive)
  std::int32_t change = 0;  // change since the last event of this kind
};
using EventHandler = std::function<void(const Event&)>;

struct WriterStatus {
  std::uint64_t offered_deadline_missed = 0;
  std::uint64_t liveliness_lost = 0;
  std::uint64_t offered_incompatible_qos = 0;
  std::int32_t matched_readers = 0;
};

struct ReaderStatus {
  std::uint64_t requested_deadline_missed = 0;
  std::uint64_t requested_incompatible_qos = 0;
  std::uint64_t samples_lost = 0;
  std::int32_t matched_writers = 0;
  std::int32_t alive_writers = 0;
};

struct SampleInfo {
  std::int64_t source_timestamp_ns = 0;  // writer's clock (same host: comparable with ours)
  // Which writer sent it: the same value for every sample of one writer on this reader, another
  // for another writer (Fast DDS: its GUID folded to 64 bits; Cyclone DDS: the publication
  // handle). Never 0. What a sample says of its sender (a controller_id) can be forged; this not.
  std::uint64_t writer = 0;
};

template <class T>
class Writer {
 public:
  virtual ~Writer() = default;
  // False if the middleware refused the sample (for example a bound exceeded).
  virtual bool write(const T& sample) = 0;
  // For MANUAL_BY_TOPIC liveliness while there is nothing to write.
  virtual void assert_liveliness() = 0;
  // Blocks until every matched reliable reader has acknowledged what was written, or the
  // timeout passes; true if all did. For a last sample before the process exits.
  virtual bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) = 0;
  [[nodiscard]] virtual WriterStatus status() const = 0;
};

template <class T>
class Reader {
 public:
  virtual ~Reader() = default;
  // Next valid sample, if any. Never blocks.
  virtual bool take(T& out, SampleInfo* info = nullptr) = 0;
  // Blocks until a sample may be available or the timeout passes; true if data arrived.
  virtual bool wait(std::chrono::nanoseconds timeout) = 0;
  [[nodiscard]] virtual ReaderStatus status() const = 0;
};

class Participant {
 public:
  // Throws std::runtime_error naming the vendor and what failed.
  static std::unique_ptr<Participant> create(Vendor vendor, const ParticipantOptions& options = {});
  virtual ~Participant() = default;

  [[nodiscard]] virtual Vendor vendor() const = 0;
  [[nodiscard]] virtual ConfigSource config_source() const = 0;
  [[nodiscard]] virtual int domain_id() const = 0;

  // Defined for every type of wire.hpp; throws std::runtime_error naming the topic on failure.
  // on_data (optional) runs on a middleware thread each time data arrives, before wait() wakes.
  template <class T>
  std::unique_ptr<Writer<T>> create_writer(const Topic<T>& topic, const QosProfile& qos, EventHandler on_event = {});
  template <class T>
  std::unique_ptr<Reader<T>> create_reader(const Topic<T>& topic, const QosProfile& qos, EventHandler on_event = {},
                                           std::function<void()> on_data = {});

 protected:
  Participant() = default;
};

}  // namespace hil::dds
