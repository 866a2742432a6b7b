// Fast DDS 2.9 backend.

#include "backends.hpp"
#include "backend_common.hpp"
#include "fastdds_convert.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>

namespace hil::dds::fastdds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

Duration_t to_fast(Duration d) {
  const auto ns = detail::to_ns(d);
  return Duration_t(static_cast<int32_t>(ns / 1'000'000'000), static_cast<uint32_t>(ns % 1'000'000'000));
}

// Fast DDS picks up a user's XML through this variable, or a DEFAULT_FASTRTPS_PROFILES.xml in
// the working directory; either way the user's default participant profile wins. Empty: none.
std::string user_configuration_file() {
  const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (env != nullptr && *env != '\0') return env;
  if (std::filesystem::exists("DEFAULT_FASTRTPS_PROFILES.xml")) return "DEFAULT_FASTRTPS_PROFILES.xml";
  return {};
}

// Fast DDS 2.9 only logs a file it cannot parse, or one without a default participant profile,
// and carries on with its built-in defaults (every interface, multicast): a process meant to stay
// on a deployment's transport would then quietly use another. Both are errors here.
fdds::DomainParticipantQos user_participant_qos(fdds::DomainParticipantFactory& factory, const std::string& file) {
  static std::once_flag loaded;
  std::call_once(loaded, [&] { factory.load_profiles(); });  // also sets the default participant QoS
  fdds::DomainParticipantQos qos = factory.get_default_participant_qos();
  if (qos == fdds::DomainParticipantQos()) {
    throw std::runtime_error("fastdds: " + file + " gave no default participant profile: either it does not parse "
                             "(the parser's messages are above) or no <participant> in it has "
                             "is_default_profile=\"true\"; without one Fast DDS would use its built-in transports "
                             "(see deploy/README.md)");
  }
  return qos;
}

