// A separate process for the DDS tests: writes known samples with the vendor it is told to
// use, so a test process reading with the other vendor can check what arrives.

#include "hil/dds/participant.hpp"
#include "samples.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

template <class W>
bool wait_matched(W& writer, std::chrono::milliseconds timeout, int at_least = 1) {
  const auto end = Clock::now() + timeout;
  while (writer.status().matched_readers < at_least) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

void say(const std::string& line) {
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

template <class T>
struct TypedWriter {
  std::unique_ptr<dds::Writer<T>> writer;
};

int write_all(dds::Participant& p, std::uint64_t seed, int count, int linger_ms) {
  auto js = p.create_writer(dds::topics::joint_state, test::interop_qos());
  auto pt = p.create_writer(dds::topics::plant_truth, test::interop_qos());
  auto tc = p.create_writer(dds::topics::torque_command, test::interop_qos());
  auto tr = p.create_writer(dds::topics::trajectory, test::interop_qos());
  auto cw = p.create_writer(dds::topics::contact_wrench, test::interop_qos());
  auto rc = p.create_writer(dds::topics::run_control, test::interop_qos());
  auto ns = p.create_writer(dds::topics::node_status, test::interop_qos());
  const auto timeout = 20s;
  if (!(wait_matched(*js, timeout) && wait_matched(*pt, timeout) && wait_matched(*tc, timeout) &&
        wait_matched(*tr, timeout) && wait_matched(*cw, timeout) && wait_matched(*rc, timeout) &&
        wait_matched(*ns, timeout))) {
    say("ERROR no reader matched within 20 s");
    return 2;
  }
  say("MATCHED");
  bool ok = true;
  for (int k = 0; k < count; ++k) {
    wire::JointState a; test::make(a, seed, k); ok &= js->write(a);
    wire::PlantTruth b; test::make(b, seed, k); ok &= pt->write(b);
    wire::TorqueCommand c; test::make(c, seed, k); ok &= tc->write(c);
    wire::TrajectoryChunk d; test::make(d, seed, k); ok &= tr->write(d);
    wire::ContactWrench e; test::make(e, seed, k); ok &= cw->write(e);
    wire::RunControl f; test::make(f, seed, k); ok &= rc->write(f);
    wire::NodeStatus g; test::make(g, seed, k); ok &= ns->write(g);
  }
  // A string one past its bound must be refused, not truncated.
  wire::TorqueCommand too_long; test::make(too_long, seed, 0);
  too_long.controller_id.push_back('x');
  const bool refused = !tc->write(too_long);
  say(std::string("WRITTEN ok=") + (ok ? "1" : "0") + " refused_overlong=" + (refused ? "1" : "0"));
  // Stay until the reader has gone, so reliable retransmissions can complete.
  const auto end = Clock::now() + std::chrono::milliseconds(linger_ms);
  while (Clock::now() < end && js->status().matched_readers > 0) std::this_thread::sleep_for(10ms);
  return ok && refused ? 0 : 1;
}

int write_joint_state(dds::Participant& p, int period_ms, int burst_ms, int silence_ms, int deadline_ms) {
  dds::QosProfile q;
  q.reliability = dds::Reliability::reliable;
  q.history = dds::History::keep_last;
  q.depth = 8;
  q.deadline = std::chrono::milliseconds(deadline_ms);
  auto writer = p.create_writer(dds::topics::joint_state, q);
  if (!wait_matched(*writer, 20s)) {
    say("ERROR no reader matched");
    return 2;
  }
  say("MATCHED");
  wire::JointState s;
  s.positions.setZero(6);
  s.applied_command.setZero(6);
  const auto start = Clock::now();
  auto next = start;
  while (Clock::now() - start < std::chrono::milliseconds(burst_ms)) {
    ++s.sequence_number;
    writer->write(s);
    next += std::chrono::milliseconds(period_ms);
    std::this_thread::sleep_until(next);
  }
  s.flags = wire::kFlagSafeStop;  // marks the last sample of the burst
  writer->write(s);
  say("BURST_DONE offered_deadline_missed=" + std::to_string(writer->status().offered_deadline_missed));
  std::this_thread::sleep_for(std::chrono::milliseconds(silence_ms));
  say("SILENCE_DONE offered_deadline_missed=" + std::to_string(writer->status().offered_deadline_missed));
  return 0;
}

struct CommandOptions {
  std::string id = "probe";
  int strength = 10;
  int period_ms = 2;
  int slack_ms = 100;
  int duration_ms = 0;
  int raise_after_ms = 0;
  int raise_to = 0;
  int lease_ms = 50;
  int pause_after_ms = 0;  // stop writing (but stay alive) once, for pause_ms
  int pause_ms = 0;
};

int write_command(dds::Participant& p, const CommandOptions& o) {
  const std::string& id = o.id;
  const int strength = o.strength, period_ms = o.period_ms, duration_ms = o.duration_ms;
  const int raise_after_ms = o.raise_after_ms, raise_to = o.raise_to, lease_ms = o.lease_ms;
  dds::LoopTiming timing;
  timing.period = std::chrono::milliseconds(period_ms);
  timing.deadline_slack = std::chrono::milliseconds(o.slack_ms);
  timing.liveliness_lease = std::chrono::milliseconds(lease_ms);
  auto writer = p.create_writer(dds::topics::torque_command, dds::profiles::torque_command(timing));
  if (!wait_matched(*writer, 20s)) {
    say("ERROR no reader matched");
    return 2;
  }
  say("MATCHED");
  wire::TorqueCommand c;
  c.controller_id = id;
  c.law = "probe";
  c.strength = static_cast<std::uint32_t>(strength);
  c.forces.setZero(6);
  const auto start = Clock::now();
  auto next = start;
  bool raised = false;
  bool paused = false;
  while (duration_ms <= 0 || Clock::now() - start < std::chrono::milliseconds(duration_ms)) {
    if (!raised && raise_after_ms > 0 && Clock::now() - start >= std::chrono::milliseconds(raise_after_ms)) {
      c.strength = static_cast<std::uint32_t>(raise_to);
      raised = true;
      say("RAISED");
    }
    if (!paused && o.pause_after_ms > 0 && Clock::now() - start >= std::chrono::milliseconds(o.pause_after_ms)) {
      paused = true;
      say("PAUSED");
      const auto resume = Clock::now() + std::chrono::milliseconds(o.pause_ms);
      while (Clock::now() < resume) {  // late, but alive: liveliness is asserted, nothing is written
        writer->assert_liveliness();
        std::this_thread::sleep_for(std::chrono::milliseconds(std::max(1, lease_ms / 5)));
      }
      next = Clock::now();
      say("RESUMED");
    }
    ++c.answers_sequence;
    writer->write(c);
    next += std::chrono::milliseconds(period_ms);
    std::this_thread::sleep_until(next);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"DDS probe for the bench's tests"};
  std::string vendor = "fastdds";
  app.add_option("--dds", vendor, "fastdds or cyclonedds");
  app.require_subcommand(1);

  std::uint64_t seed = 1;
  int count = 2;
  int linger_ms = 10000;
  auto* all = app.add_subcommand("write-all", "write every message type");
  all->add_option("--seed", seed);
  all->add_option("--count", count);
  all->add_option("--linger-ms", linger_ms);

  int period_ms = 10, burst_ms = 500, silence_ms = 500, deadline_ms = 50;
  auto* js = app.add_subcommand("write-joint-state", "periodic joint states, then silence");
  js->add_option("--period-ms", period_ms);
  js->add_option("--burst-ms", burst_ms);
  js->add_option("--silence-ms", silence_ms);
  js->add_option("--deadline-ms", deadline_ms);

  CommandOptions co;
  auto* cmd = app.add_subcommand("write-command", "periodic torque commands carrying a strength");
  cmd->add_option("--id", co.id);
  cmd->add_option("--strength", co.strength);
  cmd->add_option("--period-ms", co.period_ms);
  cmd->add_option("--slack-ms", co.slack_ms, "deadline = period + slack");
  cmd->add_option("--duration-ms", co.duration_ms, "0: until killed");
  cmd->add_option("--raise-after-ms", co.raise_after_ms);
  cmd->add_option("--raise-to", co.raise_to);
  cmd->add_option("--lease-ms", co.lease_ms);
  cmd->add_option("--pause-after-ms", co.pause_after_ms);
  cmd->add_option("--pause-ms", co.pause_ms);

  CLI11_PARSE(app, argc, argv);
  try {
    auto participant = dds::Participant::create(dds::parse_vendor(vendor), {dds::default_domain_id(), "hil-probe"});
    if (*all) return write_all(*participant, seed, count, linger_ms);
    if (*js) return write_joint_state(*participant, period_ms, burst_ms, silence_ms, deadline_ms);
    if (*cmd) return write_command(*participant, co);
  } catch (const std::exception& e) {
    spdlog::error("probe: {}", e.what());
    return 3;
  }
  return 0;
}
