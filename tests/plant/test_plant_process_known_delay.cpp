// Real-time late-command accounting with a known delay: the real plant (SPIDER4, 2.5 kHz) against
// the real controller (hil-controller --delay-answer), which sleeps 5 periods before answering
// chosen joint states. Each such step must hold the previous command (applied_answer and
// applied_command of the step before), be counted late once (no more, no less), and the late
// answer must never be applied. On a quiet machine nothing else is late, so without the injected
// delay the accounting would go unexercised (issue 16).

#include "plant_process_support.hpp"

#include <sched.h>

#include <cstdio>
#include <map>
#include <regex>
#include <set>

namespace hil::plant::test {
namespace {

constexpr int kDomain = 71;
constexpr int kFifoPriority = 20;  // as the launcher's real-time runs

// A bench process (plant or controller), its stderr in a file shown when the test fails.
struct BenchProcess {
  std::string log_file;
  std::unique_ptr<supervisor::Subprocess> process;

  BenchProcess(const std::string& tag, const std::vector<std::string>& argv, int fifo_priority) {
    log_file = ::testing::TempDir() + "hil_known_delay_" + tag + "_" + std::to_string(kDomain) + ".log";
    std::remove(log_file.c_str());
    supervisor::Subprocess::Options options;
    options.env = {"HIL_DOMAIN_ID=" + std::to_string(kDomain)};
    options.stderr_file = log_file;
    options.fifo_priority = fifo_priority;
    process = std::make_unique<supervisor::Subprocess>(argv, options);
  }
  [[nodiscard]] std::string log() const { return read_text_file(log_file); }
};

TEST(PlantProcess, RealtimeAnswersDelayedPastThePeriodAreHeldAndCountedLateOnce) {
  ReferenceConfig config;
  config.robot = "spider4";
  const PlantSimulator reference = config.simulator();
  const double period = reference.period_s();  // 0.4 ms
  const double duration = 2.0;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / period));
  // Spread out (0.4 s apart) so that each delay is isolated: the plant is back to fresh answers
  // long before the next one.
  const std::vector<std::uint64_t> chosen{1000, 2000, 3000, 4000};
  // 5 periods: well past the period, so the answer misses its tick even if the plant's own wake-up
  // is a few periods late; far below the watchdog (set to 250 periods below).
  const auto delay_us = static_cast<long long>(std::llround(5 * period * 1e6));

  // SCHED_FIFO, where this process may, for the plant, the controller and this test (its DDS
  // threads inherit it): a reader of ours that lags loses joint states (KEEP_LAST in real time).
  const bool fifo = supervisor::probe_scheduling(kFifoPriority, false, {}).fifo.empty();
  sched_param param{};
  param.sched_priority = kFifoPriority;
  const bool test_fifo = fifo && sched_setscheduler(0, SCHED_FIFO, &param) == 0;

  std::vector<std::string> plant_argv{HIL_PLANT_BINARY, "--dds", "fastdds", "--domain", std::to_string(kDomain),
                                      "--name", "plant", "--log-level", "info"};
  for (const auto& a : config.plant_args()) plant_argv.push_back(a);
  // The watchdog is not under test: 250 periods (0.1 s) so that a stall of this shared machine
  // does not latch a safe stop, which would hold without counting late.
  plant_argv.insert(plant_argv.end(), {"--timing", "realtime", "--watchdog-periods", "250"});
  if (fifo) plant_argv.insert(plant_argv.end(), {"--rt-priority", std::to_string(kFifoPriority)});
  BenchProcess plant("plant", plant_argv, fifo ? kFifoPriority : 0);

  std::vector<std::string> ctl_argv{HIL_CONTROLLER_BINARY, "--robot", "spider4", "--law", "pid", "--strength", "10",
                                    "--timing", "realtime", "--dds", "fastdds", "--domain",
                                    std::to_string(kDomain), "--name", "ctl", "--log-level", "info"};
  for (const auto k : chosen) {
    ctl_argv.insert(ctl_argv.end(), {"--delay-answer", std::to_string(k) + ":" + std::to_string(delay_us)});
  }
  if (fifo) ctl_argv.insert(ctl_argv.end(), {"--lock-memory"});
  BenchProcess controller("controller", ctl_argv, fifo ? kFifoPriority : 0);

