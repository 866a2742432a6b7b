#pragma once
// What the launcher adds to a run's results when a process of the run died: only the launcher
// sees the processes' exit statuses, and when the supervisor itself dies nobody else is left to
// write summary.json.

#include "hil/supervisor/scenario.hpp"

#include <string>
#include <vector>

namespace hil::supervisor {

// A process of the run that exited on its own while the run went on.
struct ProcessExit {
  std::string name;  // as in the run's logs/ (ctl-main, plant, planner, supervisor)
  std::string role;
  int status = -1;        // Subprocess's: the exit code, or 128 + the signal
  double wall_s = 0.0;    // seconds after the launcher started the run's processes
  bool rode_through = false;  // a controller with another one left: the run went on (a failover)
};

// "killed by SIGKILL", "exited with status 3".
[[nodiscard]] std::string exit_text(int status);
// "ctl-main killed by SIGKILL during the run": the verdict's reason for that death.
[[nodiscard]] std::string death_text(const std::string& name, int status);

// The supervisor died before writing summary.json. Cuts a partial last row off OUT/signals.csv
// (its whole rows stay), and writes OUT/summary.json from OUT/record.sqlite: the figures over the
// plant steps the record committed, outcome process_fault, `failure` = `why`, and a `recovered`
// block that says from what. Returns what it kept, for the launcher's message; throws RecordError
// when there is no readable record.
std::string recover_results(const Scenario& scenario, const std::string& out, const std::string& why);

// Adds `process_exits` to OUT/summary.json. A death the run did not ride through makes it a
// process fault: ok false, outcome process_fault, the death among the verdict's reasons and, when
// the supervisor named no failure, as the failure. Returns the outcome's name.
std::string record_process_exits(const std::string& out, const std::vector<ProcessExit>& exits);

}  // namespace hil::supervisor
