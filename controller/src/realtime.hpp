#pragma once
// Real-time settings of the controller process: scheduling policy and priority, memory locking
// and CPU affinity. Each is requested separately and its outcome reported, because a developer
// machine or a container usually refuses some of them (SCHED_FIFO needs CAP_SYS_NICE or an
// RLIMIT_RTPRIO, mlockall needs CAP_IPC_LOCK or a large RLIMIT_MEMLOCK) while a real-time target
// grants them. With `insist` the process refuses to run with any of them refused.
//
// Scope: policy, priority and affinity apply to the calling thread (the control loop); the
// middleware's own threads keep the settings they were created with, unless `every_thread`: then
// the policy and priority are given to every thread the process has, the middleware's receive
// threads (which deliver the joint states) among them, as a process the launcher starts on
// SCHED_FIFO has them from exec. The memory lock is process-wide (MCL_CURRENT | MCL_FUTURE |
// MCL_ONFAULT: each page locked once touched), followed by pre-faulting the loop thread's stack.

#include <string>
#include <vector>

namespace hil::controller {

struct RealtimeOptions {
  std::string policy = "other";  // "fifo", "rr" or "other" (SCHED_OTHER: nothing requested)
  int priority = 50;             // SCHED_FIFO / SCHED_RR priority; ignored with "other"
  bool lock_memory = false;
  int cpu = -1;                  // pin the loop thread to this CPU; -1: no affinity requested
  bool insist = false;
  // Taken once the controller tracks the plant, not at start, and for every thread: how a
  // controller joins a running real-time run (README, "Bring your own controller").
  bool once_tracking = false;
};

struct RealtimeOutcome {
  std::string setting;  // "scheduling", "memory lock", "cpu affinity"
  bool granted = false;
  std::string detail;   // what was asked and what the system said
};

// Applies every requested setting (nothing is requested by the defaults) and reports each.
// Never throws for a refusal: the caller decides (see RealtimeOptions::insist).
// With `every_thread` the scheduling is given to all of the process's threads (/proc/self/task).
[[nodiscard]] std::vector<RealtimeOutcome> apply_realtime(const RealtimeOptions& options, bool every_thread = false);

// True if no outcome was refused.
[[nodiscard]] bool all_granted(const std::vector<RealtimeOutcome>& outcomes);

}  // namespace hil::controller