// The builtin plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC) take their files as properties.
void add_security(const SecurityFiles& files, fdds::DomainParticipantQos& qos) {
  auto& properties = qos.properties().properties();
  // Fast DDS takes only file:// URIs (Cyclone DDS, file: and a path).
  const auto file = [](const std::filesystem::path& p) { return "file://" + p.string(); };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  properties.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  properties.emplace_back(auth + "identity_ca", file(files.identity_ca));
  properties.emplace_back(auth + "identity_certificate", file(files.identity_certificate));
  properties.emplace_back(auth + "private_key", file(files.private_key));
  properties.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  properties.emplace_back(access + "permissions_ca", file(files.permissions_ca));
  properties.emplace_back(access + "governance", file(files.governance));
  properties.emplace_back(access + "permissions", file(files.permissions));
  properties.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

template <class EntityQos>
void apply_common(const QosProfile& p, EntityQos& q) {
  q.reliability().kind = p.reliability == Reliability::reliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = to_fast(p.max_blocking);
  q.durability().kind = p.durability == Durability::transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                    : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = p.history == History::keep_all ? fdds::KEEP_ALL_HISTORY_QOS : fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  if (p.history == History::keep_all) {
    q.resource_limits().max_samples = p.keep_all_samples;
    q.resource_limits().max_samples_per_instance = p.keep_all_samples;
  }
  if (p.deadline) q.deadline().period = to_fast(*p.deadline);
  q.ownership().kind = p.ownership == Ownership::exclusive ? fdds::EXCLUSIVE_OWNERSHIP_QOS : fdds::SHARED_OWNERSHIP_QOS;
  if (p.liveliness == Liveliness::manual_by_topic) {
    q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  }
  if (p.lease) {
    q.liveliness().lease_duration = to_fast(*p.lease);
    // Fast DDS refuses a writer whose announcement period is not shorter than its lease.
    q.liveliness().announcement_period = to_fast(*p.lease / 2);
  }
  // Data sharing uses /dev/shm segments that outlive a killed process and was not faster on
  // two cores; the loopback profile is UDP only (shared/notes/dds-on-debian12.md).
  q.data_sharing().off();
}

// Fast DDS 2.9 drops each sample of a volatile reliable writer from its history once every
// reader has acknowledged it, but now and then one early sample (sequence number 3 to 5 here,
// from the start, while readers are still being matched) is never dropped. From then on every
// periodic heartbeat carries a GAP from that sample to the newest, and a reader processes a GAP
// one sequence number at a time (StatefulReader::processGapMsg). On the 2.5 kHz command writer
// the GAP grows by 2,500 a simulated second: measured (RTPS captured on loopback), a controller's
// GAP of 3..24,768 sent about 19 times a second to the plant and the supervisor, whose receive
// threads then took a core each, so the loop stalled, which brought more heartbeats: the lockstep
// run crawled to 0.02 x real time until the plant braked ("plant fell silent"), in about one
// run in ten, more on a loaded machine. A transient-local writer keeps its samples (KEEP_LAST
// drops only the oldest), so its history has no hole to announce. Readers stay volatile: a sample
// written before the writer matched a reader is not sent to it (a GAP says so). But a sample
// written after the writer matched a reader that had not yet matched the writer was seen lost
// (the stranger test's burst, 3 runs of 13 under load): hence only where that is harmless
// (QosProfile::keep_acknowledged). The full history would piggyback a heartbeat on every sample,
// and every reader answer it; the periodic heartbeat (50 ms) repairs losses as before.
void keep_history_contiguous(fdds::DataWriterQos& q) {
  if (q.durability().kind == fdds::VOLATILE_DURABILITY_QOS) q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.reliable_writer_qos().disable_heartbeat_piggyback = true;
}

class Context {
 public:
  Context(const ParticipantOptions& options) : domain_id_(options.domain_id), secured_(options.security) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos pqos;
    if (const std::string file = user_configuration_file(); !file.empty()) {
      pqos = user_participant_qos(*factory, file);
      source_ = ConfigSource::user_environment;
    } else {
      static std::once_flag loaded;
      std::call_once(loaded, [factory] {
        const std::string& xml = detail::fastdds_loopback_profile_xml();
        factory->load_XML_profiles_string(xml.c_str(), xml.size());
      });
      if (factory->get_participant_qos_from_profile(detail::kFastddsLoopbackProfileName, pqos) !=
          eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error("fastdds: the loopback profile 'hil_loopback' (deploy/fastdds-loopback.xml) "
                                 "did not load");
      }
      source_ = ConfigSource::loopback_default;
    }
    pqos.name(options.name);
    if (options.security) add_security(*options.security, pqos);
    participant_ = factory->create_participant(options.domain_id, pqos);
    if (participant_ == nullptr) {
      throw std::runtime_error("fastdds: could not create a participant on domain " +
                               std::to_string(options.domain_id) +
                               (options.security ? " with security (the plugins' messages are above: a certificate, "
                                                   "key, governance or permissions file they refused)"
                                                 : ""));
    }
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) {
      throw std::runtime_error("fastdds: could not create publisher/subscriber");
    }
  }
  ~Context() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  template <class T>
  fdds::Topic* topic(std::string_view name) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string key(name);
    if (auto it = topics_.find(key); it != topics_.end()) return it->second;
    fdds::TypeSupport type(new typename Types<T>::PubSub());
    // No TypeObject: with it, Cyclone DDS -> Fast DDS stops working.
    type->auto_fill_type_information(false);
    type->auto_fill_type_object(false);
    if (participant_->find_type(type.get_type_name()).empty()) type.register_type(participant_);
    fdds::Topic* t = participant_->create_topic(key, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) {
      throw std::runtime_error("fastdds: could not create topic '" + key + "'" + detail::permission_hint(secured_));
    }
    topics_.emplace(key, t);
    return t;
  }

  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  ConfigSource source() const { return source_; }
  int domain_id() const { return domain_id_; }
  bool secured() const { return secured_; }

 private:
  int domain_id_;
  bool secured_ = false;
  ConfigSource source_ = ConfigSource::loopback_default;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, fdds::Topic*> topics_;
};

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(const ParticipantOptions& options) : context_(std::make_shared<Context>(options)) {}
  Vendor vendor() const override { return Vendor::fastdds; }
  ConfigSource config_source() const override { return context_->source(); }
  int domain_id() const override { return context_->domain_id(); }
  const std::shared_ptr<Context>& context() const { return context_; }

 private:
  std::shared_ptr<Context> context_;
};

