// Cyclone DDS 0.10 backend (C API).

#include "backends.hpp"
#include "backend_common.hpp"
#include "cyclonedds_convert.hpp"

#include <dds/dds.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>

namespace hil::dds::cyclonedds {
namespace {

std::string describe(dds_return_t rc) { return std::string(dds_strretcode(rc)); }

bool user_supplied_configuration() {
  const char* env = std::getenv("CYCLONEDDS_URI");
  return env != nullptr && *env != '\0';
}

// A domain is created with the loopback configuration while a participant of this process uses
// it, unless the user points CYCLONEDDS_URI at their own (then Cyclone reads it when the
// participant is made, and deletes that implicit domain with its last participant). An explicit
// domain outlives its participants until it is deleted: its threads would then still run at
// exit, after OpenSSL's atexit clean-up, and a secured one's crypto plugin crashed there
// (CRYPTO_THREAD_read_lock on a freed lock, in a controller and in `hil stop` as a run ended).
struct DomainUse {
  dds_entity_t handle = 0;
  int participants = 0;
};
std::mutex g_domains_mutex;
std::map<int, DomainUse> g_domains;

void acquire_domain(int domain_id) {
  std::lock_guard<std::mutex> lock(g_domains_mutex);
  DomainUse& use = g_domains[domain_id];
  if (use.participants++ > 0) return;
  const dds_entity_t domain =
      dds_create_domain(static_cast<dds_domainid_t>(domain_id), detail::cyclonedds_loopback_config_xml().c_str());
  if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET) {
    g_domains.erase(domain_id);
    throw std::runtime_error("cyclonedds: could not create domain " + std::to_string(domain_id) +
                             " with the loopback configuration (deploy/cyclonedds-loopback.xml): " +
                             describe(domain));
  }
  use.handle = domain > 0 ? domain : 0;
}

void release_domain(int domain_id) {
  std::lock_guard<std::mutex> lock(g_domains_mutex);
  const auto it = g_domains.find(domain_id);
  if (it == g_domains.end() || --it->second.participants > 0) return;
  if (it->second.handle > 0) dds_delete(it->second.handle);
  g_domains.erase(it);
}

struct QosHandle {
  dds_qos_t* qos = dds_create_qos();
  ~QosHandle() { dds_delete_qos(qos); }
  QosHandle() = default;
  QosHandle(const QosHandle&) = delete;
  QosHandle& operator=(const QosHandle&) = delete;
};

void apply(const QosProfile& p, dds_qos_t* q) {
  dds_qset_reliability(q, p.reliability == Reliability::reliable ? DDS_RELIABILITY_RELIABLE
                                                                 : DDS_RELIABILITY_BEST_EFFORT,
                       detail::to_ns(p.max_blocking));
  dds_qset_durability(q, p.durability == Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                     : DDS_DURABILITY_VOLATILE);
  if (p.history == History::keep_all) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, p.depth);
  }
  // Cyclone serves late joiners from its durability-service history, KEEP_LAST 1 unless told:
  // make it the writer's own history, as Fast DDS does.
  if (p.durability == Durability::transient_local) {
    const bool all = p.history == History::keep_all;
    dds_qset_durability_service(q, 0, all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                                all ? DDS_LENGTH_UNLIMITED : p.depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
  }
  if (p.deadline) dds_qset_deadline(q, detail::to_ns(*p.deadline));
  dds_qset_ownership(q, p.ownership == Ownership::exclusive ? DDS_OWNERSHIP_EXCLUSIVE : DDS_OWNERSHIP_SHARED);
  const dds_duration_t lease = p.lease ? detail::to_ns(*p.lease) : DDS_INFINITY;
  dds_qset_liveliness(q, p.liveliness == Liveliness::manual_by_topic ? DDS_LIVELINESS_MANUAL_BY_TOPIC
                                                                     : DDS_LIVELINESS_AUTOMATIC,
                      lease);
}

