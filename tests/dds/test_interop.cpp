// Every message type crosses between separate processes, in each vendor and across vendors,
// and arrives equal field by field.

#include "dds_test_support.hpp"
#include "samples.hpp"

#include <chrono>
#include <csignal>
#include <thread>

namespace hil::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using Pair = VendorPair;

constexpr int kSamplesPerType = 2;
constexpr std::uint64_t kSeed = 20261213;

template <class T>
std::string receive_and_compare(dds::Reader<T>& reader, const char* type_name) {
  const auto end = Clock::now() + 20s;
  for (int k = 0; k < kSamplesPerType;) {
    T got;
    if (reader.take(got)) {
      T expected;
      make(expected, kSeed, k);
      const std::string d = diff(expected, got);
      if (!d.empty()) return std::string(type_name) + " sample " + std::to_string(k) + ": " + d;
      ++k;
      continue;
    }
    if (Clock::now() > end) return std::string(type_name) + ": only " + std::to_string(k) + " samples arrived";
    reader.wait(100ms);
  }
  if (reader.status().requested_incompatible_qos != 0) return std::string(type_name) + ": incompatible QoS reported";
  return {};
}

class Interop : public ::testing::TestWithParam<Pair> {};

TEST_P(Interop, EveryTypeArrivesFieldForField) {
  const Pair pair = GetParam();
  const int domain = test_domain(10, static_cast<int>(pair.writer) * 2 + static_cast<int>(pair.reader));
  auto participant = dds::Participant::create(pair.reader, {domain, "interop-reader"});
  ASSERT_EQ(participant->config_source(), dds::ConfigSource::loopback_default);

  auto js = participant->create_reader(dds::topics::joint_state, interop_qos());
  auto pt = participant->create_reader(dds::topics::plant_truth, interop_qos());
  auto tc = participant->create_reader(dds::topics::torque_command, interop_qos());
  auto tr = participant->create_reader(dds::topics::trajectory, interop_qos());
  auto cw = participant->create_reader(dds::topics::contact_wrench, interop_qos());
  auto rc = participant->create_reader(dds::topics::run_control, interop_qos());
  auto ns = participant->create_reader(dds::topics::node_status, interop_qos());

  auto probe = start_probe(pair.writer, domain,
                           {"write-all", "--seed", std::to_string(kSeed), "--count", std::to_string(kSamplesPerType),
                            "--linger-ms", "15000"});

  EXPECT_EQ(receive_and_compare(*js, "JointState"), "");
  EXPECT_EQ(receive_and_compare(*pt, "PlantTruth"), "");
  EXPECT_EQ(receive_and_compare(*tc, "TorqueCommand"), "");
  EXPECT_EQ(receive_and_compare(*tr, "TrajectoryChunk"), "");
  EXPECT_EQ(receive_and_compare(*cw, "ContactWrench"), "");
  EXPECT_EQ(receive_and_compare(*rc, "RunControl"), "");
  EXPECT_EQ(receive_and_compare(*ns, "NodeStatus"), "");

  const auto written = probe.wait_for_line("WRITTEN", 20s);
  ASSERT_TRUE(written.has_value()) << probe.transcript();
  EXPECT_NE(written->find("ok=1"), std::string::npos) << *written;
  EXPECT_NE(written->find("refused_overlong=1"), std::string::npos) << *written;

  // The over-long command must not have arrived in any form.
  wire::TorqueCommand extra;
  std::this_thread::sleep_for(200ms);
  EXPECT_FALSE(tc->take(extra)) << "unexpected extra command from " << extra.controller_id;

  // Everything arrived and was checked; the probe lingers for retransmissions, so end it here.
  probe.signal(SIGTERM);
  EXPECT_TRUE(probe.wait(10s).has_value()) << "probe did not exit";
}

INSTANTIATE_TEST_SUITE_P(Vendors, Interop,
                         ::testing::ValuesIn(kVendorPairs),
                         pair_name);

}  // namespace
}  // namespace hil::test
