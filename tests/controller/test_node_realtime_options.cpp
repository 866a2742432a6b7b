// The controller process's real-time options with the real binary: each requested setting is
// reported as granted or refused and the controller carries on (reaches READY, exits 0 on
// SIGTERM); with --rt-insist a refusal stops it before it serves anything (exit 3, a message
// naming what was refused). Whether this machine grants SCHED_FIFO or mlockall is not assumed:
// the same request is made independently (chrt, a forked mlockall) and the controller's report
// must agree with it. A refusal is provoked in a child whose capabilities and limits are dropped
// (setpriv, prlimit) and, on any machine, with a CPU that does not exist.
#include "node_test_support.hpp"

#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>

namespace hil::controller::test {
namespace {

// Runs a shell command; true if it exited with 0.
bool succeeds(const std::string& command) { return std::system((command + " >/dev/null 2>&1").c_str()) == 0; }

// Drops the capabilities that grant SCHED_FIFO and mlockall, and the limits that would grant
// them without capabilities: what an unprivileged user on a default system has.
const std::vector<std::string> kUnprivileged{"setpriv",           "--bounding-set=-sys_nice,-ipc_lock",
                                             "--inh-caps=-sys_nice,-ipc_lock", "prlimit",
                                             "--rtprio=0:0",      "--memlock=65536:65536"};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& a : v) s += (s.empty() ? "" : " ") + a;
  return s;
}