// The builtin plugins (Debian installs them beside libddsc, HIL_CYCLONEDDS_SECURITY_DIR) take their
// files as participant QoS properties.
void add_security(const SecurityFiles& files, dds_qos_t* q) {
  const std::string dir = HIL_CYCLONEDDS_SECURITY_DIR;
  const auto file = [](const std::filesystem::path& p) { return "file:" + p.string(); };
  const auto plugin = [&](const char* kind, const char* library, const char* init, const char* fini) {
    const std::string prefix = std::string("dds.sec.") + kind + ".library.";
    dds_qset_prop(q, (prefix + "path").c_str(), (dir + "/lib" + library + ".so").c_str());
    dds_qset_prop(q, (prefix + "init").c_str(), init);
    dds_qset_prop(q, (prefix + "finalize").c_str(), fini);
  };
  plugin("auth", "dds_security_auth", "init_authentication", "finalize_authentication");
  plugin("crypto", "dds_security_crypto", "init_crypto", "finalize_crypto");
  plugin("access", "dds_security_ac", "init_access_control", "finalize_access_control");
  dds_qset_prop(q, "dds.sec.auth.identity_ca", file(files.identity_ca).c_str());
  dds_qset_prop(q, "dds.sec.auth.identity_certificate", file(files.identity_certificate).c_str());
  dds_qset_prop(q, "dds.sec.auth.private_key", file(files.private_key).c_str());
  dds_qset_prop(q, "dds.sec.access.permissions_ca", file(files.permissions_ca).c_str());
  dds_qset_prop(q, "dds.sec.access.governance", file(files.governance).c_str());
  dds_qset_prop(q, "dds.sec.access.permissions", file(files.permissions).c_str());
}

class Context {
 public:
  explicit Context(const ParticipantOptions& options) : domain_id_(options.domain_id), secured_(options.security) {
    if (user_supplied_configuration()) {
      source_ = ConfigSource::user_environment;
    } else {
      acquire_domain(options.domain_id);
      owns_domain_use_ = true;
    }
    QosHandle qos;
    if (options.security) add_security(*options.security, qos.qos);
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(options.domain_id), qos.qos, nullptr);
    if (participant_ < 0) {
      if (owns_domain_use_) release_domain(options.domain_id);
      throw std::runtime_error("cyclonedds: could not create a participant on domain " +
                               std::to_string(options.domain_id) + ": " + describe(participant_) +
                               (options.security ? " (with security: the plugins' messages are above, or in the "
                                                   "Cyclone trace: a certificate, key, governance or permissions "
                                                   "file they refused)"
                                                 : ""));
    }
  }
  ~Context() {
    dds_delete(participant_);
    if (owns_domain_use_) release_domain(domain_id_);
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  template <class T>
  dds_entity_t topic(std::string_view name) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string key(name);
    if (auto it = topics_.find(key); it != topics_.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant_, Types<T>::descriptor(), key.c_str(), nullptr, nullptr);
    if (t < 0) {
      throw std::runtime_error("cyclonedds: could not create topic '" + key + "'" + detail::permission_hint(secured_) +
                               ": " + describe(t));
    }
    topics_.emplace(key, t);
    return t;
  }
  dds_entity_t participant() const { return participant_; }
  ConfigSource source() const { return source_; }
  int domain_id() const { return domain_id_; }
  bool secured() const { return secured_; }

 private:
  int domain_id_;
  bool secured_ = false;
  bool owns_domain_use_ = false;
  ConfigSource source_ = ConfigSource::loopback_default;
  dds_entity_t participant_ = 0;
  std::mutex mutex_;
  std::map<std::string, dds_entity_t> topics_;
};

class CycloneParticipant final : public Participant {
 public:
  explicit CycloneParticipant(const ParticipantOptions& options) : context_(std::make_shared<Context>(options)) {}
  Vendor vendor() const override { return Vendor::cyclonedds; }
  ConfigSource config_source() const override { return context_->source(); }
  int domain_id() const override { return context_->domain_id(); }
  const std::shared_ptr<Context>& context() const { return context_; }

 private:
  std::shared_ptr<Context> context_;
};

struct ListenerHandle {
  dds_listener_t* listener;
  explicit ListenerHandle(void* arg) : listener(dds_create_listener(arg)) {}
  ~ListenerHandle() { dds_delete_listener(listener); }
  ListenerHandle(const ListenerHandle&) = delete;
  ListenerHandle& operator=(const ListenerHandle&) = delete;
};

