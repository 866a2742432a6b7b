// hil-launch: one command for a whole HIL run, and the tools that act on a running one.
//   hil-launch run [SCENARIO.yaml] [--out DIR] [--external NAME]... [--wait-external S] [--view [--view-port P]]
//   hil-launch node [--run RUN] plant|planner|controller|supervisor OPTIONS...   (one process, on this host)
//   hil-launch ps                                   (the runs going on this machine)
//   hil-launch swap [--run RUN] --to LAW|NAME
//   hil-launch retire [--run RUN] NAME [--force]
//   hil-launch inject [--run RUN] --force FX FY FZ [--torque MX MY MZ] --duration S
//   hil-launch view [--run RUN] [--port P] [--dds VENDOR]  (the live view in the browser)
//   hil-launch compare DIR...
//   hil-launch reproduce SET [--sets FILE] [--out DIR]   (one of the papers' experiment sets)
// Each run holds a DDS domain of its own (supervisor/include/hil/supervisor/run_registry.hpp);
// the tools find a run by its name or results folder (RUN), or take the only one going.
// The command line only: what each verb does is in launcher.hpp.

#include "launcher.hpp"

#include "hil/dds/node.hpp"
#include "hil/supervisor/batch_sweep.hpp"
#include "hil/supervisor/replay.hpp"
#include "hil/supervisor/run_registry.hpp"
#include "hil/supervisor/run_tools.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/security_folder.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

using namespace hil;