bool mlockall_granted_in_child() {
  const pid_t pid = fork();
  if (pid == 0) _exit(mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0 ? 0 : 1);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

struct Started {
  std::unique_ptr<Bench> bench;
  Process* controller = nullptr;
};

// A planner (so the controller can become READY) and one controller with `options`.
Started start(int domain, const std::vector<std::string>& options, const std::vector<std::string>& prefix = {}) {
  RunSpec spec;
  spec.robot = "arrow";
  spec.program = std::string(HIL_CONTROLLER_TEST_PROGRAMS) + "/arrow-square.gcode";
  Started s;
  s.bench = std::make_unique<Bench>(spec, domain);
  s.bench->start_planner();
  s.controller = &s.bench->start_controller(ControllerSpec{"rtctl", "pid", 10, Vendor::fastdds, options}, prefix);
  return s;
}

bool reaches_ready(Bench& bench, std::chrono::seconds timeout = 20s) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    bench.poll();
    const auto st = bench.status("rtctl");
    if (st && st->state == wire::NodeState::ready) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

// The log once the line about `setting` is there.
std::string wait_for_log(Process& p, const std::string& needle, std::chrono::seconds timeout = 20s) {
  const auto end = Clock::now() + timeout;
  std::string log;
  while (Clock::now() < end) {
    log = p.log();
    if (log.find(needle) != std::string::npos) break;
    std::this_thread::sleep_for(20ms);
  }
  return log;
}

TEST(RealtimeOptions, ReportsWhatThisMachineGrantsAndCarriesOn) {
  const bool fifo = succeeds("chrt -f 10 true");
  const bool lock = mlockall_granted_in_child();
  std::printf("this machine: SCHED_FIFO %s, mlockall %s\n", fifo ? "granted" : "refused", lock ? "granted" : "refused");
  auto s = start(89, {"--rt-policy", "fifo", "--rt-priority", "10", "--lock-memory", "--cpu", "0"});
  ASSERT_TRUE(reaches_ready(*s.bench)) << s.bench->logs();
  const std::string log = wait_for_log(*s.controller, "real-time cpu affinity");
  EXPECT_NE(log.find(std::string("real-time scheduling: SCHED_FIFO priority 10 ") + (fifo ? "granted" : "refused")),
            std::string::npos)
      << log;
  EXPECT_NE(log.find(std::string("real-time memory lock: mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) ") +
                     (lock ? "granted" : "refused")),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("pin the control thread to CPU 0 granted"), std::string::npos) << log;
  s.controller->process->signal(SIGTERM);
  EXPECT_EQ(s.controller->process->wait(10s), std::optional<int>(0)) << s.controller->log();
}

TEST(RealtimeOptions, RefusedSettingsAreReportedAndTheControllerCarriesOn) {
  ASSERT_TRUE(succeeds(joined(kUnprivileged) + " true")) << "setpriv/prlimit must be usable here";
  // Independent evidence of what the unprivileged child gets.
  const bool fifo = succeeds(joined(kUnprivileged) + " chrt -f 10 true");
  std::printf("unprivileged child: SCHED_FIFO %s\n", fifo ? "granted" : "refused");
  auto s = start(91, {"--rt-policy", "fifo", "--rt-priority", "10", "--lock-memory", "--cpu", "1000"}, kUnprivileged);
  ASSERT_TRUE(reaches_ready(*s.bench)) << "carries on without them\n" << s.bench->logs();
  const std::string log = wait_for_log(*s.controller, "real-time cpu affinity");
  if (!fifo) {
    EXPECT_NE(log.find("real-time scheduling: SCHED_FIFO priority 10 refused: Operation not permitted"),
              std::string::npos)
        << log;
  }
  EXPECT_NE(log.find("real-time memory lock: mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) refused"), std::string::npos) << log;
  EXPECT_NE(log.find("pin the control thread to CPU 1000 refused"), std::string::npos) << log;
  EXPECT_NE(log.find("carrying on without it"), std::string::npos) << log;
  s.controller->process->signal(SIGINT);
  EXPECT_EQ(s.controller->process->wait(10s), std::optional<int>(0)) << s.controller->log();
}

TEST(RealtimeOptions, InsistRefusesToStartWhenRefused) {
  ASSERT_TRUE(succeeds(joined(kUnprivileged) + " true"));
  const bool fifo = succeeds(joined(kUnprivileged) + " chrt -f 10 true");
  {
    // SCHED_FIFO and the memory lock, unprivileged.
    auto s = start(92, {"--rt-policy", "fifo", "--rt-priority", "10", "--lock-memory", "--rt-insist"}, kUnprivileged);
    const auto code = s.controller->process->wait(20s);
    const std::string log = s.controller->log();
    EXPECT_EQ(code, std::optional<int>(3)) << log;
    EXPECT_NE(log.find("--rt-insist: refusing to start: mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) refused"), std::string::npos)
        << log;
    if (!fifo) {
      EXPECT_NE(log.find("SCHED_FIFO priority 10 refused"), std::string::npos) << log;
    }
    EXPECT_EQ(log.find("state STARTING -> READY"), std::string::npos) << "it served nothing";
  }
  {
    // A CPU that does not exist: refused on any machine, privileged or not.
    auto s = start(93, {"--cpu", "1000", "--rt-insist"});
    const auto code = s.controller->process->wait(20s);
    const std::string log = s.controller->log();
    EXPECT_EQ(code, std::optional<int>(3)) << log;
    EXPECT_NE(log.find("--rt-insist: refusing to start: pin the control thread to CPU 1000 refused"), std::string::npos)
        << log;
  }
}

TEST(RealtimeOptions, InsistStartsWhenEverythingIsGranted) {
  const bool fifo = succeeds("chrt -f 10 true");
  auto s = start(94, {"--rt-policy", "fifo", "--rt-priority", "10", "--cpu", "0", "--rt-insist"});
  if (fifo) {
    ASSERT_TRUE(reaches_ready(*s.bench)) << s.bench->logs();
    s.controller->process->signal(SIGTERM);
    EXPECT_EQ(s.controller->process->wait(10s), std::optional<int>(0)) << s.controller->log();
  } else {
    EXPECT_EQ(s.controller->process->wait(20s), std::optional<int>(3)) << s.controller->log();
  }
}

}  // namespace
}  // namespace hil::controller::test
