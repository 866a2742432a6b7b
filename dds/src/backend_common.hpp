#pragma once
// Pieces both backends share: status counters fed from listener callbacks, the data-arrived
// signal behind Reader::wait, and the loopback configuration of deploy/.

#include "hil/dds/participant.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>

namespace hil::dds::detail {

struct WriterCounters {
  std::atomic<std::uint64_t> offered_deadline_missed{0};
  std::atomic<std::uint64_t> liveliness_lost{0};
  std::atomic<std::uint64_t> offered_incompatible_qos{0};
  std::atomic<std::int32_t> matched_readers{0};
  [[nodiscard]] WriterStatus snapshot() const {
    return {offered_deadline_missed.load(), liveliness_lost.load(), offered_incompatible_qos.load(),
            matched_readers.load()};
  }
};

struct ReaderCounters {
  std::atomic<std::uint64_t> requested_deadline_missed{0};
  std::atomic<std::uint64_t> requested_incompatible_qos{0};
  std::atomic<std::uint64_t> samples_lost{0};
  std::atomic<std::int32_t> matched_writers{0};
  std::atomic<std::int32_t> alive_writers{0};
  [[nodiscard]] ReaderStatus snapshot() const {
    return {requested_deadline_missed.load(), requested_incompatible_qos.load(), samples_lost.load(),
            matched_writers.load(), alive_writers.load()};
  }
};

inline void emit(const EventHandler& handler, EventKind kind, std::string_view topic, std::int32_t total,
                 std::int32_t change) {
  if (handler) handler(Event{kind, topic, total, change});
}

// Wakes Reader::wait. `has_data` asks the middleware whether unread samples remain, so a
// notification consumed by an earlier wait cannot hide a sample that is still queued.
class DataSignal {
 public:
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_ = true;
    }
    cv_.notify_one();
  }
  template <class HasData>
  bool wait(std::chrono::nanoseconds timeout, HasData&& has_data) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_ = false;
    }
    if (has_data()) return true;
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [this] { return pending_; });
    lock.unlock();
    return has_data();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
};

// Loopback transport profiles, embedded at build time from deploy/ (see deploy/CMakeLists.txt).
const std::string& fastdds_loopback_profile_xml();
const std::string& cyclonedds_loopback_config_xml();
inline constexpr const char* kFastddsLoopbackProfileName = "hil_loopback";

inline std::int64_t to_ns(Duration d) { return static_cast<std::int64_t>(d.count()); }

// Appended to a refused writer or reader: with security on, the usual reason is the identity's
// permissions (security.hpp's role table).
inline std::string permission_hint(bool secured) {
  return secured ? " (security is on: the access-control plugin refuses a topic this identity's signed "
                   "permissions do not name)"
                 : std::string();
}

}  // namespace hil::dds::detail
