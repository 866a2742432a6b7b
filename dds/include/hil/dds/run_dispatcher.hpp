#pragma once
// The run protocol's checks and verbs without the transport (run_protocol.hpp gives the rule):
// RunDispatcher takes one RunControl at a time, drops repeats, checks each value and calls the
// component's verb. Transport-free, so that it is fuzzed alone (tests/fuzz/fuzz_run_control.cpp):
// whatever a participant on the domain sends, a verb gets only values its contract allows.

#include "hil/dds/wire.hpp"

#include <cstdint>
#include <deque>
#include <set>
#include <string>
#include <string_view>
#include <tuple>

namespace hil::dds {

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

// A command concerns the node named in its target, or every node when the target is empty.
[[nodiscard]] inline bool addressed_to(const wire::RunControl& c, std::string_view node) {
  return c.target.empty() || c.target == node;
}

class RunDispatcher {
 public:
  // Distinct commands remembered to drop repeats; the oldest is forgotten beyond this, so that a
  // stranger sending distinct commands cannot grow a node's memory without bound.
  static constexpr std::size_t kRemembered = 4096;

  // `node_name` and `role`: the node's own (a command by name concerns the node of that name).
  RunDispatcher(std::string node_name, wire::NodeRole role, RunComponent& component)
      : name_(std::move(node_name)), role_(role), component_(component) {}

  // A command addressed to another node is left alone. Once RUN_SHUTDOWN came, nothing more is
  // dispatched.
  void dispatch(const wire::RunControl& command);
  [[nodiscard]] bool shutdown_requested() const { return shutdown_; }
  [[nodiscard]] std::size_t remembered() const { return seen_.size(); }

 private:
  // The doubles by their bits: NaN compares false both ways and would break the set's order.
  using Key = std::tuple<std::uint64_t, int, std::string, std::string, std::uint64_t, std::uint64_t>;
  std::string name_;
  wire::NodeRole role_;
  RunComponent& component_;
  bool shutdown_ = false;
  // The commands acted on: a repeat is the same command, id, target, argument, value and time.
  std::set<Key> seen_;
  std::deque<std::set<Key>::iterator> order_;
};

}  // namespace hil::dds