template <class T>
class FastWriter final : public Writer<T>, private fdds::DataWriterListener {
 public:
  FastWriter(std::shared_ptr<Context> context, const Topic<T>& topic, const QosProfile& qos, EventHandler on_event)
      : context_(std::move(context)), topic_name_(topic.name), on_event_(std::move(on_event)) {
    fdds::DataWriterQos wq = context_->publisher()->get_default_datawriter_qos();
    apply_common(qos, wq);
    if (qos.ownership == Ownership::exclusive) wq.ownership_strength().value = static_cast<uint32_t>(qos.strength);
    // A sample lost on the wire is repaired at the writer's next heartbeat: Fast DDS's default
    // period is 3 s, which stalled a lockstep run for the 2 s step timeout once. Cyclone uses 100 ms.
    if (qos.reliability == Reliability::reliable) {
      wq.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, 50'000'000);
      if (qos.keep_acknowledged) keep_history_contiguous(wq);
      keeps_acknowledged_ = qos.keep_acknowledged;
    }
    writer_ = context_->publisher()->create_datawriter(context_->template topic<T>(topic.name), wq, this,
                                                       fdds::StatusMask::all());
    if (writer_ == nullptr) throw std::runtime_error("fastdds: could not create a writer on '" + topic_name_ + "'" + detail::permission_hint(context_->secured()));
  }
  ~FastWriter() override {
    writer_->set_listener(nullptr);
    // Fast DDS 2.9 can loop forever when a transient-local writer is deleted while its event
    // thread sends a heartbeat (the GAP builder walks a history being freed; fixed in later
    // releases, eProsima/Fast-DDS#4076; Debian's 2.9.1 predates it). A retired joiner hung after
    // its DONE in a fresh-clone CI run, most likely so (no stack was taken). A writer whose
    // samples are all acknowledged sends no periodic heartbeat, so wait for that first (bounded:
    // a reader that never answers leaves the old risk).
    if (keeps_acknowledged_) writer_->wait_for_acknowledgments(to_fast(std::chrono::milliseconds(500)));
    context_->publisher()->delete_datawriter(writer_);
  }

  bool write(const T& sample) override {
    if (!to_vendor(sample, sample_)) return false;
    return writer_->write(&sample_);
  }
  void assert_liveliness() override { writer_->assert_liveliness(); }
  bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) override {
    return writer_->wait_for_acknowledgments(to_fast(timeout)) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  WriterStatus status() const override { return counters_.snapshot(); }

 private:
  void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& s) override {
    counters_.offered_deadline_missed = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::offered_deadline_missed, topic_name_, s.total_count, s.total_count_change);
  }
  void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& s) override {
    counters_.liveliness_lost = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::liveliness_lost, topic_name_, s.total_count, s.total_count_change);
  }
  void on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& s) override {
    counters_.offered_incompatible_qos = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::offered_incompatible_qos, topic_name_, s.total_count, s.total_count_change);
  }
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    counters_.matched_readers = s.current_count;
    detail::emit(on_event_, EventKind::publication_matched, topic_name_, s.current_count, s.current_count_change);
  }

  std::shared_ptr<Context> context_;
  std::string topic_name_;
  EventHandler on_event_;
  bool keeps_acknowledged_ = false;
  detail::WriterCounters counters_;
  typename Types<T>::Sample sample_;
  fdds::DataWriter* writer_ = nullptr;
};

