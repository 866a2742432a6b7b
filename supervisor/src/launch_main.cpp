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

#include "hil/dds/node.hpp"
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/robots/robot.hpp"
#include "hil/robots/spider4.hpp"
#include "hil/supervisor/paper_comparison.hpp"
#include "hil/supervisor/batch_sweep.hpp"
#include "hil/supervisor/run_plan.hpp"
#include "hil/supervisor/run_registry.hpp"
#include "hil/supervisor/replay.hpp"
#include "hil/supervisor/run_outcome.hpp"
#include "hil/supervisor/run_recovery.hpp"
#include "hil/supervisor/topic_record.hpp"
#include "hil/supervisor/run_tools.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/security_folder.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "plant_node.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include "hil/yaml/strict.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;


// The local time now, in a strftime format.
std::string local_time(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::ostringstream os;
  os << std::put_time(std::localtime(&now), format);
  return os.str();
}
std::string timestamp() { return local_time("%Y%m%d-%H%M%S"); }

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

// The program as the planner process will take it, checked before any process starts, by the
// same code the planner runs. Throws the planner's error, which names the program's line.
void check_program(const supervisor::Scenario& s) { (void)supervisor::plan_scenario(s); }

struct Child {
  std::string name;
  std::string role;
  std::unique_ptr<supervisor::Subprocess> process;
};

// The binary of each role of a run (the build folder is named for the role).
std::string node_binary(const std::string& role) { return std::string(HIL_BUILD_DIR) + "/" + role + "/hil-" + role; }

// One process of a scenario's run: its node name, role and command line (argv[0] is the binary).
struct NodeCommand {
  std::string name;
  std::string role;
  std::vector<std::string> argv;
};

// The node options every process of a run gets (dds::add_node_options).
std::vector<std::string> node_options(const std::string& vendor, int domain, const std::string& name,
                                      const std::string& log_level, const std::string& run_id,
                                      const std::string& security) {
  std::vector<std::string> o{"--dds", vendor, "--domain", std::to_string(domain), "--name", name, "--log-level",
                             log_level, "--run-id", run_id};
  if (!security.empty()) o.insert(o.end(), {"--security", security});
  return o;
}

// The scheduling a real-time run's processes get: what the scenario asks
// (`realtime_scheduling`), cut down to what this launcher may grant. Lockstep runs ask for
// nothing: their numbers do not depend on it.
// Every process the launcher starts gets SCHED_FIFO, not only the plant and the controllers:
// the plant's records flow-control it through the supervisor's reliable reader, so a starved
// supervisor stalls the plant. Measured here (SPIDER4 at 2.5 kHz, two controllers, Fast DDS;
// the run alone takes most of both cores): plant and controllers on SCHED_FIFO 20 with the
// supervisor on normal scheduling, the supervisor lost the plant 0.41 s into the run ("plant
// fell silent"); the whole run on SCHED_FIFO 20, beside two busy loops, tracked to 14.2 um.
// The memory lock is asked of the plant and the controllers, which have the option.
// One priority for all, not a ladder (`hil bench failover --kills 8 --signals kill --pairings
// fastdds,mixed`, 2026-12-18): the plant 2 above the controllers and the observers braked the
// plant in 15 of 16 runs (a fifth of the answers late from the start); the controllers 2 above, the
// plant 1 above the observers, gave the same late shares (3-4 %) and takeovers (2 periods median)
// as one priority, and a killed controller's teardown, now above the plant, stalled its loop
// 8-27 ms (median of the runs' worst tick) against 0.9-1.6 ms.
struct Scheduling {
  int fifo_priority = 0;     // granted SCHED_FIFO priority; 0: normal scheduling
  bool lock_memory = false;  // mlockall granted (and asked of the processes)
  std::vector<int> cpus;     // granted placement; empty: the kernel's
  std::string report;        // what was asked, granted and refused, for the terminal
  nlohmann::json record;     // the same for summary.json
};

Scheduling plan_scheduling(const supervisor::Scenario& s) {
  Scheduling out;
  const auto& spec = s.realtime_scheduling;
  if (s.timing != "realtime" || spec.policy == "other") {
    out.report = s.timing != "realtime" ? "" : "real-time scheduling: none asked (realtime_scheduling.policy: other)";
    out.record = {{"asked", s.timing != "realtime" ? "nothing (lockstep)" : "nothing (policy other)"},
                  {"fifo_priority", 0}, {"memory_locked", false}, {"cpus", nlohmann::json::array()},
                  {"refused", nlohmann::json::array()}};
    return out;
  }
  const supervisor::SchedulingProbe probe = supervisor::probe_scheduling(spec.priority, spec.lock_memory, spec.cpus);
  std::vector<std::string> granted, refused;
  const std::string fifo = "SCHED_FIFO priority " + std::to_string(spec.priority);
  if (probe.fifo.empty()) {
    out.fifo_priority = spec.priority;
    granted.push_back(fifo);
  } else {
    refused.push_back(fifo + ": " + probe.fifo);
  }
  if (spec.lock_memory) {
    if (probe.memory_lock.empty()) {
      out.lock_memory = true;
      granted.push_back("memory locked (plant, controllers)");
    } else {
      refused.push_back("memory lock: " + probe.memory_lock);
    }
  }
  std::string cpu_list;
  for (const int c : spec.cpus) cpu_list += (cpu_list.empty() ? "" : ",") + std::to_string(c);
  if (!spec.cpus.empty()) {
    if (probe.cpus.empty()) {
      out.cpus = spec.cpus;
      granted.push_back("on CPUs " + cpu_list);
    } else {
      refused.push_back("CPUs " + cpu_list + ": " + probe.cpus);
    }
  }
  const auto join = [](const std::vector<std::string>& v) {
    std::string t;
    for (const auto& x : v) t += (t.empty() ? "" : ", ") + x;
    return t;
  };
  out.report = "real-time scheduling of the run's processes: " +
               (granted.empty() ? std::string("normal scheduling") : join(granted)) +
               (refused.empty() ? "" : "; refused: " + join(refused));
  out.record = {{"asked", fifo + (spec.lock_memory ? ", memory locked" : "") + (cpu_list.empty() ? "" : ", CPUs " + cpu_list)},
                {"fifo_priority", out.fifo_priority}, {"memory_locked", out.lock_memory}, {"cpus", out.cpus},
                {"refused", refused}};
  return out;
}

