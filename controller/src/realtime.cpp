#include "realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace hil::controller {

namespace {

std::string errno_text(int error) { return std::string(std::strerror(error)) + " (errno " + std::to_string(error) + ")"; }

std::string rlimit_text(int resource) {
  rlimit limit{};
  if (getrlimit(resource, &limit) != 0) return "unknown";
  if (limit.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(static_cast<unsigned long long>(limit.rlim_cur));
}

// The process's threads, by kernel id.
std::vector<pid_t> process_threads() {
  std::vector<pid_t> tids;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task")) {
    tids.push_back(static_cast<pid_t>(std::stol(entry.path().filename().string())));
  }
  return tids;
}

RealtimeOutcome apply_scheduling(const RealtimeOptions& o, bool every_thread) {
  RealtimeOutcome out{"scheduling", false, {}};
  const int policy = o.policy == "fifo" ? SCHED_FIFO : SCHED_RR;
  const int lowest = sched_get_priority_min(policy);
  const int highest = sched_get_priority_max(policy);
  const std::string asked = "SCHED_" + std::string(o.policy == "fifo" ? "FIFO" : "RR") + " priority " +
                            std::to_string(o.priority);
  if (o.priority < lowest || o.priority > highest) {
    out.detail = asked + " refused: priority outside " + std::to_string(lowest) + ".." + std::to_string(highest);
    return out;
  }
  const auto refused = [&](int error) {
    return asked + " refused: " + errno_text(error) + "; RLIMIT_RTPRIO " + rlimit_text(RLIMIT_RTPRIO) +
           " (needs CAP_SYS_NICE or an RLIMIT_RTPRIO >= the priority)";
  };
  sched_param param{};
  param.sched_priority = o.priority;
  if (every_thread) {
    const auto tids = process_threads();
    for (const pid_t tid : tids) {
      if (sched_setscheduler(tid, policy, &param) != 0 && errno != ESRCH) {  // ESRCH: the thread has ended
        out.detail = refused(errno);
        return out;
      }
    }
    out.granted = sched_getscheduler(0) == policy;
    out.detail = asked + (out.granted ? " granted" : " not in effect after the call") + " for the process's " +
                 std::to_string(tids.size()) + " threads";
    return out;
  }
  // pthread_setschedparam returns the error instead of setting errno.
  const int error = pthread_setschedparam(pthread_self(), policy, &param);
  if (error != 0) {
    out.detail = refused(error);
    return out;
  }
  int got_policy = 0;
  sched_param got{};
  pthread_getschedparam(pthread_self(), &got_policy, &got);
  out.granted = got_policy == policy && got.sched_priority == o.priority;
  out.detail = asked + (out.granted ? " granted" : " not in effect after the call") + " for the control thread";
  return out;
}

// Touches the stack the loop will use so its pages are resident (and locked) before the first
// sample; the empty asm keeps the compiler from dropping the writes.
constexpr std::size_t kStackPrefault = 256 * 1024;
[[gnu::noinline]] void prefault_stack() {
  unsigned char stack[kStackPrefault];
  std::memset(stack, 0, sizeof stack);
  asm volatile("" : : "r"(stack) : "memory");
}

// MCL_ONFAULT: a page is locked once touched, not populated at once. Without it every mapping
// became resident, each thread's whole stack and the middleware's reserved pools included: 73 MB
// for a Fast DDS controller against 29 MB, and a SIGKILLed controller's teardown then held a core
// for 5.0 ms instead of 2.4 ms (median of 6), which on these 2 cores made the hot standby's
// answers late for as long (README, failover).
RealtimeOutcome apply_memory_lock() {
  RealtimeOutcome out{"memory lock", false, {}};
  if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) != 0) {
    const int error = errno;
    out.detail = "mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) refused: " + errno_text(error) + "; RLIMIT_MEMLOCK " +
                 rlimit_text(RLIMIT_MEMLOCK) + " bytes (needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)";
    return out;
  }
  prefault_stack();
  out.granted = true;
  out.detail = "mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) granted; 256 KiB of stack pre-faulted";
  return out;
}

RealtimeOutcome apply_affinity(int cpu) {
  RealtimeOutcome out{"cpu affinity", false, {}};
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  const std::string asked = "pin the control thread to CPU " + std::to_string(cpu);
  if (cpu >= CPU_SETSIZE) {
    out.detail = asked + " refused: CPU numbers stop at " + std::to_string(CPU_SETSIZE - 1);
    return out;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const int error = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (error != 0) {
    out.detail = asked + " refused: " + errno_text(error) + " (" + std::to_string(online) +
                 " CPUs online; the CPU must be online and in the process's allowed set)";
    return out;
  }
  out.granted = true;
  out.detail = asked + " granted";
  return out;
}

}  // namespace

std::vector<RealtimeOutcome> apply_realtime(const RealtimeOptions& options, bool every_thread) {
  std::vector<RealtimeOutcome> outcomes;
  // Memory first: the locked pages then include everything the other two calls touch.
  if (options.lock_memory) outcomes.push_back(apply_memory_lock());
  if (options.policy == "fifo" || options.policy == "rr") outcomes.push_back(apply_scheduling(options, every_thread));
  if (options.cpu >= 0) outcomes.push_back(apply_affinity(options.cpu));
  return outcomes;
}

bool all_granted(const std::vector<RealtimeOutcome>& outcomes) {
  return std::all_of(outcomes.begin(), outcomes.end(), [](const RealtimeOutcome& o) { return o.granted; });
}

}  // namespace hil::controller
