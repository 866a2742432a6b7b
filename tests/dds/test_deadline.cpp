// A missed DEADLINE is detected on both sides, counted and surfaced as an event, in each
// vendor and across vendors. Bounds are generous: the machine is shared and noisy.

#include "dds_test_support.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <regex>
#include <thread>

#include "hil/dds/qos.hpp"

namespace hil::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using Pair = VendorPair;

long count_in(const std::string& line) {
  static const std::regex re("offered_deadline_missed=([0-9]+)");
  std::smatch m;
  return std::regex_search(line, m, re) ? std::stol(m[1]) : -1;
}

class Deadline : public ::testing::TestWithParam<Pair> {};

TEST_P(Deadline, MissedOnBothSidesWhenTheWriterFallsSilent) {
  const Pair pair = GetParam();
  const int domain = test_domain(20, static_cast<int>(pair.writer) * 2 + static_cast<int>(pair.reader));
  auto participant = dds::Participant::create(pair.reader, {domain, "deadline-reader"});
  dds::QosProfile q;
  q.reliability = dds::Reliability::reliable;
  q.history = dds::History::keep_last;
  q.depth = 8;
  q.deadline = 50ms;
  std::atomic<int> events{0};
  auto reader = participant->create_reader(dds::topics::joint_state, q, [&](const dds::Event& e) {
    if (e.kind == dds::EventKind::requested_deadline_missed) ++events;
  });
  // 10 ms period against a 50 ms deadline for 600 ms, then 600 ms of silence (about 12 periods
  // of the deadline).
  auto probe = start_probe(pair.writer, domain,
                           {"write-joint-state", "--period-ms", "10", "--burst-ms", "600", "--silence-ms", "600",
                            "--deadline-ms", "50"});
  std::uint64_t received = 0;
  std::uint64_t missed_during_burst = 0;
  bool burst_over = false;
  const auto end = Clock::now() + 30s;
  while (!burst_over && Clock::now() < end) {
    wire::JointState s;
    while (reader->take(s)) {
      ++received;
      if (s.flags == wire::kFlagSafeStop) {
        burst_over = true;
        missed_during_burst = reader->status().requested_deadline_missed;
      }
    }
    reader->wait(20ms);
  }
  ASSERT_TRUE(burst_over) << probe.transcript();
  const auto burst_line = probe.wait_for_line("BURST_DONE", 10s);
  const auto silence_line = probe.wait_for_line("SILENCE_DONE", 10s);
  ASSERT_TRUE(burst_line && silence_line) << probe.transcript();
  const std::uint64_t missed_total = reader->status().requested_deadline_missed;

  EXPECT_GE(received, 30U);
  // While samples flowed every 10 ms, a 50 ms deadline is rarely missed (scheduling hiccups only).
  EXPECT_LE(missed_during_burst, 3U);
  EXPECT_LE(count_in(*burst_line), 3);
  // During 600 ms of silence, about 12 deadlines pass on each side.
  EXPECT_GE(missed_total - missed_during_burst, 6U);
  EXPECT_GE(count_in(*silence_line) - count_in(*burst_line), 6);
  EXPECT_GE(events.load(), 1);
  ASSERT_EQ(probe.wait(10s).value_or(-1), 0);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Deadline,
                         ::testing::ValuesIn(kVendorPairs),
                         pair_name);

// The loop topics' real-time deadline, offered and requested in one process, with a writer that
// keeps the robot's period: neither side may count misses while nothing is late. Fast DDS 2.9
// re-arms its deadline timers in whole milliseconds, truncated, so the sub-millisecond deadline
// this profile once had (two periods, 0.8 ms on SPIDER4) re-armed at 0 ms and fired "missed" in
// a loop, about 14,000 times a second, on a thread that then starved the plant's loop.
class RealtimeLoopDeadline : public ::testing::TestWithParam<Vendor> {};

TEST_P(RealtimeLoopDeadline, ASteadyWriterAtTheRobotsPeriodMissesNothing) {
  const Vendor vendor = GetParam();
  for (const double period_s : {0.0002, 0.0004}) {  // ARROW, SPIDER4
    const dds::LoopTiming timing = dds::loop_timing("realtime", period_s, 0.0);
    const auto deadline = timing.period + timing.deadline_slack;
    EXPECT_GE(deadline, 2 * timing.period);
    EXPECT_GE(deadline, dds::kMinRealtimeDeadline);
    const int domain = test_domain(24, static_cast<int>(vendor));
    auto participant = dds::Participant::create(vendor, {domain, "deadline-loop"});
    auto reader = participant->create_reader(dds::topics::joint_state, dds::profiles::joint_state(timing));
    auto writer = participant->create_writer(dds::topics::joint_state, dds::profiles::joint_state(timing));
    const auto match_end = Clock::now() + 10s;
    while (writer->status().matched_readers == 0 && Clock::now() < match_end) std::this_thread::sleep_for(5ms);
    ASSERT_EQ(writer->status().matched_readers, 1);

    wire::JointState s;
    const int samples = static_cast<int>(0.5 / period_s);
    auto tick = Clock::now();
    for (int k = 0; k < samples; ++k) {
      tick += timing.period;
      std::this_thread::sleep_until(tick);
      s.sequence_number = static_cast<std::uint64_t>(k);
      writer->write(s);
      while (reader->take(s)) {
      }
    }
    const std::uint64_t offered = writer->status().offered_deadline_missed;
    const std::uint64_t requested = reader->status().requested_deadline_missed;
    // Generous: a stall of this thread counts about one miss per millisecond of it (Fast DDS
    // re-arms every whole millisecond), and under ctest -j2 a fresh-clone CI run counted 56 in
    // these 0.5 s. The loop counted 7,700-8,300.
    EXPECT_LE(offered, 500U) << vendor_name(vendor) << " at " << period_s * 1e3 << " ms";
    EXPECT_LE(requested, 500U) << vendor_name(vendor) << " at " << period_s * 1e3 << " ms";
    std::printf("%s, period %.1f ms, deadline %.1f ms: %d samples, missed offered %llu requested %llu\n",
                vendor_name(vendor).c_str(), period_s * 1e3, static_cast<double>(deadline.count()) * 1e-6, samples,
                static_cast<unsigned long long>(offered), static_cast<unsigned long long>(requested));
  }
}

INSTANTIATE_TEST_SUITE_P(Vendors, RealtimeLoopDeadline, ::testing::Values(Vendor::fastdds, Vendor::cyclonedds),
                         [](const ::testing::TestParamInfo<Vendor>& info) { return vendor_name(info.param); });

}  // namespace
}  // namespace hil::test