template <class T>
class FastReader final : public Reader<T>, private fdds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<Context> context, const Topic<T>& topic, const QosProfile& qos, EventHandler on_event,
             std::function<void()> on_data)
      : context_(std::move(context)),
        topic_name_(topic.name),
        on_event_(std::move(on_event)),
        on_data_(std::move(on_data)) {
    fdds::DataReaderQos rq = context_->subscriber()->get_default_datareader_qos();
    apply_common(qos, rq);
    reader_ = context_->subscriber()->create_datareader(context_->template topic<T>(topic.name), rq, this,
                                                       fdds::StatusMask::all());
    if (reader_ == nullptr) throw std::runtime_error("fastdds: could not create a reader on '" + topic_name_ + "'" + detail::permission_hint(context_->secured()));
  }
  ~FastReader() override {
    reader_->set_listener(nullptr);
    context_->subscriber()->delete_datareader(reader_);
  }

  bool take(T& out, SampleInfo* info) override {
    fdds::SampleInfo fast_info;
    while (reader_->take_next_sample(&sample_, &fast_info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!fast_info.valid_data) continue;
      from_vendor(sample_, out);
      if (info != nullptr) {
        info->source_timestamp_ns = static_cast<std::int64_t>(fast_info.source_timestamp.seconds()) * 1'000'000'000 +
                                    fast_info.source_timestamp.nanosec();
        // The writer's GUID (prefix and entity id), FNV-1a folded.
        std::uint64_t h = 1469598103934665603ULL;
        const auto& guid = fast_info.publication_handle.value;
        for (std::size_t i = 0; i < 16; ++i) h = (h ^ guid[i]) * 1099511628211ULL;
        info->writer = h != 0 ? h : 1;
      }
      return true;
    }
    return false;
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    return signal_.wait(timeout, [this] { return reader_->get_unread_count() > 0; });
  }
  ReaderStatus status() const override { return counters_.snapshot(); }

 private:
  void on_data_available(fdds::DataReader*) override {
    signal_.notify();
    if (on_data_) on_data_();
  }
  void on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) override {
    counters_.requested_deadline_missed = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::requested_deadline_missed, topic_name_, s.total_count, s.total_count_change);
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    counters_.alive_writers = s.alive_count;
    detail::emit(on_event_, EventKind::liveliness_changed, topic_name_, s.alive_count, s.alive_count_change);
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    counters_.matched_writers = s.current_count;
    detail::emit(on_event_, EventKind::subscription_matched, topic_name_, s.current_count, s.current_count_change);
  }
  void on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& s) override {
    counters_.requested_incompatible_qos = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::requested_incompatible_qos, topic_name_, s.total_count,
                 s.total_count_change);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    counters_.samples_lost = static_cast<std::uint64_t>(s.total_count);
    detail::emit(on_event_, EventKind::sample_lost, topic_name_, s.total_count, s.total_count_change);
  }

  std::shared_ptr<Context> context_;
  std::string topic_name_;
  EventHandler on_event_;
  std::function<void()> on_data_;
  detail::ReaderCounters counters_;
  detail::DataSignal signal_;
  typename Types<T>::Sample sample_;
  fdds::DataReader* reader_ = nullptr;
};

}  // namespace

std::unique_ptr<Participant> create_participant(const ParticipantOptions& options) {
  return std::make_unique<FastParticipant>(options);
}

template <class T>
std::unique_ptr<Writer<T>> create_writer(Participant& participant, const Topic<T>& topic, const QosProfile& qos,
                                         EventHandler on_event) {
  auto& fast = dynamic_cast<FastParticipant&>(participant);
  return std::make_unique<FastWriter<T>>(fast.context(), topic, qos, std::move(on_event));
}

template <class T>
std::unique_ptr<Reader<T>> create_reader(Participant& participant, const Topic<T>& topic, const QosProfile& qos,
                                         EventHandler on_event, std::function<void()> on_data) {
  auto& fast = dynamic_cast<FastParticipant&>(participant);
  return std::make_unique<FastReader<T>>(fast.context(), topic, qos, std::move(on_event), std::move(on_data));
}

#define HIL_INSTANTIATE(T)                                                                                     \
  template std::unique_ptr<Writer<T>> create_writer<T>(Participant&, const Topic<T>&, const QosProfile&,      \
                                                       EventHandler);                                         \
  template std::unique_ptr<Reader<T>> create_reader<T>(Participant&, const Topic<T>&, const QosProfile&,      \
                                                       EventHandler, std::function<void()>);
HIL_FOR_EACH_WIRE_TYPE(HIL_INSTANTIATE)
#undef HIL_INSTANTIATE

}  // namespace hil::dds::fastdds