// `security`: the run's security folder (RunInfo::security), empty when unsecured.
std::vector<NodeCommand> node_commands(const supervisor::Scenario& s, int domain, const std::string& run_id,
                                       const std::string& security,
                                       const std::string& log_level, const Scheduling& sched) {
  const auto common = [&](const std::string& vendor, const std::string& name) {
    return node_options(vendor, domain, name, log_level, run_id, security);
  };
  std::vector<NodeCommand> commands;
  {
    plant::PlantOptions o = supervisor::plant_options(s);
    // The plant's own report of its stepping thread's scheduling and memory lock.
    o.rt_priority = sched.fifo_priority;
    std::vector<std::string> a{node_binary("plant")};
    for (auto& arg : plant::plant_arguments(o)) a.push_back(std::move(arg));
    auto c = common(s.plant_dds, "plant");
    a.insert(a.end(), c.begin(), c.end());
    commands.push_back({"plant", "plant", a});
  }
  {
    std::vector<std::string> a{node_binary("planner"), "--robot", s.robot, "--program", s.program};
    if (s.feed_mm_min) a.insert(a.end(), {"--feed-mm-min", fmt_double(*s.feed_mm_min)});
    auto c = common(s.planner_dds, "planner");
    a.insert(a.end(), c.begin(), c.end());
    commands.push_back({"planner", "planner", a});
  }
  for (const auto& ctl : s.controllers) {
    std::vector<std::string> a{node_binary("controller"), "--robot", s.robot, "--law", ctl.law,
                               "--strength", std::to_string(ctl.strength), "--timing", s.timing,
                               "--step-timeout", fmt_double(s.step_timeout_s)};
    if (!ctl.gains.empty()) a.insert(a.end(), {"--gains", ctl.gains});
    if (sched.fifo_priority > 0) {
      a.insert(a.end(), {"--rt-policy", "fifo", "--rt-priority", std::to_string(sched.fifo_priority)});
    }
    if (sched.lock_memory) a.push_back("--lock-memory");
    // Every controller gets the whole schedule: the loser withholds its answer at the swap step.
    for (const auto& sw : s.swaps) {
      a.insert(a.end(), {"--swap-at", fmt_double(sw.at_s) + ":" + sw.to + ":" + std::to_string(sw.strength)});
    }
    auto c = common(ctl.dds, ctl.name);
    a.insert(a.end(), c.begin(), c.end());
    commands.push_back({ctl.name, "controller", a});
  }
  return commands;
}

// A command line as a user types it, quoted where the shell needs it.
std::string shell_line(const std::vector<std::string>& words) {
  std::string line;
  for (const auto& w : words) {
    const bool plain = !w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                         "0123456789-_./:=+,@%") == std::string::npos;
    std::string q = w;
    if (!plain) {
      q = "'";
      for (char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      q += "'";
    }
    line += (line.empty() ? "" : " ") + q;
  }
  return line;
}

// The run's domain, held until the launcher and every process it started have exited: the
// pinned one (--domain, HIL_DOMAIN_ID, the scenario's `domain`), else the first free one.
supervisor::DomainLease lease_domain(const supervisor::Scenario& s, const std::string& out,
                                     std::optional<int> pinned_domain) {
  supervisor::RunInfo info;
  info.name = fs::path(out).filename().string();
  // Unique among the runs going on (a pid is), readable, and within the wire's bound.
  info.run_id = info.name.substr(0, wire::kRunIdLength - 12) + "." + std::to_string(::getpid());
  info.pid = ::getpid();
  info.scenario = fs::absolute(s.file).string();
  info.out = fs::absolute(out).string();
  info.started = local_time("%Y-%m-%dT%H:%M:%S");
  info.supervisor_dds = s.supervisor_dds;
  if (s.security) info.security = s.security_folder;  // absolute (load_scenario)
  if (!pinned_domain && s.domain) pinned_domain = s.domain;
  return pinned_domain ? supervisor::DomainLease::pinned(*pinned_domain, info)
                       : supervisor::DomainLease::first_free(info);
}

// The live view of a run (hil-view), beside its processes: started before them, so that its
// readers are matched before the plant's first record; stopped with the run, or, when a user
// at a terminal may still be looking, kept serving the final state until Ctrl-C.
struct LiveViewProcess {
  std::unique_ptr<supervisor::Subprocess> process;
  std::string url;

  static std::string binary() { return std::string(HIL_BUILD_DIR) + "/supervisor/hil-view"; }
  // The run's last lines are printed; what the view says goes to its log.
  void linger() {
    if (!process) return;
    if (::isatty(STDIN_FILENO) && !dds::stop_requested() && process->running()) {
      std::printf("hil run: the live view keeps the run's final state at %s; Ctrl-C stops it\n", url.c_str());
      std::fflush(stdout);
      while (!dds::stop_requested() && process->running()) std::this_thread::sleep_for(100ms);
    }
    stop();
  }
  void stop() {
    if (!process || !process->running()) return;
    process->signal(SIGTERM);
    if (!process->wait(3000ms)) process->signal(SIGKILL);
    (void)process->wait(2000ms);
  }
  ~LiveViewProcess() { stop(); }
};

// Fast DDS 2.9 and Cyclone DDS 0.10 cannot always complete a secure handshake: when the Fast DDS
// participant initiates (which of a pair does depends on their GUIDs), it proposes DH+MODP-2048-256
// and sends its public key as raw big-endian bytes, which Cyclone DDS reads as ASN.1 and drops
// ("Failed to convert octet sequence to ASN1 integer", cyclonedds#1547, Fast-DDS#3802); the
// participants then never match. Measured on 8 mixed layouts of a secured run (deploy/security/
// README.md): 5 hung at discovery, 3 ran. So a secured run keeps to one vendor. Empty: it does.
std::string secured_vendor_mix(const supervisor::Scenario& s) {
  std::vector<std::pair<std::string, std::string>> processes{
      {"plant", s.plant_dds}, {"planner", s.planner_dds}, {"supervisor", s.supervisor_dds}};
  for (const auto& c : s.controllers) processes.emplace_back(c.name, c.dds);
  for (const auto& p : processes) {
    if (p.second == processes.front().second) continue;
    return "a secured run needs every process on one DDS vendor, but the plant is on " + processes.front().second +
           " and " + p.first + " on " + p.second +
           ": a Fast DDS 2.9 participant that starts the secure handshake with a Cyclone DDS 0.10 one sends a "
           "Diffie-Hellman key Cyclone cannot read (\"Failed to convert octet sequence to ASN1 integer\", "
           "cyclonedds#1547), and which of the two starts it depends on their GUIDs, so the run may never "
           "discover its processes; put them all on fastdds or all on cyclonedds";
  }
  return {};
}

