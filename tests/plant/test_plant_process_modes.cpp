// The plant process in real time (wall-clock ticks at the robot's period), lockstep runs with a
// contact-wrench schedule that arrives while the plant runs (--wait-wrench-horizon keeps them
// deterministic), and its command-line errors.

#include "plant_process_support.hpp"

#include <atomic>
#include <cstdlib>
#include <regex>

namespace hil::plant::test {
namespace {

TEST(PlantProcess, RealtimeRunAtTheRobotPeriodCompletesAndReportsLateCommandsAndJitter) {
  constexpr int kDomain = 68;
  ReferenceConfig config;
  const PlantSimulator reference = config.simulator();
  const double period = reference.period_s();
  const double duration = 1.0;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / period));

  auto args = config.plant_args();
  // 25 silent periods (5 ms) before the safe stop: this is about the loop, and a shared
  // two-core machine stalls a process for a millisecond now and then.
  args.insert(args.end(), {"--timing", "realtime", "--watchdog-periods", "25"});
  // HIL_PLANT_RT_PRIORITY: try the loop on SCHED_FIFO (a measurement aid; the test passes without).
  if (const char* prio = std::getenv("HIL_PLANT_RT_PRIORITY")) args.insert(args.end(), {"--rt-priority", prio});
  PlantProcess plant(Vendor::fastdds, kDomain, args, "realtime");
  TestSide side(Vendor::fastdds, kDomain, dds::loop_timing("realtime", period, 1.0));
  auto writer = side.command_writer();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  std::atomic<bool> finished{false};
  std::vector<wire::JointState> seen;
  seen.reserve(steps);
  std::thread controller([&] {
    TestPd pd("arrow", 0.25);
    auto last_assert = Clock::now();
    wire::JointState js, newest;
    while (!finished.load()) {
      bool got = false;
      while (side.joint_states->take(js)) {
        if (js.sequence_number == wire::kNoStep) continue;
        seen.push_back(js);
        newest = js;
        got = true;
      }
      if (got) writer->write(make_command(newest.sequence_number, "rt-ctl", 10, pd.command(newest.positions, newest.sim_time)));
      if (Clock::now() - last_assert > 20ms) {
        writer->assert_liveliness();
        last_assert = Clock::now();
      }
      side.joint_states->wait(1ms);
    }
  });

  RunRecord rec;
  const auto started = Clock::now();
  side.send(wire::RunCommandKind::start, duration);
  const auto end = started + 30s;
  while (rec.truths.size() < steps && Clock::now() < end) {
    if (!drain_truths(side, rec)) side.truths->wait(5ms);
  }
  const bool done =
      side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s);
  const double wall = std::chrono::duration<double>(Clock::now() - started).count();
  finished = true;
  controller.join();
  ASSERT_TRUE(done) << plant.log();
  ASSERT_EQ(rec.truths.size(), steps) << plant.log();
  for (std::uint64_t k = 0; k < steps; ++k) ASSERT_EQ(rec.truths[k].sequence_number, k);

  std::uint64_t in_time = 0;
  for (const auto& js : seen) {
    if (js.sequence_number > 0 && js.applied_answer + 1 == js.sequence_number && !(js.flags & wire::kFlagCommandHeld)) {
      ++in_time;
    }
  }
  const auto& s = *side.last_status;
  std::printf("realtime %llu steps in %.3f s wall; answered in time %llu, late %u; %s\n",
              static_cast<unsigned long long>(steps), wall, static_cast<unsigned long long>(in_time), s.late_commands,
              s.message.c_str());
  EXPECT_EQ(s.samples, steps);
  EXPECT_GE(wall, duration - 2 * period) << "a realtime run cannot be faster than the wall clock";
  EXPECT_LE(s.late_commands, steps);
  // How many answers are in time depends on the machine's load (none, on a saturated two-core
  // machine); that every miss is counted does not.
  // A step latched by the watchdog holds without being late; the step that tripped it was both.
  std::uint64_t held_running = 0, held_any = 0;
  for (std::uint64_t k = 1; k < steps; ++k) {
    const auto f = rec.truths[k].flags;
    if (!(f & wire::kFlagCommandHeld)) continue;
    ++held_any;
    if (!(f & wire::kFlagSafeStop)) ++held_running;
  }
  EXPECT_LE(held_running, s.late_commands) << "every step that held its command while running is counted late";
  EXPECT_LE(s.late_commands, held_any) << "no step is counted late that applied a command";
  const std::regex jitter(R"(overruns (\d+), jitter p50 ([0-9.]+) us p99 ([0-9.]+) us max ([0-9.]+) us)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(s.message, m, jitter)) << s.message;
  const double p50 = std::stod(m[2]), p99 = std::stod(m[3]), max = std::stod(m[4]);
  EXPECT_LE(p50, p99);
  EXPECT_LE(p99, max);
  EXPECT_LT(p50, 5000.0) << "the median tick is more than 5 ms late";
  EXPECT_NE(plant.log().find("jitter p50"), std::string::npos);
}

