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
#include "hil/dds/run_dispatcher.hpp"

namespace hil::dds {

// Exit status of every bench process.
enum ExitCode : int {
  exit_ok = 0,                // ended as asked (shutdown, a stop signal, or its part of the run done)
  exit_failed = 1,            // failed while running: the middleware, a fault, an exception
  exit_bad_input = 2,         // refused before running: options, files, a plan or gains that cannot run
  exit_realtime_refused = 3,  // --rt-insist, and a real-time setting was not granted
};

class RunProtocol {
 public:
  RunProtocol(Node& node, RunComponent& component)
      : node_(node), dispatcher_(node.name(), node.status().role, component) {}

  // Hands every command waiting to the component. False once the node was told to shut down
  // or a stop signal came: the process should then leave.
  bool poll();
  [[nodiscard]] bool shutdown_requested() const { return dispatcher_.shutdown_requested(); }

 private:
  Node& node_;
  RunDispatcher dispatcher_;
};

}  // namespace hil::dds