  TestSide side(Vendor::fastdds, kDomain, dds::loop_timing("realtime", period, 1.0));
  // The controller needs a trajectory: one sample, the plant's start pose (home) held for the
  // whole run (after a plan's last sample the controller holds it).
  auto trajectory = side.participant->create_writer(dds::topics::trajectory, dds::profiles::trajectory());
  {
    const auto robot = hil::robots::make_robot("spider4");
    const auto& info = robot->info();
    wire::TrajectoryChunk chunk;
    chunk.step = period;
    chunk.first_sample = 0;
    chunk.last = true;
    chunk.plan_id = "known-delay";
    wire::TrajectorySample s;
    hil::robots::ActuatorVector q;
    robot->inverse_kinematics(info.home, q);
    s.q = q;
    s.qd = wire::ActuatorValues::Zero(info.actuators);
    s.qdd = s.qd;
    s.pose = info.home;
    s.pose_velocity = wire::PoseValues::Zero(info.dof);
    s.pose_acceleration = s.pose_velocity;
    chunk.samples.push_back(s);
    trajectory->write(chunk);  // transient-local: the controller gets it whenever it matches
  }
  auto controller_status = side.participant->create_reader(dds::topics::node_status, dds::profiles::node_status());
  std::optional<wire::NodeStatus> ctl;
  auto poll_controller = [&] {
    wire::NodeStatus s;
    while (controller_status->take(s)) {
      if (s.node == "ctl") ctl = s;
    }
  };
  const auto ready_by = Clock::now() + 30s;
  while (Clock::now() < ready_by && !(ctl && ctl->state == wire::NodeState::ready)) {
    poll_controller();
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(ctl && ctl->state == wire::NodeState::ready) << controller.log();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  RunRecord rec;
  std::map<std::uint64_t, wire::JointState> seen;
  const auto started = Clock::now();
  side.send(wire::RunCommandKind::start, duration);
  const auto end = started + 60s;
  wire::JointState js;
  while ((rec.truths.size() < steps || seen.size() < steps) && Clock::now() < end) {
    bool any = drain_truths(side, rec);
    while (side.joint_states->take(js)) {
      if (js.sequence_number != wire::kNoStep) seen[js.sequence_number] = js;
      any = true;
    }
    if (!any) side.joint_states->wait(1ms);
    if (rec.truths.size() >= steps && Clock::now() - started > std::chrono::duration<double>(duration + 2.0)) break;
  }
  const bool done =
      side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s);
  const double wall = std::chrono::duration<double>(Clock::now() - started).count();
  // The controller's status with its final "delayed" count (published about every 100 ms).
  std::this_thread::sleep_for(300ms);
  poll_controller();
  if (test_fifo) {
    sched_param other{};
    sched_setscheduler(0, SCHED_OTHER, &other);
  }
  ASSERT_TRUE(done) << plant.log();
  ASSERT_EQ(rec.truths.size(), steps) << plant.log();
  for (std::uint64_t k = 0; k < steps; ++k) ASSERT_EQ(rec.truths[k].sequence_number, k);

  const auto& s = *side.last_status;
  std::smatch m;
  const std::regex stale_re(R"(stale (\d+))");
  ASSERT_TRUE(std::regex_search(s.message, m, stale_re)) << s.message;
  const auto stale = std::stoull(m[1]);

  // Held steps of the record, while running (a safe-stopped step holds without being late).
  std::uint64_t held_running = 0, safe_stopped = 0;
  for (std::uint64_t k = 1; k < steps; ++k) {
    const auto f = rec.truths[k].flags;
    if (f & wire::kFlagSafeStop) ++safe_stopped;
    if ((f & wire::kFlagCommandHeld) && !(f & wire::kFlagSafeStop)) ++held_running;
  }

  // The chosen steps, exactly.
  std::uint64_t chosen_in_time_before = 0, held_after_chosen = 0;
  const std::set<std::uint64_t> chosen_set(chosen.begin(), chosen.end());
  std::set<std::uint64_t> window;  // steps held in the run of holds that each delay started
  for (const auto k : chosen) {
    SCOPED_TRACE("delayed joint state " + std::to_string(k));
    const auto& before = rec.truths[k];
    const auto& over = rec.truths[k + 1];  // what was applied over k -> k+1
    EXPECT_TRUE(over.flags & wire::kFlagCommandHeld) << "the answer to " << k << " came in time";
    EXPECT_EQ(max_abs_diff(over.applied_command, before.applied_command), 0.0)
        << "the command applied over the delayed step is not the held one";
    ASSERT_TRUE(seen.count(k) && seen.count(k + 1)) << "the test's reader lost joint state " << k << " or " << k + 1;
    EXPECT_TRUE(seen[k + 1].flags & wire::kFlagCommandHeld);
    EXPECT_EQ(seen[k + 1].applied_answer, seen[k].applied_answer) << "applied_answer is not the previous step's";
    EXPECT_EQ(max_abs_diff(seen[k + 1].applied_command, seen[k].applied_command), 0.0);
    if (seen[k].applied_answer + 1 == k && !(seen[k].flags & wire::kFlagCommandHeld)) ++chosen_in_time_before;
    std::uint64_t run = 0;
    for (std::uint64_t j = k + 1; j < steps && (rec.truths[j].flags & wire::kFlagCommandHeld); ++j, ++run) {
      window.insert(j);
    }
    std::printf("delayed joint state %llu: %llu steps held from it\n", static_cast<unsigned long long>(k),
                static_cast<unsigned long long>(run));
  }
  held_after_chosen = window.size();
  // The late answer is never applied: in real time an answer counts only at the tick after its
  // state, and a delayed one arrives after it.
  for (const auto& [k, state] : seen) {
    if (k > 0 && chosen_set.count(state.applied_answer) && !(state.flags & wire::kFlagCommandHeld)) {
      ADD_FAILURE() << "joint state " << k << " applied the late answer to " << state.applied_answer;
    }
  }

