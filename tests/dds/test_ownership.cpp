// Ownership over the wire, decided the way the plant decides it (plant/src/command_arbiter.hpp):
// the torque-command topic is SHARED, so the plant's reader gets every controller's samples, the
// standby's as well as the owner's, on every vendor and across vendors; the arbiter fed with them
// owns the strongest live writer, hands over within about a lease when the owner is killed or
// falls silent, takes it back when it writes again, and follows a raised strength at once.

#include "command_arbiter.hpp"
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
constexpr int kSlackMs = 100;

std::int64_t ns_of(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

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
    reader_ = participant_->create_reader(dds::topics::torque_command, dds::profiles::torque_command_plant_reader(timing));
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

  // Samples per controller id over a time window, each also offered to the arbiter; the owner
  // the arbiter names after each batch, and when each id first arrived and first owned.
  struct Window {
    std::map<std::string, int> count, owned;
    std::map<std::string, Clock::time_point> first, last, first_owned;
  };
  Window collect(std::chrono::milliseconds duration, const std::string& stop_when_owner = {}) {
    Window w;
    const auto end = Clock::now() + duration;
    while (Clock::now() < end) {
      wire::TorqueCommand c;
      dds::SampleInfo info;
      while (reader_->take(c, &info)) {
        const auto now = Clock::now();
        if (w.count[c.controller_id]++ == 0) w.first[c.controller_id] = now;
        w.last[c.controller_id] = now;
        // The plant's step: the newest answered (the probes number their answers 1, 2, ...).
        if (c.answers_sequence != wire::kAnswersNothing) step_ = std::max(step_, c.answers_sequence);
        arbiter_.offer(c, ns_of(now), info.source_timestamp_ns, step_, info.writer);
      }
      const auto now = Clock::now();
      const std::string owner = arbiter_.owner(ns_of(now));
      if (!owner.empty()) {
        if (w.owned[owner]++ == 0) w.first_owned[owner] = now;
      }
      if (!stop_when_owner.empty() && owner == stop_when_owner) return w;
      reader_->wait(2ms);
    }
    return w;
  }

  // `owner` owns the window: a loaded machine can starve the owner's process past its 50 ms
  // lease, and the plant then gives the other writer the plant until the owner writes again,
  // as it should. Broken ownership would name the other about as often as the owner.
  static void expect_owned_by(const Window& w, const std::string& owner, const std::string& other) {
    const int o = w.owned.count(owner) ? w.owned.at(owner) : 0;
    const int x = w.owned.count(other) ? w.owned.at(other) : 0;
    EXPECT_GT(o, 50) << owner;
    EXPECT_LT(x * 4, o) << other << " owned " << x << " times, " << owner << " " << o;
  }

  plant::CommandArbiter arbiter_{plant::ArbiterConfig{kLeaseMs * 1'000'000LL, 2}};
  std::uint64_t step_ = 0;
  int domain_ = 0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> reader_;
};

TEST_P(Ownership, TheStandbysSamplesArriveTheStrongerOwnsAndTheWeakerOwnsOnceItIsKilled) {
  const Trio t = GetParam();
  auto weak = writer(t.weak, "weak", 10);
  auto strong = writer(t.strong, "strong", 20);
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  // Settle: discovery of both writers may complete at different times (a Fast DDS reader learnt
  // of a Cyclone DDS writer up to a second after its other writer here).
  const auto settle_end = Clock::now() + 20s;
  while (!collect(100ms).count.count("weak") && Clock::now() < settle_end) {
  }
  collect(300ms);
  const Window owned = collect(700ms);
  // Shared: the standby's samples reach the plant's reader while the owner lives (with exclusive
  // ownership the middleware dropped them), at about the same rate as the owner's.
  const int weak_samples = owned.count.count("weak") ? owned.count.at("weak") : 0;
  const int strong_samples = owned.count.count("strong") ? owned.count.at("strong") : 0;
  EXPECT_GT(strong_samples, 100);
  EXPECT_GT(weak_samples, strong_samples / 2) << "the standby's samples do not reach the reader";
  expect_owned_by(owned, "strong", "weak");

  const auto killed_at = Clock::now();
  strong.signal(SIGKILL);
  const Window after = collect(5s, "weak");
  ASSERT_TRUE(after.first_owned.count("weak")) << "the weaker writer never took over";
  const auto takeover = std::chrono::duration_cast<std::chrono::milliseconds>(after.first_owned.at("weak") - killed_at);
  std::printf("owner after SIGKILL: the weaker one after %lld ms (lease %d ms)\n", static_cast<long long>(takeover.count()),
              kLeaseMs);
  // The owner changes once the lease has run out, counted from the owner's last sample (measured
  // from that, not the kill: a loaded machine can starve the owner before it). The upper bound is
  // the lease plus what a loaded 2-core machine adds to delivery. (Failover steps stand in for
  // the missing answers well before that; the plant's tests and the runs show those.)
  ASSERT_TRUE(owned.last.count("strong")) << "the owner delivered nothing before the kill";
  Clock::time_point last_strong = owned.last.at("strong");
  if (after.last.count("strong")) last_strong = std::max(last_strong, after.last.at("strong"));
  const auto silence =
      std::chrono::duration_cast<std::chrono::milliseconds>(after.first_owned.at("weak") - last_strong);
  EXPECT_GE(silence.count(), kLeaseMs) << "the owner changed before its lease ran out";
  EXPECT_LT(takeover.count(), kLeaseMs + 450);
}

TEST_P(Ownership, ARaisedStrengthInTheSamplesHandsOverOwnership) {
  const Trio t = GetParam();
  auto riser = writer(t.weak, "riser", 10, {"--raise-after-ms", "1500", "--raise-to", "30"});
  auto strong = writer(t.strong, "strong", 20);
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  ASSERT_TRUE(riser.wait_for_line("RAISED", 20s)) << riser.transcript();
  collect(300ms);
  const Window after = collect(700ms);
  expect_owned_by(after, "riser", "strong");
}

// An owner that falls silent while alive (a stopped process, a stall) loses the plant to the next
// strongest once its lease has run out, and takes it back with its next sample.
TEST_P(Ownership, ASilentOwnerHandsOverAfterTheLeaseUntilItWritesAgain) {
  const Trio t = GetParam();
  auto weak = writer(t.weak, "weak", 10);
  auto strong = writer(t.strong, "strong", 20, {"--pause-after-ms", "1500", "--pause-ms", "600"});
  ASSERT_TRUE(collect(20s, "strong").count.count("strong")) << strong.transcript();
  ASSERT_TRUE(strong.wait_for_line("PAUSED", 20s)) << strong.transcript();
  const Window paused = collect(400ms);
  const int weak_owned = paused.owned.count("weak") ? paused.owned.at("weak") : 0;
  std::printf("the weaker writer owned %d of the polls while the owner was silent\n", weak_owned);
  EXPECT_GT(weak_owned, 20) << "the weak writer did not take over";
  ASSERT_TRUE(strong.wait_for_line("RESUMED", 5s));
  collect(300ms);
  const Window resumed = collect(500ms);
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
