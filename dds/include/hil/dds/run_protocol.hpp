#pragma once
// The run protocol, and its one owner. How the supervisor drives plant, controllers and planner:
//   1. Each node starts, publishes NodeStatus (state READY once its endpoints exist; the
//      planner once its whole plan is published) about every 100 ms, and its own settings
//      come from its command line.
//   2. The supervisor waits until every expected node is READY and the plant reports as
//      matched_writers the number of controllers, then sends RUN_START with value = run
//      duration in simulated seconds. The plant steps until then and reports DONE.
//   3. RUN_SWAP (target = controller, value = strength) makes that controller raise its
//      ownership strength; RUN_SET_STRENGTH does the same for any value. A timed swap (hil
//      swap --at) is RUN_SWAP with an empty target, argument = the controller, at_time_s > 0:
//      at the first step at or after that simulated time the named controller raises its
//      strength and every other one withholds that one answer, so the plant has exactly one
//      answer to that step and the hand-over step is the same on every lockstep run. RUN_SWAP and RUN_RETIRE
//      addressed to the supervisor are a tool's requests (hil swap, hil retire; argument = the
//      controller). RUN_REARM clears a latched safe stop in the plant. RUN_STOP ends stepping
//      early. RUN_SHUTDOWN: every node exits cleanly, whether addressed by name or with an
//      empty target.
//
// Every process implements RunComponent. Its RunProtocol takes the commands addressed to the
// node, drops repeats (run control is volatile, so senders say a command again until they see
// it acted on), checks each value, and calls the component's verb. A verb a component leaves
// alone concerns another role.

#include "hil/dds/node.hpp"

#include <cstdint>
#include <set>
#include <string>
#include <tuple>

namespace hil::dds {

// Exit status of every bench process.
enum ExitCode : int {
  exit_ok = 0,                // ended as asked (shutdown, a stop signal, or its part of the run done)
  exit_failed = 1,            // failed while running: the middleware, a fault, an exception
  exit_bad_input = 2,         // refused before running: options, files, a plan or gains that cannot run
  exit_realtime_refused = 3,  // --rt-insist, and a real-time setting was not granted
};

class RunComponent {
 public:
  virtual ~RunComponent() = default;
  // RUN_START: the run's duration in simulated seconds (finite, > 0).
  virtual void start(double duration_s) { (void)duration_s; }
  virtual void stop() {}
  virtual void rearm() {}
  // RUN_SWAP (swap = true) or RUN_SET_STRENGTH addressed to this node: its new ownership strength.
  virtual void set_strength(std::uint32_t strength, bool swap) {
    (void)strength;
    (void)swap;
  }
  // A timed swap, to every node: at the step at or after `at_s` (> 0, finite), controller `to`
  // raises its strength to `strength` and the others withhold their answer to that step.
  virtual void timed_swap(const std::string& to, std::uint32_t strength, double at_s) {
    (void)to;
    (void)strength;
    (void)at_s;
  }
  // A tool's request to the supervisor: the whole command (argument = the controller; a swap's
  // at_time_s: 0, or the simulated time of a timed swap).
  virtual void swap_request(const wire::RunControl& command) { (void)command; }
  virtual void retire_request(const wire::RunControl& command) { (void)command; }
  // RUN_SHUTDOWN: after it, poll() is false and no verb is called again.
  virtual void shutdown() {}
};

class RunProtocol {
 public:
  RunProtocol(Node& node, RunComponent& component) : node_(node), component_(component) {}

  // Hands every command waiting to the component. False once the node was told to shut down
  // or a stop signal came: the process should then leave.
  bool poll();
  [[nodiscard]] bool shutdown_requested() const { return shutdown_; }

 private:
  void dispatch(const wire::RunControl& command);

  Node& node_;
  RunComponent& component_;
  bool shutdown_ = false;
  // The commands acted on: a repeat is the same command, id, target, argument and value.
  std::set<std::tuple<std::uint64_t, int, std::string, std::string, double, double>> seen_;
};

}  // namespace hil::dds