int run(const std::string& scenario_path, const std::vector<std::string>& sets, std::string out,
        std::optional<int> pinned_domain, const std::string& log_level, const std::vector<std::string>& external,
        double wait_external_s, std::optional<int> view_port = std::nullopt) {
  supervisor::Scenario s;
  try {
    std::vector<supervisor::ScenarioOverride> overrides;
    for (const auto& text : sets) overrides.push_back(supervisor::parse_override(text));
    s = supervisor::load_scenario(scenario_path, overrides);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil run: %s\n", e.what());
    return 2;
  }
  try {
    check_program(s);  // a program the planner would refuse is refused before anything starts
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil run: %s: 'program': %s\n", s.file.c_str(), e.what());
    return 2;
  }
  if (s.security) {
    if (const std::string mixed = secured_vendor_mix(s); !mixed.empty()) {
      std::fprintf(stderr, "hil run: %s: 'security': %s\n", s.file.c_str(), mixed.c_str());
      return 2;
    }
    try {
      supervisor::ensure_security_folder(s.security_folder);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil run: %s: 'security': %s\n", s.file.c_str(), e.what());
      return 2;
    }
  }
  if (out.empty()) out = (fs::path(supervisor::project_root()) / "results" / (s.name + "-" + timestamp())).string();
  std::optional<supervisor::DomainLease> lease;
  try {
    lease.emplace(lease_domain(s, out, pinned_domain));
  } catch (const supervisor::RunError& e) {
    std::fprintf(stderr, "hil run: %s\n", e.what());
    return 2;
  }
  const int domain = lease->info().domain;
  const std::string& run_id = lease->info().run_id;
  const Scheduling sched = plan_scheduling(s);
  const std::vector<NodeCommand> commands = node_commands(s, domain, run_id, lease->info().security, log_level, sched);
  for (const auto& name : external) {
    const bool known = std::any_of(commands.begin(), commands.end(), [&](const NodeCommand& c) { return c.name == name; });
    if (!known) {
      std::string names;
      for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.name;
      std::fprintf(stderr, "hil run: --external %s: not a process of %s (its processes: %s)\n", name.c_str(),
                   s.file.c_str(), names.c_str());
      return 2;
    }
  }
  fs::create_directories(fs::path(out) / "logs");
  std::ofstream(fs::path(out) / supervisor::kRunFile) << supervisor::to_json(lease->info());
  std::printf("hil run: %s (%s, %s, %s) on DDS domain %d -> %s\n", s.name.c_str(), s.robot.c_str(),
              s.controllers.front().law.c_str(), s.timing.c_str(), domain, out.c_str());
  if (!sched.report.empty()) std::printf("%s\n", sched.report.c_str());
  if (s.security) {
    std::printf("DDS Security: every process authenticated against %s/identity_ca.pem, discovery and data "
                "encrypted, each role held to its signed permissions\n",
                s.security_folder.c_str());
  }

  LiveViewProcess view;
  if (view_port) {
    std::vector<std::string> view_argv{LiveViewProcess::binary(), "--scenario", s.file, "--results", out,
                                       "--port", std::to_string(*view_port)};
    const std::vector<std::string> c = node_options(s.supervisor_dds, domain, "hil-view", log_level, run_id, lease->info().security);
    view_argv.insert(view_argv.end(), c.begin(), c.end());
    supervisor::Subprocess::Options vo;
    vo.stderr_file = (fs::path(out) / "logs" / "view.log").string();
    view.process = std::make_unique<supervisor::Subprocess>(view_argv, vo);
    if (auto line = view.process->wait_for_line("live view: ", 10000ms)) {
      view.url = line->substr(line->find("http"));
      std::printf("%s\n", line->c_str());
    } else {
      std::fprintf(stderr, "hil run: the live view did not start (log: %s/logs/view.log); the run goes on without it\n",
                   out.c_str());
      view.stop();
      view.process.reset();
    }
  }

  std::vector<Child> children;
  for (const auto& c : commands) {
    if (std::find(external.begin(), external.end(), c.name) != external.end()) {
      // Started by the user, on this host or another: the exact command, for that host's shell.
      std::vector<std::string> words{"hil", "node", c.role};
      words.insert(words.end(), c.argv.begin() + 1, c.argv.end());
      std::printf("external %s: %s\n", c.name.c_str(), shell_line(words).c_str());
      continue;
    }
    supervisor::Subprocess::Options o;
    o.capture_stdout = false;
    o.stderr_file = (fs::path(out) / "logs" / (c.name + ".log")).string();
    o.fifo_priority = sched.fifo_priority;
    o.cpus = sched.cpus;
    children.push_back({c.name, c.role, std::make_unique<supervisor::Subprocess>(c.argv, o)});
  }
  if (!external.empty()) {
    std::printf("hil run: waiting up to %.0f s for the external process(es) to appear on domain %d\n", wait_external_s,
                domain);
  }
  std::fflush(stdout);
  std::vector<std::string> sup_argv{node_binary("supervisor"), "--scenario", s.file, "--out", out};
  for (const auto& o : s.overrides) sup_argv.insert(sup_argv.end(), {"--set", o.key + "=" + o.value});
  {
    const std::vector<std::string> c = node_options(s.supervisor_dds, domain, "supervisor", log_level, run_id, lease->info().security);
    sup_argv.insert(sup_argv.end(), c.begin(), c.end());
    if (!external.empty()) sup_argv.insert(sup_argv.end(), {"--discovery-timeout", fmt_double(wait_external_s)});
    sup_argv.insert(sup_argv.end(), {"--scheduling", sched.record.dump()});
  }
  supervisor::Subprocess::Options so;
  so.stderr_file = (fs::path(out) / "logs" / "supervisor.log").string();
  so.fifo_priority = sched.fifo_priority;
  so.cpus = sched.cpus;
  auto sup = std::make_unique<supervisor::Subprocess>(sup_argv, so);

  // Relay the supervisor's progress and summary; notice processes that die on their own.
  const auto processes_started = Clock::now();
  std::optional<int> sup_status;
  std::vector<std::string> died;
  std::vector<supervisor::ProcessExit> exits;  // the deaths during the run, for summary.json
  std::optional<Clock::time_point> first_death;
  std::optional<Clock::time_point> results_written;
  std::string first_dead;
  bool interrupted = false;
  bool stopped_by_user = false;
  for (;;) {
    if (auto line = sup->read_line(200ms)) {
      std::printf("%s\n", line->c_str());
      std::fflush(stdout);
      if (line->find("  results in ") == 0) results_written = Clock::now();
    }
    // Its results are written: a supervisor that does not exit soon after is stuck leaving.
    if (results_written && Clock::now() - *results_written > 15s && sup->running()) {
      std::fprintf(stderr, "hil run: the supervisor did not exit after writing its results; killing it\n");
      sup->signal(SIGKILL);
    }
    if (!sup->running()) {
      while (auto line = sup->read_line(50ms)) std::printf("%s\n", line->c_str());
      sup_status = sup->wait(0ms);
      // Killed, or died of a fault before it could finish (its own failures exit 1 after writing
      // summary.json): a death of the run's recorder.
      if (sup_status.value_or(-1) > 128 && !interrupted) {
        exits.push_back({"supervisor", "supervisor", *sup_status,
                         std::chrono::duration<double>(Clock::now() - processes_started).count(), false});
      }
      break;
    }
    for (auto& c : children) {
      if (!c.process->running() && std::find(died.begin(), died.end(), c.name) == died.end()) {
        died.push_back(c.name);
        const int code = c.process->wait(0ms).value_or(-1);
        std::fprintf(stderr, "hil run: %s exited with status %d (log: %s/logs/%s.log)\n", c.name.c_str(), code,
                     out.c_str(), c.name.c_str());
        // Status 0 is a node leaving after RUN_SHUTDOWN; anything else is a death during the run.
        // A dead controller with another one still running is a failover, which the run rides
        // through (the plant records who it applies; the verdict names the change).
        const bool standby_left =
            c.role == "controller" && std::any_of(children.begin(), children.end(), [&](Child& other) {
              return other.role == "controller" && other.name != c.name && other.process->running();
            });
        if (code != 0 && !interrupted) {
          exits.push_back({c.name, c.role, code, std::chrono::duration<double>(Clock::now() - processes_started).count(),
                           standby_left});
        }
        if (code != 0 && standby_left) {
          std::fprintf(stderr, "hil run: controller %s died; the run goes on with the others\n", c.name.c_str());
        } else if (code != 0 && !first_death) {
          first_death = Clock::now();
          first_dead = c.name;
        }
      }
    }
    // A process died during the run: give the plant time to brake and the supervisor time to
    // record it, then end the run.
    if (first_death && !interrupted && Clock::now() - *first_death > 5s) {
      interrupted = true;
      std::fprintf(stderr, "hil run: %s died during the run; stopping every process\n", first_dead.c_str());
      sup->signal(SIGTERM);
    }
    if (dds::stop_requested() && !interrupted) {
      interrupted = true;
      stopped_by_user = true;
      std::fprintf(stderr, "hil run: interrupted, stopping every process\n");
      sup->signal(SIGTERM);
    }
  }
  // Every node got RUN_SHUTDOWN from the supervisor; give them a moment, then insist.
  const auto stop_all = [&](int signo, std::chrono::milliseconds grace) {
    for (auto& c : children) {
      if (c.process->running()) c.process->signal(signo);
    }
    const auto end = Clock::now() + grace;
    for (auto& c : children) {
      while (c.process->running() && Clock::now() < end) std::this_thread::sleep_for(20ms);
    }
  };
  stop_all(0, 5s);
  stop_all(SIGTERM, 5s);
  stop_all(SIGKILL, 2s);

  // Plots and report (python3 with matplotlib, from Debian).
  const std::string report_cmd = "/usr/bin/python3 '" + supervisor::project_root() + "/supervisor/report.py' '" + out + "'";
  // A run without its report is not a finished run: the status says so, the records stay.
  if (!fs::exists(fs::path(out) / "summary.json")) {
    // The recorder died with the supervisor (a kill). The record commits as it goes, so the
    // figures up to its last commit can still be made from it.
    const std::string why = supervisor::death_text("supervisor", sup_status.value_or(-1));
    std::string kept;
    try {
      kept = supervisor::recover_results(s, out, why);
    } catch (const std::exception& e) {
      kept = std::string("nothing to recover: ").append(e.what());
    }
    std::fprintf(stderr, "hil run: %s, before writing summary.json; %s\n", why.c_str(), kept.c_str());
    if (!fs::exists(fs::path(out) / "summary.json")) {
      view.linger();
      return supervisor::exit_status(stopped_by_user ? supervisor::RunOutcome::interrupted
                                                     : supervisor::RunOutcome::process_fault);
    }
  }
  if (!exits.empty()) {
    try {
      supervisor::record_process_exits(out, exits);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil run: cannot add the processes' exits to %s/summary.json: %s\n", out.c_str(), e.what());
    }
  }
  const bool report_made = std::system(report_cmd.c_str()) == 0;
  if (!report_made) {
    std::fprintf(stderr,
                 "hil run: supervisor/report.py failed on %s: summary.json and signals.csv are kept, report.md and "
                 "the plots are missing or incomplete\n",
                 out.c_str());
  }
  const int status = sup_status.value_or(1);
  if (status != 0) std::fprintf(stderr, "hil run: the run FAILED (supervisor status %d); logs in %s/logs\n", status, out.c_str());
  view.linger();
  // The exit status names how the run ended (run_outcome.hpp). The supervisor cannot know that
  // the stop it was sent followed a death the launcher saw.
  supervisor::RunOutcome outcome = supervisor::RunOutcome::process_fault;
  try {
    std::ifstream in(fs::path(out) / "summary.json");
    outcome = supervisor::outcome_named(nlohmann::json::parse(in).value("outcome", std::string()));
  } catch (const std::exception&) {
  }
  if (!first_dead.empty() && outcome == supervisor::RunOutcome::interrupted && !stopped_by_user) {
    outcome = supervisor::RunOutcome::process_fault;
  }
  if (status != 0 && outcome == supervisor::RunOutcome::ok) outcome = supervisor::RunOutcome::process_fault;
  const int code = supervisor::exit_status(outcome);
  if (code == 0 && !report_made) return supervisor::kExitReportFailed;
  return code;
}

