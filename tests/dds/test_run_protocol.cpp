// The run protocol's one owner (dds/run_protocol.hpp), over real DDS on both vendors: which
// commands reach a process's verbs, checked, once each, and that a shutdown ends it.
#include "hil/dds/run_protocol.hpp"

#include "dds_test_support.hpp"
#include "hil/dds/qos.hpp"
#include "hil/dds/topics.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

namespace hil::test {
namespace {

using namespace std::chrono_literals;

struct Recorder final : dds::RunComponent {
  std::vector<std::string> calls;
  void start(double duration_s) override { calls.push_back("start " + std::to_string(duration_s)); }
  void stop() override { calls.emplace_back("stop"); }
  void rearm() override { calls.emplace_back("rearm"); }
  void set_strength(std::uint32_t s, bool swap) override { calls.push_back((swap ? "swap " : "strength ") + std::to_string(s)); }
  void timed_swap(const std::string& to, std::uint32_t s, double at_s) override {
    calls.push_back(std::string("timed swap to ").append(to).append(" ").append(std::to_string(s)).append(" at ").append(
        std::to_string(at_s)));
  }
  void swap_request(const wire::RunControl& c) override { calls.push_back("swap request " + c.argument); }
  void retire_request(const wire::RunControl& c) override { calls.push_back("retire request " + c.argument); }
  void shutdown() override { calls.emplace_back("shutdown"); }
};

wire::RunControl command(std::uint64_t id, wire::RunCommandKind kind, std::string target, double value,
                         std::string argument = {}, double at_time_s = 0.0) {
  wire::RunControl c;
  c.id = id;
  c.command = kind;
  c.target = std::move(target);
  c.value = value;
  c.argument = std::move(argument);
  c.at_time_s = at_time_s;
  return c;
}

// Sends `commands` to a node of `role` named "proto" and polls its protocol until it says to
// leave (or 10 s); returns the verbs called, in order.
std::vector<std::string> serve(dds::Vendor vendor, int domain, wire::NodeRole role,
                               const std::vector<wire::RunControl>& commands, bool& left) {
  dds::NodeOptions o;
  o.vendor = vendor_name(vendor);
  o.domain_id = domain;
  o.name = "proto";
  dds::Node node(o, role);
  Recorder verbs;
  dds::RunProtocol protocol(node, verbs);
  auto tool = dds::Participant::create(vendor, {domain, "proto-tool"});
  auto writer = tool->create_writer(dds::topics::run_control, dds::profiles::run_control());
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (writer->status().matched_readers < 1 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(10ms);
  EXPECT_GE(writer->status().matched_readers, 1) << "the node's run-control reader never matched";
  for (const auto& c : commands) EXPECT_TRUE(writer->write(c));
  left = false;
  while (std::chrono::steady_clock::now() < end) {
    if (!protocol.poll()) {
      left = true;
      break;
    }
    std::this_thread::sleep_for(10ms);
  }
  return verbs.calls;
}

class RunProtocolOver : public ::testing::TestWithParam<dds::Vendor> {};

TEST_P(RunProtocolOver, AControllerGetsEachCommandOnceCheckedAndLeavesOnShutdown) {
  using K = wire::RunCommandKind;
  const std::vector<wire::RunControl> sent{
      command(1, K::swap, "someone-else", 50),    // addressed to another node
      command(2, K::swap, "proto", 30),
      command(2, K::swap, "proto", 30),           // said again until acted on: acted on once
      command(3, K::set_strength, "proto", -5),   // not a strength
      command(4, K::set_strength, "", 40),        // a strength names its node
      command(14, K::swap, "", 60, "ctl-x", 4.5),  // timed, to everyone: ctl-x takes the step at 4.5 s
      command(15, K::swap, "", 70, "ctl-x", -1),   // not a simulated time
      command(16, K::swap, "", 70, "ctl-x", std::nan("")),
      command(17, K::swap, "", 70, "", 3.0),       // names no controller
      command(18, K::swap, "", 70, "ctl-x", 0.0),  // not timed, and addressed to nobody
      command(5, K::start, "", std::nan("")),     // not a duration
      command(6, K::start, "", 2.5),
      command(7, K::rearm, "", 0),
      command(8, K::retire, "proto", 0, "x"),     // a request for the supervisor
      command(9, K::shutdown, "", 0),
      command(10, K::stop, "", 0),                // after the shutdown: never handed over
  };
  bool left = false;
  const auto calls = serve(GetParam(), 16 + static_cast<int>(GetParam()), wire::NodeRole::controller, sent, left);
  EXPECT_TRUE(left);
  EXPECT_EQ(calls, (std::vector<std::string>{"swap 30", "timed swap to ctl-x 60 at " + std::to_string(4.5),
                                             "start " + std::to_string(2.5), "rearm", "retire request x", "shutdown"}));
}

TEST_P(RunProtocolOver, ASupervisorGetsTheToolsRequests) {
  using K = wire::RunCommandKind;
  const std::vector<wire::RunControl> sent{
      command(11, K::swap, "proto", 0, "ctl-b"),
      command(12, K::set_strength, "proto", 7),  // a supervisor has no strength
      command(13, K::shutdown, "proto", 0),
  };
  bool left = false;
  const auto calls = serve(GetParam(), 18 + static_cast<int>(GetParam()), wire::NodeRole::supervisor, sent, left);
  EXPECT_TRUE(left);
  EXPECT_EQ(calls, (std::vector<std::string>{"swap request ctl-b", "shutdown"}));
}

INSTANTIATE_TEST_SUITE_P(Vendors, RunProtocolOver, ::testing::ValuesIn(kVendors),
                         [](const auto& info) { return std::string(vendor_name(info.param)); });

}  // namespace
}  // namespace hil::test