template <class T>
class CycloneWriter final : public Writer<T> {
 public:
  CycloneWriter(std::shared_ptr<Context> context, const Topic<T>& topic, const QosProfile& qos, EventHandler on_event)
      : context_(std::move(context)), topic_name_(topic.name), on_event_(std::move(on_event)) {
    QosHandle q;
    apply(qos, q.qos);
    if (qos.ownership == Ownership::exclusive) dds_qset_ownership_strength(q.qos, qos.strength);
    ListenerHandle l(this);
    dds_lset_offered_deadline_missed(l.listener, &CycloneWriter::on_deadline);
    dds_lset_liveliness_lost(l.listener, &CycloneWriter::on_liveliness_lost);
    dds_lset_offered_incompatible_qos(l.listener, &CycloneWriter::on_incompatible);
    dds_lset_publication_matched(l.listener, &CycloneWriter::on_matched);
    writer_ = dds_create_writer(context_->participant(), context_->template topic<T>(topic.name), q.qos, l.listener);
    if (writer_ < 0) {
      throw std::runtime_error("cyclonedds: could not create a writer on '" + topic_name_ + "'" + detail::permission_hint(context_->secured()) + ": " + describe(writer_));
    }
  }
  ~CycloneWriter() override {
    dds_set_listener(writer_, nullptr);
    dds_delete(writer_);
  }

  bool write(const T& sample) override {
    if (!to_vendor(sample, sample_, scratch_)) return false;
    return dds_write(writer_, &sample_) == DDS_RETCODE_OK;
  }
  void assert_liveliness() override { dds_assert_liveliness(writer_); }
  bool wait_for_acknowledgments(std::chrono::nanoseconds timeout) override {
    return dds_wait_for_acks(writer_, detail::to_ns(timeout)) == DDS_RETCODE_OK;
  }
  WriterStatus status() const override { return counters_.snapshot(); }