// `hil ps`: the runs going on this machine.
int ps() {
  const auto runs = supervisor::running_runs();
  if (runs.empty()) {
    std::printf("no HIL run is going on this machine\n");
    return 0;
  }
  std::printf("%-6s %-32s %-8s %-19s %-34s %s\n", "domain", "name", "pid", "started", "scenario", "results");
  for (const auto& r : runs) {
    const bool launcher_alive = r.pid > 0 && (::kill(static_cast<pid_t>(r.pid), 0) == 0 || errno == EPERM);
    std::printf("%-6d %-32s %-8ld %-19s %-34s %s%s\n", r.domain, r.name.empty() ? "(starting)" : r.name.c_str(), r.pid,
                r.started.c_str(), fs::path(r.scenario).filename().c_str(), r.out.c_str(),
                launcher_alive || r.name.empty() ? "" : "  (launcher gone; its processes still hold the domain)");
  }
  return 0;
}

using supervisor::ToolTarget;
using supervisor::tool_target;

// Becomes `args` (argv[0] the binary's path); returns 2, saying so as `tool`, if it cannot.
int exec_program(std::vector<std::string> args, const char* tool) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  ::execv(args.front().c_str(), argv.data());
  std::fprintf(stderr, "%s: cannot start %s: %s\n", tool, args.front().c_str(), std::strerror(errno));
  return 2;
}