int main(int argc, char** argv) {
  CLI::App app{"hil: hardware-in-the-loop runs of ARROW and SPIDER4 over DDS"};
  app.require_subcommand(1);
  int domain = dds::default_domain_id();
  std::string vendor;  // a tool's; empty: the run's supervisor's (RunInfo::supervisor_dds)
  std::string log_level = "info";
  app.add_option("--domain", domain,
                 "DDS domain id: pins a run's domain (else it gets a free one); for the tools, the run's domain")
      ->check(CLI::Range(0, 232));

  launch::RunRequest run_request;
  auto* run_cmd = app.add_subcommand("run", "run a scenario (default: " + supervisor::default_scenario_path() + ")");
  run_cmd->add_option("scenario", run_request.scenario, "scenario YAML");
  run_cmd->add_option("--out", run_request.out, "results folder (default: results/<scenario>-<time>)");
  run_cmd->add_option("--set", run_request.sets,
                      "KEY=VALUE: a scenario key changed for this run, e.g. plant.geometry_offset_m=0 (repeatable)");
  run_cmd->add_option("--log-level", log_level, "log level of every process")->capture_default_str();

  run_cmd->add_option("--external", run_request.external,
                      "a process of the scenario (plant, planner or a controller's name) that is started elsewhere, "
                      "e.g. on a real-time target; its command is printed, and the run waits for it")
      ->take_all();
  run_cmd->add_option("--wait-external", run_request.wait_external_s, "seconds to wait for the external processes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  bool run_view = false;
  int view_port = 8640;
  run_cmd->add_flag("--view", run_view,
                    "show the run live in the browser (hil-view on 127.0.0.1; the URL is printed); at a terminal it "
                    "keeps the final state until Ctrl-C");
  run_cmd->add_option("--view-port", view_port, "port of the live view (0: a free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();

  std::string view_run;
  auto* view_cmd = app.add_subcommand("view", "the live view of a run going on, in the browser, until Ctrl-C");
  view_cmd->add_option("--run", view_run, "the run: its name or results folder (default: the only run going)");
  view_cmd->add_option("--port", view_port, "HTTP port on 127.0.0.1 (0: a free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  view_cmd->add_option("--dds", vendor, "vendor of the view's participant (default: the run's supervisor's)");
  view_cmd->add_option("--log-level", log_level, "log level of hil-view")->capture_default_str();

  std::string role;
  auto* node_cmd = app.add_subcommand(
      "node", "start one process of a run on this host: plant, planner, controller or supervisor, followed by its own "
              "options (ROLE --help lists them; `hil run --external` prints the whole line)");
  std::string node_run;
  node_cmd->add_option("--run", node_run,
                       "join this run going on this machine (name or results folder): its domain and run id");
  node_cmd->add_option("role", role, "plant, planner, controller or supervisor")
      ->required()
      ->check(CLI::IsMember({"plant", "planner", "controller", "supervisor"}));
  node_cmd->prefix_command();

  auto* ps_cmd = app.add_subcommand("ps", "list the runs going on this machine, with their DDS domains");

  std::string to, run_arg;
  const std::string run_help = "the run: its name or results folder (default: the only run going)";
  auto* swap_cmd = app.add_subcommand("swap", "hand the running plant to another controller");
  swap_cmd->add_option("--to", to, "law or controller name")->required();
  double swap_at = 0.0;
  swap_cmd
      ->add_option("--at", swap_at,
                   "hand over at the first step at or after this simulated time (s; in lockstep the same step on "
                   "every run), not as soon as the request arrives; refused once the run is past it")
      ->check(CLI::PositiveNumber);
  swap_cmd->add_option("--run", run_arg, run_help);
  swap_cmd->add_option("--dds", vendor, "vendor of this tool (default: the run's supervisor's)");

  std::string retiree;
  bool force_retire = false;
  auto* stop_cmd = app.add_subcommand("stop", "end the running run now, its results written (hil run exits 5: interrupted)");
  stop_cmd->add_option("--run", run_arg, run_help);
  stop_cmd->add_option("--dds", vendor, "vendor of this tool (default: the run's supervisor's)");

  auto* retire_cmd = app.add_subcommand("retire", "stop a controller of the running run cleanly (not the owner, unless forced)");
  retire_cmd->add_option("name", retiree, "controller name")->required();
  retire_cmd->add_flag("--force", force_retire,
                       "even if it owns the plant: the strongest other controller takes over, or the plant brakes to a "
                       "safe stop");
  retire_cmd->add_option("--run", run_arg, run_help);
  retire_cmd->add_option("--dds", vendor, "vendor of this tool (default: the run's supervisor's)");

  std::vector<double> force{0, 0, 0}, torque{0, 0, 0};
  double duration = 0.5;
  auto* inject_cmd = app.add_subcommand("inject", "apply a contact wrench to the running plant now");
  inject_cmd->add_option("--force", force, "FX FY FZ (N)")->expected(3);
  inject_cmd->add_option("--torque", torque, "MX MY MZ (N·m)")->expected(3);
  inject_cmd->add_option("--duration", duration, "seconds of simulated time")->check(CLI::PositiveNumber);
  inject_cmd->add_option("--dds", vendor, "vendor of this tool (default: the run's supervisor's)");
  inject_cmd->add_option("--run", run_arg, run_help);

  supervisor::BatchRequest batch_request;
  auto* batch_cmd = app.add_subcommand(
      "batch", "lockstep runs without DDS, each in one process, side by side: scenarios x the --set sweeps; a table "
               "and a plot of all runs");
  batch_cmd->add_option("scenarios", batch_request.scenarios, "scenario YAML files")->required()->check(CLI::ExistingFile);
  batch_cmd->add_option("--set", batch_request.sets,
                        "KEY=V1,V2,...: one run per value of a scenario key (dotted path, e.g. "
                        "plant.geometry_offset_m=0,0.0001 or controllers.0.law=rise,rise_ff; seed=1,2,3 for Monte "
                        "Carlo over the mismatch); several --set sweep their product")
      ->take_all();
  batch_cmd->add_option("--jobs", batch_request.jobs, "runs at once (default: one per core)")->check(CLI::NonNegativeNumber);
  batch_cmd->add_option("--out", batch_request.out, "results folder (default: results/batch-<time>)");
  batch_cmd->add_option("--figure", batch_request.figure, "summary.json key that batch.png plots against the sweep")
      ->capture_default_str();
  bool batch_no_report = false;
  batch_cmd->add_flag("--no-report", batch_no_report, "no plots and report.md per run (summary.json, signals.csv only)");
  batch_cmd->add_flag("--record", batch_request.record, "record.sqlite per run, every topic (hil replay reads it)");

  supervisor::ReplayRequest replay_request;
  double replay_tolerance = -1.0;
  auto* replay_cmd = app.add_subcommand(
      "replay", "answer a recorded run's joint states with a law, open loop, and compare its commands with the run's");
  replay_cmd->add_option("run", replay_request.run, "results folder of the run (or its record.sqlite)")->required();
  replay_cmd->add_option("--controller", replay_request.law, "law to replay (pid, pidff; pid, pid_ff, rise, rise_ff, rise_ff_ag)");
  bool replay_view = false;
  double replay_speed = 1.0;
  int replay_port = 8640;
  replay_cmd->add_flag("--view", replay_view, "play the run back into the live view (no --controller: only that)");
  replay_cmd->add_option("--speed", replay_speed, "--view: simulated seconds per wall second (0: at once)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  replay_cmd->add_option("--view-port", replay_port, "--view: HTTP port on 127.0.0.1 (0: a free one)")->capture_default_str();
  replay_cmd->add_option("--gains", replay_request.gains, "gains file (default: the run's for that law, else the shipped one)")
      ->check(CLI::ExistingFile);
  replay_cmd->add_option("--out", replay_request.out, "folder for replay.json and replay.csv (the commands step by step)");
  replay_cmd->add_option("--tolerance", replay_tolerance, "fail (exit 1) when a command differs from the applied one by more (N or N·m)")
      ->check(CLI::NonNegativeNumber);

  std::vector<std::string> dirs;
  auto* compare_cmd = app.add_subcommand("compare", "papers'-style table of several runs");
  compare_cmd->add_option("dirs", dirs, "results folders")->required();

  std::string set_name, set_out;
  auto* reproduce_cmd = app.add_subcommand("reproduce", "rerun one of the papers' experiment sets");
  reproduce_cmd->add_option("set", set_name, "arrow-table3, spider4-case1, spider4-case2 (the calibrated machines), any of them with -uncalibrated, or a study: spider4-calibration, spider4-gearheads, spider4-gearhead-damping")->required();
  reproduce_cmd->add_option("--out", set_out, "results folder");
  std::string sets_path;
  reproduce_cmd->add_option("--sets", sets_path,
                            "sets file; its scenario paths are relative to it (default: the shipped "
                            "supervisor/scenarios/papers/sets.yaml)");
  reproduce_cmd->add_option("--log-level", log_level, "log level of every process")->capture_default_str();
  bool reproduce_in_process = false;
  reproduce_cmd->add_flag("--batch", reproduce_in_process,
                          "run the set without DDS, each run in one process, side by side (hil batch): the same "
                          "lockstep numbers in a fraction of the time");

  std::string security_dir;
  bool security_force = false;
  auto* security_cmd = app.add_subcommand("security", "DDS Security: certificates and signed permissions");
  auto* security_init = security_cmd->add_subcommand(
      "init", "make a security folder: two CAs, one identity per role, the signed governance and permissions");
  security_init->add_option("dir", security_dir, "the folder (default: HIL_SECURITY_DIR or ~/.local/share/hil/security)");
  security_init->add_flag("--force", security_force, "replace the folder's CAs and identities");
  security_cmd->require_subcommand(1);

  CLI11_PARSE(app, argc, argv);
  dds::install_stop_handlers();
  if (*security_init) {
    const std::string dir = security_dir.empty() ? supervisor::default_security_folder() : security_dir;
    try {
      const std::string made = supervisor::make_security_folder(dir, security_force);
      std::printf("hil security: made %s\n%s", dir.c_str(), made.c_str());
      std::printf("hil security: scenario `security: true` (and `security_folder: %s` unless it is the default) "
                  "secures a run; a node on another host needs the folder without its ca/ subfolder\n",
                  dir.c_str());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil security: %s\n", e.what());
      return 2;
    }
  }
  // A domain the user chose: on the command line or in the environment.
  std::optional<int> pinned_domain;
  if (app.get_option("--domain")->count() > 0 || std::getenv("HIL_DOMAIN_ID") != nullptr) pinned_domain = domain;
  std::optional<int> explicit_domain;
  if (app.get_option("--domain")->count() > 0) explicit_domain = domain;
  try {
    if (*run_cmd) {
      if (run_request.scenario.empty()) run_request.scenario = supervisor::default_scenario_path();
      run_request.pinned_domain = pinned_domain;
      run_request.log_level = log_level;
      if (run_view || run_cmd->get_option("--view-port")->count() > 0) run_request.view_port = view_port;
      return launch::run(run_request);
    }
    if (*view_cmd) {
      return launch::exec_program(launch::view_command_line(view_run, view_port, vendor, explicit_domain, log_level),
                                  "hil view");
    }
    if (*ps_cmd) return launch::ps();
    if (*node_cmd) {
      return launch::exec_program(launch::node_command_line(role, node_run, explicit_domain, node_cmd->remaining()),
                                  "hil node");
    }
    // A request to the run's supervisor, with an id it acts on once however often it is repeated.
    const auto ask_supervisor = [&](wire::RunCommandKind kind, const std::string& argument, double value,
                                    double at_time_s) {
      const auto target = supervisor::tool_target(run_arg, explicit_domain);
      return launch::tool_send(launch::tool_vendor(vendor, target), target, supervisor::supervisor_request(kind, argument, value, at_time_s));
    };
    if (*swap_cmd) return ask_supervisor(wire::RunCommandKind::swap, to, 0.0, swap_at);
    if (*retire_cmd) return ask_supervisor(wire::RunCommandKind::retire, retiree, force_retire ? 1.0 : 0.0, 0.0);
    if (*inject_cmd) {
      const auto target = supervisor::tool_target(run_arg, explicit_domain);
      return launch::inject(launch::tool_vendor(vendor, target), target, force, torque, duration);
    }
    if (*stop_cmd) {
      const auto target = supervisor::tool_target(run_arg, explicit_domain);
      return launch::stop(launch::tool_vendor(vendor, target), target);
    }
    if (*compare_cmd) return launch::compare(dirs);
    if (*replay_cmd) {
      if (replay_request.law.empty() && !replay_view) {
        std::fprintf(stderr, "hil replay: give --controller LAW (a regression check), --view (play it back), or both\n");
        return 2;
      }
      int status = 0;
      if (!replay_request.law.empty()) {
        if (replay_tolerance >= 0) replay_request.tolerance = replay_tolerance;
        status = supervisor::print_replay(replay_request, supervisor::replay(replay_request));
      }
      if (!replay_view) return status;
            std::vector<std::string> args{launch::view_binary(), "--replay", replay_request.run, "--speed", launch::exact_number(replay_speed),
                                    "--port", std::to_string(replay_port)};
      return launch::exec_program(args, "hil replay");
    }
    if (*batch_cmd) {
      batch_request.report = !batch_no_report;
      batch_request.batch_binary = std::string(HIL_BUILD_DIR) + "/supervisor/hil-batch";
      batch_request.stop_requested = [] { return dds::stop_requested(); };
      spdlog::set_level(spdlog::level::warn);  // checking every run's plan would say each one
      try {
        return supervisor::run_batch(batch_request);
      } catch (const supervisor::ScenarioError& e) {
        std::fprintf(stderr, "hil batch: %s\n", e.what());
        return 2;
      }
    }
    if (*reproduce_cmd) return launch::reproduce(set_name, sets_path, set_out, pinned_domain, log_level, reproduce_in_process);
  } catch (const supervisor::RunError& e) {
    std::fprintf(stderr, "hil: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil: %s\n", e.what());
    return 2;
  }
  return 0;
}
