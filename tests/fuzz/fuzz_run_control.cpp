// Fuzz target for run control (issue 13): any RunControl a participant on the domain may send,
// in any order, to a node of any role, through the run protocol's checks
// (dds/include/hil/dds/run_dispatcher.hpp). The invariants are the verbs' contracts: RUN_START
// gets a finite duration > 0, a strength fits 0..INT32_MAX, a timed swap names a controller and a
// finite time > 0, a tool's request reaches only the supervisor it names, a command addressed to
// another node reaches no verb, nothing after RUN_SHUTDOWN, and the memory of commands seen stays
// bounded. Built with libFuzzer (tests/support/libfuzzer.cmake) or as a replay driver over files.
#include "hil/dds/run_dispatcher.hpp"
#include "fuzz_input.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

namespace {

using hil::wire::NodeRole;
using hil::wire::RunCommandKind;
using hil::wire::RunControl;

using Input = hil::test::FuzzInput;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "run control invariant broken: %s\n", what);
  std::abort();
}

const std::string kName = "node-x";

// Checks every verb against its contract, and that the command that led to it was this node's.
class Checker : public hil::dds::RunComponent {
 public:
  NodeRole role = NodeRole::plant;
  const RunControl* current = nullptr;
  bool shut = false;

  void verb() const {
    if (shut) broken("a verb after RUN_SHUTDOWN");
    if (!current->target.empty() && current->target != kName) broken("a command addressed to another node");
  }
  static void strength_ok(std::uint32_t s) {
    if (s > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max())) broken("strength beyond INT32_MAX");
  }
  void start(double duration_s) override {
    verb();
    if (!std::isfinite(duration_s) || duration_s <= 0.0) broken("RUN_START with a duration that is not finite > 0");
  }
  void stop() override { verb(); }
  void rearm() override { verb(); }
  void set_strength(std::uint32_t strength, bool swap) override {
    verb();
    (void)swap;
    strength_ok(strength);
    if (role == NodeRole::supervisor) broken("a strength for the supervisor");
    if (current->target != kName) broken("a strength not addressed by name");
  }
  void timed_swap(const std::string& to, std::uint32_t strength, double at_s) override {
    verb();
    strength_ok(strength);
    if (to.empty()) broken("a timed swap naming no controller");
    if (!std::isfinite(at_s) || at_s <= 0.0) broken("a timed swap at a time that is not finite > 0");
    if (role == NodeRole::supervisor) broken("a timed swap for the supervisor");
  }
  void swap_request(const RunControl& c) override {
    verb();
    if (role != NodeRole::supervisor || c.target != kName) broken("a swap request not to the supervisor named");
  }
  void retire_request(const RunControl& c) override {
    verb();
    if (c.target != kName) broken("a retire request not addressed by name");
  }
  void shutdown() override {
    verb();
    shut = true;
  }
};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // the refusals' warnings, thousands a second
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  Checker checker;
  checker.role = static_cast<NodeRole>(in.byte() % 5);
  hil::dds::RunDispatcher dispatcher(kName, checker.role, checker);
  RunControl c;
  while (!in.empty()) {
    // A kind byte beyond the enum's values stands for what a foreign writer may put on the wire.
    c.command = static_cast<RunCommandKind>(static_cast<std::int8_t>(in.byte()) % 12);
    switch (in.byte() % 4) {
      case 0: c.target.clear(); break;
      case 1: c.target = kName; break;
      case 2: c.target = "ctl-other"; break;
      default: c.target = in.text();
    }
    switch (in.byte() % 3) {
      case 0: c.argument.clear(); break;
      case 1: c.argument = "ctl-a"; break;
      default: c.argument = in.text();
    }
    c.id = in.byte() % 8;  // few ids: repeats happen
    c.value = in.byte() % 2 == 0 ? static_cast<double>(in.byte() % 40) : in.number();
    c.at_time_s = in.byte() % 2 == 0 ? 0.0 : in.number();
    checker.current = &c;
    dispatcher.dispatch(c);
    if (dispatcher.remembered() > hil::dds::RunDispatcher::kRemembered) broken("the memory of commands grew past its bound");
    if (dispatcher.shutdown_requested() != checker.shut) broken("shutdown_requested() and the verb disagree");
  }
  return 0;
}
