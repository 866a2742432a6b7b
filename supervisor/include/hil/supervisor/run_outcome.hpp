#pragma once
// How a run ended, in summary.json (`outcome`) and as `hil run`'s exit status, so a script can
// tell a degraded run from a dead process or a Ctrl-C without reading the text.

#include <string_view>

namespace hil::supervisor {

enum class RunOutcome {
  ok,             // completed, and the verdict holds
  degraded,       // completed, but the verdict failed: late steps, a safe stop, owner changes, lost samples
  process_fault,  // did not complete: a process of the run died, failed or fell silent (the supervisor too)
  interrupted,    // did not complete: Ctrl-C, a stop signal, or a shutdown request
};

// hil run's exit status: 2 (bad input) and 3 (--rt-insist refused) come before a run starts
// (dds::ExitCode); 6 is an ok run whose plots and report.md could not be made.
[[nodiscard]] constexpr int exit_status(RunOutcome o) {
  switch (o) {
    case RunOutcome::ok: return 0;
    case RunOutcome::degraded: return 1;
    case RunOutcome::process_fault: return 4;
    case RunOutcome::interrupted: return 5;
  }
  return 1;
}
inline constexpr int kExitReportFailed = 6;

[[nodiscard]] constexpr std::string_view outcome_name(RunOutcome o) {
  switch (o) {
    case RunOutcome::ok: return "ok";
    case RunOutcome::degraded: return "degraded";
    case RunOutcome::process_fault: return "process_fault";
    case RunOutcome::interrupted: return "interrupted";
  }
  return "?";
}

[[nodiscard]] constexpr RunOutcome outcome_named(std::string_view name) {
  for (const RunOutcome o : {RunOutcome::ok, RunOutcome::degraded, RunOutcome::process_fault, RunOutcome::interrupted}) {
    if (outcome_name(o) == name) return o;
  }
  return RunOutcome::process_fault;  // a summary without one: an older or broken writer
}

}  // namespace hil::supervisor