// The vendor a tool speaks: the one asked, else the run's supervisor's (a secured run keeps to one
// vendor: secured_vendor_mix), else Fast DDS.
std::string tool_vendor(const std::string& asked, const supervisor::ToolTarget& target) {
  if (!asked.empty()) return asked;
  return target.vendor.empty() ? std::string("fastdds") : target.vendor;
}

// A short-lived participant that tells the running supervisor to do something, and waits until
// the supervisor's status says it was done (supervisor::send_request, which hil-view's buttons
// use too).
int tool_send(const std::string& vendor, const ToolTarget& target, const wire::RunControl& rc) {
  dds::NodeOptions o;
  o.vendor = vendor;
  o.domain_id = target.domain;
  o.name = "hil-tool";
  o.log_level = "warn";
  dds::setup_logging(o);
  auto p = dds::Participant::create(dds::parse_vendor(vendor), supervisor::tool_participant(target));
  const supervisor::ToolResult r = supervisor::send_request(*p, target, rc);
  std::fprintf(r.status == 0 ? stdout : stderr, "hil: %s\n", r.message.c_str());
  return r.status;
}

int inject(const std::string& vendor, const ToolTarget& target, const std::vector<double>& force,
           const std::vector<double>& torque, double duration) {
  auto p = dds::Participant::create(dds::parse_vendor(vendor), supervisor::tool_participant(target));
  const supervisor::ToolResult r = supervisor::inject_wrench(*p, target, {force[0], force[1], force[2]},
                                                             {torque[0], torque[1], torque[2]}, duration);
  std::fprintf(r.status == 0 ? stdout : stderr, "hil inject: %s\n", r.message.c_str());
  return r.status;
}

int stop(const std::string& vendor, const ToolTarget& target) {
  auto p = dds::Participant::create(dds::parse_vendor(vendor), supervisor::tool_participant(target));
  const supervisor::ToolResult r = supervisor::stop_run(*p, target);
  std::fprintf(r.status == 0 ? stdout : stderr, "hil stop: %s\n", r.message.c_str());
  return r.status;
}

int compare(const std::vector<std::string>& dirs) {
  std::printf("%-28s %-8s %-11s %-9s %12s %12s %12s %12s %8s\n", "run", "robot", "law", "feed", "RMSE_C um",
              "MSE_C um", "RMSE_J", "MSE_J", "ok");
  for (const auto& d : dirs) {
    std::ifstream in(fs::path(d) / "summary.json");
    if (!in) {
      std::fprintf(stderr, "hil compare: %s/summary.json not found\n", d.c_str());
      return 2;
    }
    nlohmann::json s;
    try {
      in >> s;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil compare: %s/summary.json: %s\n", d.c_str(), e.what());
      return 2;
    }
    const std::string feed = s["feed_mm_min"].is_null() ? "program" : std::to_string(s["feed_mm_min"].get<int>());
    std::printf("%-28s %-8s %-11s %-9s %12.3f %12.3f %12.6g %12.6g %8s\n", fs::path(d).filename().c_str(),
                s.value("robot", "?").c_str(), s["controllers"][0].value("law", "?").c_str(), feed.c_str(),
                s.value("rmse_cartesian_m", 0.0) * 1e6, s.value("mse_cartesian_m", 0.0) * 1e6,
                s.value("rmse_joint", 0.0), s.value("mse_joint", 0.0), s.value("ok", false) ? "yes" : "no");
  }
  return 0;
}

// One run of a paper's experiment set: its scenario (absolute), robot and the paper's figures
// (one value, or a range [low, high]).
struct SetRun {
  std::string scenario;
  std::string robot;
  std::map<std::string, std::vector<double>> paper;
};
struct PaperSet {
  std::string title;
  std::vector<std::string> sets;    // KEY=VALUE edits of every run's scenario (the set's `set:`)
  std::vector<std::string> sweeps;  // KEY=V1,V2,...: every run once per value (a study's `sweep:`)
  std::size_t combinations = 1;     // runs per scenario: the product of the sweeps' lengths
  std::vector<SetRun> runs;
};