TEST(PlantProcess, WaitsForTheWrenchHorizonSoLockstepRunsWithDisturbancesAreDeterministic) {
  constexpr int kDomain = 69;
  ReferenceConfig config;
  config.seed = 11;
  const PlantSimulator reference = config.simulator();
  const double period = reference.period_s();
  const double duration = 0.3;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / period));

  auto args = config.plant_args();
  args.insert(args.end(), {"--timing", "lockstep", "--step-timeout", "2", "--wait-wrench-horizon"});
  PlantProcess plant(Vendor::cyclonedds, kDomain, args, "horizon");
  TestSide side(Vendor::cyclonedds, kDomain, dds::loop_timing("lockstep", period, 2.0));
  auto writer = side.command_writer();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  auto segment = [&](std::uint64_t id, double at, double length, double fx, double fz, const std::string& source) {
    wire::ContactWrench w;
    w.id = id;
    w.apply_time = at;
    w.duration = length;
    w.force = {fx, 0.0, fz};
    w.source = source;
    side.wrenches->write(w);
  };
  segment(100, 0.1, 0.0, 0.0, 0.0, "horizon");  // the schedule is complete up to 0.1 s
  TestPd pd("arrow", 0.25);
  RunRecord rec;
  side.send(wire::RunCommandKind::start, duration);
  std::size_t last_count = 0;
  auto last_change = Clock::now();
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec, {}, [&] {
    if (rec.joint_states.size() != last_count) {
      last_count = rec.joint_states.size();
      last_change = Clock::now();
    }
    return Clock::now() - last_change > 400ms;
  });
  // t_500 = 0.1 s: the plant may not step there until the schedule reaches past it.
  ASSERT_EQ(rec.joint_states.size(), 500U) << plant.log();
  segment(1, 0.1, 0.1, 0.0, -200.0, "milling");   // steps 500 .. 999
  segment(2, 0.15, 0.0, 50.0, 0.0, "step");       // from step 750, until replaced
  segment(3, 0.25, 0.0, -30.0, 0.0, "step");      // replaces it from step 1250
  segment(101, 1e18, 0.0, 0.0, 0.0, "horizon");
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec);
  ASSERT_EQ(rec.truths.size(), steps) << plant.log();

  auto expected = [](std::uint64_t k) {
    hil::robots::Wrench w = hil::robots::Wrench::Zero();
    if (k >= 500 && k < 1000) w[2] += -200.0;
    if (k >= 750 && k < 1250) w[0] += 50.0;
    if (k >= 1250) w[0] += -30.0;
    return w;
  };
  for (std::uint64_t k = 0; k < steps; ++k) {
    ASSERT_EQ(max_abs_diff(rec.truths[k].contact_wrench, expected(k)), 0.0) << "step " << k;
  }
  expect_replay_matches(config, rec, steps, expected);
  ASSERT_TRUE(side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s));
  EXPECT_EQ(side.last_status->late_commands, 0U);
}

struct BadOption {
  std::vector<std::string> args;
  std::string names;  // what the error must name
};

TEST(PlantProcess, CommandLineErrorsNameTheOption) {
  const std::vector<BadOption> cases{
      {{"--mass-scale", "-1"}, "--mass-scale"},
      {{"--inertia-scale", "0"}, "--inertia-scale"},
      {{"--geometry-offset", "-0.001"}, "--geometry-offset"},
      {{"--step-timeout", "soon"}, "--step-timeout"},
      {{"--timing", "fast"}, "--timing"},
      {{"--robot", "puma"}, "--robot"},
      {{"--start-pose=0.1,0.2"}, "--start-pose"},
      {{"--start-pose=9,9,9,0,0"}, "--start-pose"},
      {{"--dds", "opendds"}, "--dds"},
  };
  int index = 0;
  for (const auto& c : cases) {
    const std::string log = ::testing::TempDir() + "hil_plant_cli_" + std::to_string(index++) + ".log";
    std::vector<std::string> argv{HIL_PLANT_BINARY, "--domain", "70"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    supervisor::Subprocess::Options options;
    options.stderr_file = log;
    options.env = {"HIL_DOMAIN_ID=170"};
    supervisor::Subprocess p(argv, options);
    const auto rc = p.wait(20s);
    ASSERT_TRUE(rc.has_value()) << c.names << ": the plant did not exit";
    EXPECT_NE(*rc, 0) << c.names;
    const std::string text = read_text_file(log) + p.transcript();
    EXPECT_NE(text.find(c.names), std::string::npos) << "error does not name " << c.names << ":\n" << text;
  }
}

}  // namespace
}  // namespace hil::plant::test