 private:
  static void on_deadline(dds_entity_t, const dds_offered_deadline_missed_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    self->counters_.offered_deadline_missed = s.total_count;
    detail::emit(self->on_event_, EventKind::offered_deadline_missed, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }
  static void on_liveliness_lost(dds_entity_t, const dds_liveliness_lost_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    self->counters_.liveliness_lost = s.total_count;
    detail::emit(self->on_event_, EventKind::liveliness_lost, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }
  static void on_incompatible(dds_entity_t, const dds_offered_incompatible_qos_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    self->counters_.offered_incompatible_qos = s.total_count;
    detail::emit(self->on_event_, EventKind::offered_incompatible_qos, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }
  static void on_matched(dds_entity_t, const dds_publication_matched_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    self->counters_.matched_readers = static_cast<std::int32_t>(s.current_count);
    detail::emit(self->on_event_, EventKind::publication_matched, self->topic_name_,
                 static_cast<std::int32_t>(s.current_count), s.current_count_change);
  }

  std::shared_ptr<Context> context_;
  std::string topic_name_;
  EventHandler on_event_;
  detail::WriterCounters counters_;
  typename Types<T>::Sample sample_{};
  Scratch scratch_;
  dds_entity_t writer_ = 0;
};

template <class T>
class CycloneReader final : public Reader<T> {
 public:
  CycloneReader(std::shared_ptr<Context> context, const Topic<T>& topic, const QosProfile& qos, EventHandler on_event,
                std::function<void()> on_data)
      : context_(std::move(context)),
        topic_name_(topic.name),
        on_event_(std::move(on_event)),
        on_data_(std::move(on_data)) {
    QosHandle q;
    apply(qos, q.qos);
    ListenerHandle l(this);
    dds_lset_data_available(l.listener, &CycloneReader::on_data_available);
    dds_lset_requested_deadline_missed(l.listener, &CycloneReader::on_deadline);
    dds_lset_liveliness_changed(l.listener, &CycloneReader::on_liveliness);
    dds_lset_subscription_matched(l.listener, &CycloneReader::on_matched);
    dds_lset_requested_incompatible_qos(l.listener, &CycloneReader::on_incompatible);
    dds_lset_sample_lost(l.listener, &CycloneReader::on_lost);
    reader_ = dds_create_reader(context_->participant(), context_->template topic<T>(topic.name), q.qos, l.listener);
    if (reader_ < 0) {
      throw std::runtime_error("cyclonedds: could not create a reader on '" + topic_name_ + "'" + detail::permission_hint(context_->secured()) + ": " + describe(reader_));
    }
  }
  ~CycloneReader() override {
    dds_set_listener(reader_, nullptr);
    dds_delete(reader_);
    dds_sample_free(&sample_, Types<T>::descriptor(), DDS_FREE_CONTENTS);
    dds_sample_free(&peek_, Types<T>::descriptor(), DDS_FREE_CONTENTS);
  }

  // Into a sample of our own rather than a loan: Cyclone frees a loaned sample's sequences when
  // the loan returns and mallocs them again at the next take (2 per JointState, about 4.6 per
  // trajectory sample, measured at malloc), whereas a buffer it is given keeps its sequences'
  // capacity from one take to the next. One take at a time per reader, as everywhere here.
  bool take(T& out, SampleInfo* info) override {
    for (;;) {
      void* samples[1] = {&sample_};
      dds_sample_info_t infos[1];
      const dds_return_t n = dds_take(reader_, samples, infos, 1, 1);
      if (n <= 0) return false;
      if (infos[0].valid_data) {
        from_vendor(sample_, out);
        if (info != nullptr) {
          info->source_timestamp_ns = infos[0].source_timestamp;
          info->writer = infos[0].publication_handle != 0 ? infos[0].publication_handle : 1;
        }
        return true;
      }
    }
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    return signal_.wait(timeout, [this] {
      // Anything still in the cache has not been taken yet. Peek without taking (into a buffer
      // of our own, for the reason given at take()).
      void* samples[1] = {&peek_};
      dds_sample_info_t infos[1];
      return dds_read_mask(reader_, samples, infos, 1, 1, DDS_ANY_STATE) > 0;
    });
  }
  ReaderStatus status() const override { return counters_.snapshot(); }

 private:
  static void on_data_available(dds_entity_t, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->signal_.notify();
    if (self->on_data_) self->on_data_();
  }
  static void on_deadline(dds_entity_t, const dds_requested_deadline_missed_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->counters_.requested_deadline_missed = s.total_count;
    detail::emit(self->on_event_, EventKind::requested_deadline_missed, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }
  static void on_liveliness(dds_entity_t, const dds_liveliness_changed_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->counters_.alive_writers = static_cast<std::int32_t>(s.alive_count);
    detail::emit(self->on_event_, EventKind::liveliness_changed, self->topic_name_,
                 static_cast<std::int32_t>(s.alive_count), s.alive_count_change);
  }
  static void on_matched(dds_entity_t, const dds_subscription_matched_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->counters_.matched_writers = static_cast<std::int32_t>(s.current_count);
    detail::emit(self->on_event_, EventKind::subscription_matched, self->topic_name_,
                 static_cast<std::int32_t>(s.current_count), s.current_count_change);
  }
  static void on_incompatible(dds_entity_t, const dds_requested_incompatible_qos_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->counters_.requested_incompatible_qos = s.total_count;
    detail::emit(self->on_event_, EventKind::requested_incompatible_qos, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }
  static void on_lost(dds_entity_t, const dds_sample_lost_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->counters_.samples_lost = s.total_count;
    detail::emit(self->on_event_, EventKind::sample_lost, self->topic_name_,
                 static_cast<std::int32_t>(s.total_count), s.total_count_change);
  }

  std::shared_ptr<Context> context_;
  std::string topic_name_;
  EventHandler on_event_;
  std::function<void()> on_data_;
  detail::ReaderCounters counters_;
  detail::DataSignal signal_;
  dds_entity_t reader_ = 0;
  typename Types<T>::Sample sample_{};  // what take() deserializes into; its sequences keep their capacity
  typename Types<T>::Sample peek_{};    // the same for wait()'s peek
};

}  // namespace

std::unique_ptr<Participant> create_participant(const ParticipantOptions& options) {
  return std::make_unique<CycloneParticipant>(options);
}

template <class T>
std::unique_ptr<Writer<T>> create_writer(Participant& participant, const Topic<T>& topic, const QosProfile& qos,
                                         EventHandler on_event) {
  auto& cyclone = dynamic_cast<CycloneParticipant&>(participant);
  return std::make_unique<CycloneWriter<T>>(cyclone.context(), topic, qos, std::move(on_event));
}

template <class T>
std::unique_ptr<Reader<T>> create_reader(Participant& participant, const Topic<T>& topic, const QosProfile& qos,
                                         EventHandler on_event, std::function<void()> on_data) {
  auto& cyclone = dynamic_cast<CycloneParticipant&>(participant);
  return std::make_unique<CycloneReader<T>>(cyclone.context(), topic, qos, std::move(on_event), std::move(on_data));
}

#define HIL_INSTANTIATE(T)                                                                                     \
  template std::unique_ptr<Writer<T>> create_writer<T>(Participant&, const Topic<T>&, const QosProfile&,      \
                                                       EventHandler);                                         \
  template std::unique_ptr<Reader<T>> create_reader<T>(Participant&, const Topic<T>&, const QosProfile&,      \
                                                       EventHandler, std::function<void()>);
HIL_FOR_EACH_WIRE_TYPE(HIL_INSTANTIATE)
#undef HIL_INSTANTIATE

}  // namespace hil::dds::cyclonedds