struct SetsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads and checks one set of a sets file before any run starts: every key the rows need is
// there, every scenario loads and its program plans. Scenario paths are relative to the file.
// Throws SetsError naming the file, the line and the field (set.runs[i].key) expected.
PaperSet read_paper_set(const fs::path& sets_file, const std::string& set_name) {
  return yaml::rethrow_as<SetsError>([&] {
    const std::string file = sets_file.string();
    const yaml::Document doc = yaml::Document::load_file(file, "sets file");
    yaml::Map sets = doc.root().map("a mapping of set names to sets");
    std::string names;
    for (const auto& e : sets.entries()) names += (names.empty() ? "" : ", ") + e.key;
    if (!sets.has(set_name)) sets.fail("no set '" + set_name + "' (sets: " + names + ")");
    yaml::Map set = sets[set_name].map("a mapping with 'title', 'runs' and, if it changes them, 'set' or 'sweep'");
    set.only({"title", "runs", "set", "sweep"});
    PaperSet out;
    const yaml::Value title = set["title"];
    out.title = title.text();
    title.require(!out.title.empty(), "expected the set's title");
    // Scenario keys every run of the set changes, as `hil run --set` does (the same scenario
    // files serve the calibrated and the uncalibrated machine).
    std::vector<supervisor::ScenarioOverride> overrides;
    if (const yaml::Value edits = set["set"]) {
      yaml::Map m = edits.map("a mapping of scenario keys (dotted, e.g. plant.geometry_offset_m) to values");
      for (auto& [key, value] : m.entries()) {
        overrides.push_back({key, value.text()});
        out.sets.push_back(key + "=" + overrides.back().value);
      }
    }
    // A study beyond the papers: every run once per value of each swept key, in one process.
    if (const yaml::Value sweep = set["sweep"]) {
      yaml::Map m = sweep.map("a mapping of scenario keys to lists of values, e.g. {plant.geometry_offset_m: [0, 1e-6]}");
      for (auto& [key, values] : m.entries()) {
        values.require(values.is_sequence() && values.size() > 0, "expected a list of values");
        std::string list;
        for (std::size_t i = 0; i < values.size(); ++i) list.append(i == 0 ? "" : ",").append(values.item(i).text());
        out.sweeps.push_back(key + "=" + list);
        overrides.push_back({key, values.item(0).text()});  // the runs' checks below, with the first value
        out.combinations *= values.size();
      }
    }
    const bool study = !out.sweeps.empty();
    const yaml::Value runs = set["runs"];
    if (!runs || !runs.is_sequence() || runs.size() == 0) {
      runs.fail("expected a list of runs, each {scenario: FILE, paper: {...}}");
    }
    std::map<std::string, std::size_t> stems;  // each run's results folder is named for its scenario
    for (std::size_t i = 0; i < runs.size(); ++i) {
      yaml::Map r = runs.item(i).map("a mapping {scenario: FILE, paper: {...}}");
      r.only({"scenario", "paper"});
      const yaml::Value scenario = r["scenario"];
      SetRun run;
      const std::string relative = scenario.text();
      scenario.require(!relative.empty(), "expected a scenario file, relative to " + file);
      run.scenario = (sets_file.parent_path() / relative).lexically_normal().string();
      const std::string stem = fs::path(run.scenario).stem().string();
      if (const auto [it, fresh] = stems.emplace(stem, i); !fresh) {
        scenario.fail(stem + " is also runs[" + std::to_string(it->second) +
                      "]'s name; their results folders would be the same");
      }
      supervisor::Scenario s;
      try {
        s = supervisor::load_scenario(run.scenario, overrides);
        check_program(s);
      } catch (const std::exception& e) {
        scenario.fail(e.what());
      }
      run.robot = s.robot;
      const std::string for_run = " for this run (" + stem + ", " + s.robot + ")";
      const auto& keys = supervisor::paper_criteria(s.robot);
      std::vector<std::string> known;
      std::string required;
      for (const auto& pk : keys) {
        known.emplace_back(pk.key);
        if (pk.required) required += (required.empty() ? "" : ", ") + std::string(pk.key);
      }
      if (study && !r["paper"]) {  // a study's run may have no figure of the papers to stand beside
        out.runs.push_back(std::move(run));
        continue;
      }
      yaml::Map paper = r["paper"].map("the paper's figures" + for_run + ", a mapping with " + required);
      paper.only(known);
      for (auto& [key, value] : paper.entries()) {
        const auto pk = std::find_if(keys.begin(), keys.end(), [&](const auto& k) { return key == k.key; });
        if (pk->range) {
          const std::vector<double> range = value.numbers(2, "[low, high]");
          value.require(range[0] <= range[1], "expected [low, high] with low <= high");
          run.paper[key] = range;
        } else {
          run.paper[key] = {value.number()};
        }
      }
      for (const auto& pk : keys) {
        if (pk.required && !run.paper.count(pk.key)) {
          paper[pk.key].fail("missing (expected the paper's " + std::string(pk.what) + for_run + ")");
        }
      }
      out.runs.push_back(std::move(run));
    }
    return out;
  });
}

