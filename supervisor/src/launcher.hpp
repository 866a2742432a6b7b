#pragma once
// What hil-launch does (launch_main.cpp is its command line only): a whole HIL run as separate
// processes, the command lines that start one process of a run or its live view, the small tools
// that act on a running run, and the papers' experiment sets (paper_sets.cpp).

#include "hil/dds/wire.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/run_tools.hpp"

#include <optional>
#include <string>
#include <vector>

namespace hil::launch {

// A number for a command line, with every digit a double holds (the process reads it back exactly).
[[nodiscard]] std::string exact_number(double v);
// The local time now, as results folders are named (YYYYmmdd-HHMMSS).
[[nodiscard]] std::string timestamp();
// The binary of a run's role (plant, planner, controller, supervisor) and of the live view.
[[nodiscard]] std::string node_binary(const std::string& role);
[[nodiscard]] std::string view_binary();

// The program as the planner process will take it, checked before any process starts, by the
// same code the planner runs. Throws the planner's error, which names the program's line.
void check_program(const supervisor::Scenario& s);

// `hil run`: one scenario, every process started here except the `external` ones.
struct RunRequest {
  std::string scenario;             // YAML file
  std::vector<std::string> sets;    // KEY=VALUE edits of the scenario
  std::string out;                  // results folder; empty: results/<scenario>-<time>
  std::optional<int> pinned_domain; // --domain or HIL_DOMAIN_ID; else the scenario's, else a free one
  std::string log_level = "info";
  std::vector<std::string> external;  // process names started elsewhere (their commands are printed)
  double wait_external_s = 120.0;
  std::optional<int> view_port;     // the live view beside the run (0: a free port)
};
// The run's exit status (supervisor/run_outcome.hpp); 2 for a scenario it refuses, naming why.
int run(const RunRequest& request);

// `hil node [--run RUN] ROLE OPTIONS...`: the process's command line, with the run's domain, run
// id, security folder and (a controller) robot and timing added unless the options give them.
[[nodiscard]] std::vector<std::string> node_command_line(const std::string& role, const std::string& join_run,
                                                         std::optional<int> explicit_domain,
                                                         const std::vector<std::string>& options);
// `hil view [--run RUN]`: hil-view's command line, attached to a run going on.
[[nodiscard]] std::vector<std::string> view_command_line(const std::string& run_name, int port,
                                                         const std::string& vendor, std::optional<int> explicit_domain,
                                                         const std::string& log_level);
// Becomes `args` (argv[0] the binary's path); returns 2, saying so as `tool`, if it cannot.
int exec_program(std::vector<std::string> args, const char* tool);

// `hil ps`: the runs going on this machine.
int ps();
// The vendor a tool speaks: the one asked, else the run's supervisor's, else Fast DDS.
[[nodiscard]] std::string tool_vendor(const std::string& asked, const supervisor::ToolTarget& target);
// A request to the run's supervisor; waits until its status says it was done.
int tool_send(const std::string& vendor, const supervisor::ToolTarget& target, const wire::RunControl& rc);
int inject(const std::string& vendor, const supervisor::ToolTarget& target, const std::vector<double>& force,
           const std::vector<double>& torque, double duration);
int stop(const std::string& vendor, const supervisor::ToolTarget& target);
// `hil compare DIR...`: the papers' figures of several runs, one row each.
int compare(const std::vector<std::string>& dirs);

// `hil reproduce SET`: one of the papers' experiment sets, over DDS (or in one process each,
// `in_process`), our figures printed beside the paper's.
int reproduce(const std::string& set_name, const std::string& sets_path, const std::string& out_root,
              std::optional<int> pinned_domain, const std::string& log_level, bool in_process);

}  // namespace hil::launch