  std::printf(
      "known delay: %llu steps in %.2f s wall (FIFO %s); %zu delays of %lld us: %zu of %zu delayed steps held; "
      "%llu held in their runs of holds; late %u, held while running %llu, stale %llu; other held steps %llu; "
      "joint states seen %zu; previous step in time before %llu of the delayed ones\n",
      static_cast<unsigned long long>(steps), wall, fifo ? "yes" : "no", chosen.size(), delay_us,
      static_cast<std::size_t>(std::count_if(chosen.begin(), chosen.end(),
                                             [&](std::uint64_t k) { return rec.truths[k + 1].flags & wire::kFlagCommandHeld; })),
      chosen.size(), static_cast<unsigned long long>(held_after_chosen), s.late_commands,
      static_cast<unsigned long long>(held_running), static_cast<unsigned long long>(stale),
      static_cast<unsigned long long>(held_running - std::min(held_running, held_after_chosen)), seen.size(),
      static_cast<unsigned long long>(chosen_in_time_before));

  // Counted late exactly once: every held step of the record is one late count and nothing else
  // is. The record shows what was applied up to state steps-1; the plant's last tick (over
  // steps-1 -> steps, no state published) may be late too, hence the one extra allowed.
  EXPECT_EQ(safe_stopped, 0U) << plant.log();
  EXPECT_GE(s.late_commands, held_running);
  EXPECT_LE(s.late_commands, held_running + 1) << "late steps counted more than once";
  EXPECT_GE(held_running, chosen.size());
  // Each delayed answer reaches the plant after its tick and is discarded as stale. Other steps
  // may be late and stale too (2 shared cores, other builds beside): only a lower bound here.
  EXPECT_GE(stale, chosen.size()) << s.message;
  // Elsewhere, generous: a loaded machine may make any share of the other steps late.
  EXPECT_LE(s.late_commands, steps);

  // The delays happened where asked, once each.
  const std::string ctl_log = controller.log();
  for (const auto k : chosen) {
    EXPECT_NE(ctl_log.find("--delay-answer: answer to joint state " + std::to_string(k) + " published"),
              std::string::npos)
        << ctl_log;
  }
  ASSERT_TRUE(ctl);
  EXPECT_NE(ctl->message.find("delayed " + std::to_string(chosen.size())), std::string::npos) << ctl->message;
}

struct BadDelay {
  std::string value;
  std::string says;  // part of the error
};

TEST(ControllerProcess, MalformedDelayAnswerValuesAreRefusedNamingTheOption) {
  const std::vector<BadDelay> cases{
      {"100", "expected K:MICROSECONDS"},
      {"100:", "delay ''"},
      {":500", "sequence number ''"},
      {"-1:500", "sequence number '-1'"},
      {"10:0", "delay '0'"},
      {"10:-5", "delay '-5'"},
      {"10:1.5", "delay '1.5'"},
      {"10:20000000", "delay '20000000'"},
      {"1:2:3", "expected K:MICROSECONDS"},
  };
  int index = 0;
  auto run = [&](const std::vector<std::string>& delay_args, const std::string& says) {
    const std::string log = ::testing::TempDir() + "hil_ctl_delay_cli_" + std::to_string(index++) + ".log";
    std::vector<std::string> argv{HIL_CONTROLLER_BINARY, "--robot", "spider4", "--law", "pid", "--domain", "72"};
    argv.insert(argv.end(), delay_args.begin(), delay_args.end());
    supervisor::Subprocess::Options options;
    options.stderr_file = log;
    options.env = {"HIL_DOMAIN_ID=72"};
    supervisor::Subprocess p(argv, options);
    const auto rc = p.wait(20s);
    ASSERT_TRUE(rc.has_value()) << says << ": the controller did not exit";
    EXPECT_EQ(*rc, 2) << says;
    const std::string text = read_text_file(log) + p.transcript();
    EXPECT_NE(text.find("--delay-answer"), std::string::npos) << text;
    EXPECT_NE(text.find(says), std::string::npos) << "error does not say " << says << ":\n" << text;
  };
  // --delay-answer=VALUE: CLI11 would read a separate "-1:500" as an option of its own.
  for (const auto& c : cases) run({"--delay-answer=" + c.value}, c.says);
  run({"--delay-answer", "7:100", "--delay-answer", "7:200"}, "joint state 7 is given twice");
}

}  // namespace
}  // namespace hil::plant::test
