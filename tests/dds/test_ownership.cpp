// EXCLUSIVE ownership: the reader takes only the strongest live writer; when that writer is
// killed, the weaker one takes over within about a liveliness lease; raising a writer's
// strength at run time hands it ownership. In each vendor, across vendors, and with the two
// writers on different vendors.

#include "dds_test_support.hpp"

#include <chrono>
#include <csignal>
#include <map>
#include <thread>

namespace hil::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Trio {
  Vendor reader;
  Vendor weak;
  Vendor strong;
};

// The real-time runs' lease (dds/src/qos.cpp).
constexpr int kLeaseMs = 50;
// A generous deadline here: a late owner also loses ownership (see DeadlineMiss below), and on
// a loaded two-core machine a 2 ms writer is sometimes a few ms late.
constexpr int kSlackMs = 100;

class Ownership : public ::testing::TestWithParam<Trio> {
 protected:
  void SetUp() override {
    const Trio t = GetParam();
    domain_ = test_domain(30, static_cast<int>(t.reader) * 4 + static_cast<int>(t.weak) * 2 +
                                   static_cast<int>(t.strong));
    participant_ = dds::Participant::create(t.reader, {domain_, "ownership-reader"});
    dds::LoopTiming timing;
    timing.period = 2ms;
    timing.deadline_slack = std::chrono::milliseconds(kSlackMs);
    timing.liveliness_lease = std::chrono::milliseconds(kLeaseMs);
    reader_ = participant_->create_reader(dds::topics::torque_command, dds::profiles::torque_command(timing, 0));
  }

  supervisor::Subprocess writer(Vendor v, const std::string& id, int strength, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"write-command", "--id",       id,
                                  "--strength",    std::to_string(strength),
                                  "--period-ms",   "2",
                                  "--slack-ms",    std::to_string(kSlackMs),
                                  "--lease-ms",    std::to_string(kLeaseMs)};
    args.insert(args.end(), extra.begin(), extra.end());
    return start_probe(v, domain_, args);
  }

  // Samples per controller id over a time window; also when each id first arrived.
  struct Window {
    std::map<std::string, int> count;
    std::map<std::string, Clock::time_point> first, last;
  };
  Window collect(std::chrono::milliseconds duration, const std::string& stop_at = {}) {
    Window w;
    const auto end = Clock::now() + duration;
    while (Clock::now() < end) {
      wire::TorqueCommand c;
      while (reader_->take(c)) {
        if (w.count[c.controller_id]++ == 0) w.first[c.controller_id] = Clock::now();
        w.last[c.controller_id] = Clock::now();
        if (!stop_at.empty() && c.controller_id == stop_at) return w;
      }
      reader_->wait(5ms);
    }
    return w;
  }

  // `owner` owns the window: a loaded machine can starve the owner's process past its 50 ms
  // lease, and the instance then passes to the other writer until the owner writes again, as DDS
  // should (seen: 25 samples of 700 ms, and 8). Broken ownership would deliver about as many
  // samples of the other writer as of the owner.
  static void expect_owned_by(const Window& w, const std::string& owner, const std::string& other) {
    const int o = w.count.count(owner) ? w.count.at(owner) : 0;
    const int x = w.count.count(other) ? w.count.at(other) : 0;
    EXPECT_GT(o, 50) << owner;
    EXPECT_LT(x * 4, o) << other << " delivered " << x << " samples, the owner " << owner << " " << o;
  }

  int domain_ = 0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> reader_;
};