// Runs one of the papers' experiment sets and prints our figures beside the paper's.
int reproduce(const std::string& set_name, const std::string& sets_path, const std::string& out_root,
              std::optional<int> pinned_domain, const std::string& log_level, bool in_process) {
  const fs::path sets_file =
      sets_path.empty() ? fs::path(supervisor::project_root()) / "supervisor" / "scenarios" / "papers" / "sets.yaml"
                        : fs::path(sets_path);
  PaperSet set;
  try {
    set = read_paper_set(sets_file, set_name);
  } catch (const SetsError& e) {
    std::fprintf(stderr, "hil reproduce: %s\n", e.what());
    return 2;
  }
  const std::string root = out_root.empty()
                               ? (fs::path(supervisor::project_root()) / "results" / (set_name + "-" + timestamp())).string()
                               : out_root;
  if (!set.sweeps.empty() && !in_process) {
    // Same numbers in one process as over DDS (lockstep), in a fraction of the time.
    std::printf("hil reproduce: %s sweeps %zu runs: in one process (as with --batch)\n", set_name.c_str(),
                set.runs.size() * set.combinations);
    in_process = true;
  }
  struct Row {
    const SetRun* run;
    std::optional<nlohmann::json> ours;
    int status;
    std::string out;    // its results folder
    std::string label;  // its scenario's name, and in a study the swept values it ran with
  };
  std::vector<Row> rows;
  // A run as it ended: its summary.json, if it wrote one that parses.
  const auto add_row = [&](const SetRun& run, int status, const std::string& out) {
    Row row{&run, std::nullopt, status, out, fs::path(run.scenario).stem().string()};
    if (std::ifstream in(fs::path(out) / "summary.json"); in) {
      try {
        row.ours = nlohmann::json::parse(in);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil reproduce: %s/summary.json: %s\n", out.c_str(), e.what());
      }
    }
    for (const auto& sweep : set.sweeps) {
      const std::string key = sweep.substr(0, sweep.find('='));
      if (!row.ours || !row.ours->contains("scenario_set") || !row.ours->at("scenario_set").contains(key)) continue;
      row.label.append(" ").append(key.substr(key.rfind('.') + 1)).append("=");
      row.label.append(row.ours->at("scenario_set").at(key).get<std::string>());
    }
    rows.push_back(std::move(row));
  };
  if (in_process) {
    // The same lockstep numbers without DDS (hil batch), every run side by side.
    supervisor::BatchRequest request;
    for (const auto& r : set.runs) request.scenarios.push_back(r.scenario);
    request.sets = set.sets;  // one value each: every run once, with the set's edits
    request.sets.insert(request.sets.end(), set.sweeps.begin(), set.sweeps.end());
    request.out = root;
    request.batch_binary = std::string(HIL_BUILD_DIR) + "/supervisor/hil-batch";
    request.stop_requested = [] { return dds::stop_requested(); };
    spdlog::set_level(spdlog::level::warn);  // checking every run's plan would say each one
    std::vector<supervisor::BatchOutcome> outcomes;
    try {
      supervisor::run_batch(request, &outcomes);
    } catch (const supervisor::ScenarioError& e) {
      std::fprintf(stderr, "hil reproduce: %s\n", e.what());
      return 2;
    }
    // In run_batch's order: scenario by scenario, every combination of the sweeps for each.
    for (std::size_t i = 0; i < set.runs.size() * set.combinations && i < outcomes.size(); ++i) {
      if (outcomes[i].status >= 0) add_row(set.runs[i / set.combinations], outcomes[i].status, outcomes[i].out);
    }
  }
  for (const auto& r : set.runs) {
    if (in_process) break;
    // Ctrl-C stops the set, not only the run going: the next run would be stopped as it starts.
    if (dds::stop_requested()) break;
    const std::string out = (fs::path(root) / fs::path(r.scenario).stem()).string();
    add_row(r, run(r.scenario, set.sets, out, pinned_domain, log_level, {}, 0.0), out);
  }
  // Every figure the paper gives for a run (its tables' rows and what its figures show), ours
  // beside it with the ratio: printed, and kept in the set's folder (beside_paper.json), from
  // which supervisor/paper_figures.py draws ours in the papers' layout (beside_paper.md).
  int width = 30;  // of the run column: the longest name printed
  for (const auto& r : rows) width = std::max(width, static_cast<int>(r.label.size()));
  const auto print_beside_paper = [&](const std::vector<Row>& printed) {
    // SPIDER4's K_s back in Table II's motor-side scale: the gearhead of the shipped parameters.
    const robots::Spider4Parameters spider4 =
        robots::load_spider4_parameters(robots::default_parameter_dir() + "/spider4/spider4.yaml");
    const double gear_ratio = spider4.gear_ratio;
    const bool any = std::any_of(set.runs.begin(), set.runs.end(), [](const SetRun& r) { return !r.paper.empty(); });
    if (any) {
      std::printf("\nBeside the paper, criterion by criterion (errors from the encoders, as the paper; ratio = ours / paper)\n");
      std::printf("%-*s | %-30s | %-20s | %-20s | %s\n", width, "run", "criterion", "simulated", "paper", "ratio");
    }
    nlohmann::json record = {{"title", set.title},
                             {"gear_ratio", gear_ratio},
                             {"torque_limit_nm", spider4.parallel_torque_limit},
                             {"runs", nlohmann::json::array()}};
    record["sweep"] = nlohmann::json::array();
    for (const auto& sweep : set.sweeps) record["sweep"].push_back(sweep.substr(0, sweep.find('=')));
    for (const auto& r : printed) {
      const std::string& stem = r.label;
      const auto lines =
          supervisor::compare_with_paper(r.run->robot, r.run->paper, r.ours ? *r.ours : nlohmann::json::object(), gear_ratio);
      nlohmann::json criteria = nlohmann::json::array();
      for (const auto& l : lines) {
        std::printf("%-*s | %-30s | %-20s | %-20s | %s\n", width, stem.c_str(), l.criterion.c_str(), l.ours.c_str(),
                    l.paper.c_str(), l.ratio.c_str());
        criteria.push_back({{"key", l.key}, {"criterion", l.criterion}, {"ours", l.ours_values},
                            {"paper", l.paper_values}, {"ratio", l.ratio}});
      }
      record["runs"].push_back({{"run", stem},
                                {"scenario", fs::path(r.run->scenario).stem().string()},
                                {"folder", fs::path(r.out).filename().string()},
                                {"robot", r.run->robot},
                                {"ok", r.status == 0},
                                {"criteria", criteria}});
    }
    std::printf("\n");
    const fs::path file = fs::path(root) / "beside_paper.json";
    fs::create_directories(root);
    std::ofstream(file) << record.dump(2) << "\n";
    const std::string cmd = "/usr/bin/python3 '" + supervisor::project_root() + "/supervisor/paper_figures.py' '" + root + "'";
    std::fflush(stdout);  // the table before what the script prints
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "hil reproduce: supervisor/paper_figures.py failed on %s (beside_paper.json is kept)\n", root.c_str());
    }
  };
  const double rad2deg = 180.0 / 3.14159265358979323846;
  std::printf("\n%s\n", set.title.c_str());
  // The papers measured from the encoders through the nominal kinematics: that column first,
  // the true pose (which only a simulation knows) beside it.
  std::printf("%-*s | %-42s | %-42s | %-34s\n", width, "run", "simulated, from the encoders", "simulated, true pose",
              "paper (measured on the machine)");
  for (const auto& r : rows) {
    const auto p = [&](const char* k) { return r.run->paper.count(k) ? r.run->paper.at(k).at(0) : 0.0; };
    const auto format_ours = [&](const nlohmann::json* s, char* text, std::size_t size) {
      if (s == nullptr || !s->is_object()) return;
      const auto v = [&](const char* k) { return s->value(k, 0.0); };
      if (r.run->robot == "arrow") {
        std::snprintf(text, size, "C %.3g m, R %.3g deg, J %.3g m", v("rmse_cartesian_m"), v("rmse_rotational_deg"),
                      v("rmse_joint"));
      } else {
        std::snprintf(text, size, "J %.4f deg, C %.4f cm", v("rmse_joint") * rad2deg, v("rmse_cartesian_m") * 100);
      }
    };
    char ours[128] = "(no summary)", encoders[128] = "(no summary)", paper[128];
    format_ours(r.ours ? &*r.ours : nullptr, ours, sizeof ours);
    format_ours(r.ours && r.ours->contains("measured_from_encoders") ? &r.ours->at("measured_from_encoders") : nullptr,
                encoders, sizeof encoders);
    if (r.run->paper.empty()) {
      std::snprintf(paper, sizeof paper, "(a study: no figure of theirs)");
    } else if (r.run->robot == "arrow") {
      std::snprintf(paper, sizeof paper, "C %.3g m, R %.3g deg, J %.3g m", p("rmse_cartesian_m"),
                    p("rmse_rotational_deg"), p("rmse_joint_m"));
    } else {
      if (r.run->paper.count("rmse_cartesian_cm")) {
        std::snprintf(paper, sizeof paper, "J %.4f deg, C %.4f cm", p("rmse_joint_deg"), p("rmse_cartesian_cm"));
      } else {
        std::snprintf(paper, sizeof paper, "J %.4f deg", p("rmse_joint_deg"));
      }
    }
    std::printf("%-*s | %-42s | %-42s | %-34s%s\n", width, r.label.c_str(), encoders, ours, paper,
                r.status == 0 ? "" : "  (run FAILED)");
  }
  print_beside_paper(rows);
  std::printf("results in %s\n", root.c_str());
  if (rows.size() < set.runs.size() * set.combinations) {
    std::fprintf(stderr, "hil reproduce: interrupted after %zu of %zu runs; the others were not started\n",
                 rows.size(), set.runs.size() * set.combinations);
    return 1;
  }
  return std::all_of(rows.begin(), rows.end(), [](const Row& r) { return r.status == 0; }) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil: hardware-in-the-loop runs of ARROW and SPIDER4 over DDS"};
  app.require_subcommand(1);
  int domain = dds::default_domain_id();
  std::string vendor;  // a tool's; empty: the run's supervisor's (RunInfo::supervisor_dds)
  std::string log_level = "info";
  app.add_option("--domain", domain,
                 "DDS domain id: pins a run's domain (else it gets a free one); for the tools, the run's domain")
      ->check(CLI::Range(0, 232));

  std::string scenario, out;
  auto* run_cmd = app.add_subcommand("run", "run a scenario (default: " + supervisor::default_scenario_path() + ")");
  run_cmd->add_option("scenario", scenario, "scenario YAML");
  run_cmd->add_option("--out", out, "results folder (default: results/<scenario>-<time>)");
  std::vector<std::string> run_sets;
  run_cmd->add_option("--set", run_sets,
                      "KEY=VALUE: a scenario key changed for this run, e.g. plant.geometry_offset_m=0 (repeatable)");
  run_cmd->add_option("--log-level", log_level, "log level of every process")->capture_default_str();

  std::vector<std::string> external;
  double wait_external_s = 120.0;
  run_cmd->add_option("--external", external,
                      "a process of the scenario (plant, planner or a controller's name) that is started elsewhere, "
                      "e.g. on a real-time target; its command is printed, and the run waits for it")
      ->take_all();
  run_cmd->add_option("--wait-external", wait_external_s, "seconds to wait for the external processes")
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
      return run(scenario.empty() ? supervisor::default_scenario_path() : scenario, run_sets, out, pinned_domain, log_level,
                 external, wait_external_s,
                 run_view || run_cmd->get_option("--view-port")->count() > 0 ? std::optional<int>(view_port)
                                                                            : std::nullopt);
    }
    if (*view_cmd) {
      // Attach to a run going on: its domain, run id, scenario and results folder.
      const auto r = supervisor::find_run(view_run);
      const std::string path = LiveViewProcess::binary();
      std::vector<std::string> args{path, "--scenario", r.scenario, "--results", r.out, "--port", std::to_string(view_port)};
      const auto c = node_options(vendor.empty() ? r.supervisor_dds : vendor, explicit_domain.value_or(r.domain), "hil-view",
                                  log_level, r.run_id, r.security);
      args.insert(args.end(), c.begin(), c.end());
      std::fprintf(stderr, "hil view: run %s on DDS domain %d\n", r.name.c_str(), explicit_domain.value_or(r.domain));
      return exec_program(args, "hil view");
    }
    if (*ps_cmd) return ps();
    if (*node_cmd) {
      const std::string path = node_binary(role);
      std::vector<std::string> args{path};
      for (const auto& a : node_cmd->remaining()) args.push_back(a);
      const bool has_domain = std::find(args.begin(), args.end(), "--domain") != args.end();
      if (!node_run.empty()) {
        const auto r = supervisor::find_run(node_run);
        if (!has_domain) args.insert(args.end(), {"--domain", std::to_string(r.domain)});
        if (std::find(args.begin(), args.end(), "--run-id") == args.end()) args.insert(args.end(), {"--run-id", r.run_id});
        // A secured run admits only a node with the run's certificates.
        if (!r.security.empty() && std::find(args.begin(), args.end(), "--security") == args.end()) {
          args.insert(args.end(), {"--security", r.security});
        }
        // A controller joining a run drives the run's robot at the run's timing, unless told otherwise.
        if (role == "controller") {
          const auto sc = supervisor::load_scenario(r.scenario);
          const auto absent = [&](const char* opt) { return std::find(args.begin(), args.end(), opt) == args.end(); };
          if (absent("--robot")) args.insert(args.end(), {"--robot", sc.robot});
          if (absent("--timing")) args.insert(args.end(), {"--timing", sc.timing});
          if (absent("--step-timeout")) args.insert(args.end(), {"--step-timeout", fmt_double(sc.step_timeout_s)});
        }
        std::fprintf(stderr, "hil node: %s joins run %s on DDS domain %d\n", role.c_str(), r.name.c_str(), r.domain);
      } else if (explicit_domain && !has_domain) {
        // An explicit --domain before `node` counts for the process too.
        args.insert(args.end(), {"--domain", std::to_string(domain)});
      }
      return exec_program(args, "hil node");
    }
    // A request to the run's supervisor, with an id it acts on once however often it is repeated.
    const auto ask_supervisor = [&](wire::RunCommandKind kind, const std::string& argument, double value,
                                    double at_time_s) {
      const auto target = tool_target(run_arg, explicit_domain);
      return tool_send(tool_vendor(vendor, target), target, supervisor::supervisor_request(kind, argument, value, at_time_s));
    };
    if (*swap_cmd) return ask_supervisor(wire::RunCommandKind::swap, to, 0.0, swap_at);
    if (*retire_cmd) return ask_supervisor(wire::RunCommandKind::retire, retiree, force_retire ? 1.0 : 0.0, 0.0);
    if (*inject_cmd) {
      const auto target = tool_target(run_arg, explicit_domain);
      return inject(tool_vendor(vendor, target), target, force, torque, duration);
    }
    if (*stop_cmd) {
      const auto target = tool_target(run_arg, explicit_domain);
      return stop(tool_vendor(vendor, target), target);
    }
    if (*compare_cmd) return compare(dirs);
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
      const std::string path = LiveViewProcess::binary();
      std::vector<std::string> args{path, "--replay", replay_request.run, "--speed", fmt_double(replay_speed),
                                    "--port", std::to_string(replay_port)};
      return exec_program(args, "hil replay");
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
    if (*reproduce_cmd) return reproduce(set_name, sets_path, set_out, pinned_domain, log_level, reproduce_in_process);
  } catch (const supervisor::RunError& e) {
    std::fprintf(stderr, "hil: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil: %s\n", e.what());
    return 2;
  }
  return 0;
}