TEST_P(Ownership, StrongerWriterOwnsAndWeakerTakesOverWhenItIsKilled) {
  const Trio t = GetParam();
  auto weak = writer(t.weak, "weak", 10);
  auto strong = writer(t.strong, "strong", 20);
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  // Settle: discovery of both writers may complete at different times.
  collect(300ms);
  const Window owned = collect(700ms);
  EXPECT_GT(owned.count.count("strong") ? owned.count.at("strong") : 0, 100);
  expect_owned_by(owned, "strong", "weak");

  const auto killed_at = Clock::now();
  strong.signal(SIGKILL);
  const Window after = collect(5s, "weak");
  ASSERT_TRUE(after.first.count("weak")) << "the weaker writer never took over";
  const auto takeover = std::chrono::duration_cast<std::chrono::milliseconds>(after.first.at("weak") - killed_at);
  std::printf("takeover after SIGKILL: %lld ms (lease %d ms)\n", static_cast<long long>(takeover.count()), kLeaseMs);
  // Ownership follows liveliness: the weaker writer's samples reach the reader only once the
  // owner's lease has run out, counted from its last write. So the first weak sample comes at
  // least a lease after the last strong one was received, less that one's delivery time (up to
  // 13 ms seen with ctest -j2 beside two compiles and a fuzzer: hence half a lease); a reader
  // that handed over at the first missing sample (one 2 ms period) would fail here. Measured
  // from the last strong sample, not the kill: a loaded machine can starve the owner before it.
  // The upper bound is the lease plus what a loaded 2-core machine adds to detection and
  // delivery (50-53 ms measured when quiet, README; 224 ms under the load above).
  ASSERT_TRUE(owned.last.count("strong")) << "the owner delivered nothing before the kill";
  Clock::time_point last_strong = owned.last.at("strong");
  if (after.last.count("strong")) last_strong = std::max(last_strong, after.last.at("strong"));
  const auto silence = std::chrono::duration_cast<std::chrono::milliseconds>(after.first.at("weak") - last_strong);
  EXPECT_GE(silence.count(), kLeaseMs / 2) << "the weaker writer's samples came before the owner's lease ran out";
  EXPECT_LT(takeover.count(), kLeaseMs + 450);
}

TEST_P(Ownership, RaisingStrengthAtRunTimeHandsOverOwnership) {
  const Trio t = GetParam();
  auto riser = writer(t.weak, "riser", 10, {"--raise-after-ms", "1500", "--raise-to", "30"});
  auto strong = writer(t.strong, "strong", 20);
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  ASSERT_TRUE(riser.wait_for_line("RAISED", 20s)) << riser.transcript();
  collect(300ms);
  const Window after = collect(700ms);
  EXPECT_GT(after.count.count("riser") ? after.count.at("riser") : 0, 100);
  expect_owned_by(after, "riser", "strong");
}

// An owner that is late past its deadline, while still alive, loses ownership to the next
// strongest writer until it writes again: the plant's fallback for a late controller.
// Measured: Fast DDS 2.9 readers hand over every time; Cyclone DDS 0.10 readers sometimes do and
// sometimes do not (0 or hundreds of weak samples in repeated runs, either writer vendor), so
// for them only the return to the owner is asserted. The plant therefore never relies on a
// deadline hand-over: it holds and counts late commands itself.
TEST_P(Ownership, LateOwnerHandsOverUntilItWritesAgain) {
  const Trio t = GetParam();
  const bool vendor_hands_over = t.reader == Vendor::fastdds;
  auto weak = writer(t.weak, "weak", 10);
  auto strong = writer(t.strong, "strong", 20, {"--pause-after-ms", "1500", "--pause-ms", "600"});
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  ASSERT_TRUE(strong.wait_for_line("PAUSED", 20s)) << strong.transcript();
  const Window paused = collect(400ms);
  const int weak_during_pause = paused.count.count("weak") ? paused.count.at("weak") : 0;
  std::printf("weak samples while the owner was late: %d\n", weak_during_pause);
  if (vendor_hands_over) {
    EXPECT_GT(weak_during_pause, 20) << "the weak writer did not take over";
  }
  ASSERT_TRUE(strong.wait_for_line("RESUMED", 5s));
  collect(300ms);
  const Window resumed = collect(500ms);
  EXPECT_GT(resumed.count.count("strong") ? resumed.count.at("strong") : 0, 50);
  expect_owned_by(resumed, "strong", "weak");
}

std::string trio_name(const ::testing::TestParamInfo<Trio>& info) {
  return "read_" + vendor_name(info.param.reader) + "_weak_" + vendor_name(info.param.weak) + "_strong_" +
         vendor_name(info.param.strong);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Ownership,
                         ::testing::Values(Trio{Vendor::fastdds, Vendor::fastdds, Vendor::fastdds},
                                           Trio{Vendor::cyclonedds, Vendor::cyclonedds, Vendor::cyclonedds},
                                           Trio{Vendor::fastdds, Vendor::cyclonedds, Vendor::cyclonedds},
                                           Trio{Vendor::cyclonedds, Vendor::fastdds, Vendor::fastdds},
                                           Trio{Vendor::fastdds, Vendor::cyclonedds, Vendor::fastdds},
                                           Trio{Vendor::cyclonedds, Vendor::fastdds, Vendor::cyclonedds}),
                         trio_name);

}  // namespace
}  // namespace hil::test
