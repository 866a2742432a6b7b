// hil-launch's work (launcher.hpp): a whole run as separate processes, the command lines of one
// process or the live view joining a run, and the tools' verbs on a running run.

#include "launcher.hpp"

#include "hil/dds/node.hpp"
#include "hil/dds/cpu_affinity.hpp"
#include "hil/supervisor/run_outcome.hpp"
#include "hil/supervisor/run_plan.hpp"
#include "hil/supervisor/run_recovery.hpp"
#include "hil/supervisor/run_registry.hpp"
#include "hil/supervisor/run_tools.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/supervisor/security_folder.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "plant_node.hpp"

#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hil::launch {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// The local time now, in a strftime format.
std::string local_time(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::ostringstream os;
  os << std::put_time(std::localtime(&now), format);
  return os.str();
}
}  // namespace

std::string timestamp() { return local_time("%Y%m%d-%H%M%S"); }

std::string exact_number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string node_binary(const std::string& role) { return std::string(HIL_BUILD_DIR) + "/" + role + "/hil-" + role; }
std::string view_binary() { return std::string(HIL_BUILD_DIR) + "/supervisor/hil-view"; }

void check_program(const supervisor::Scenario& s) { (void)supervisor::plan_scenario(s); }

namespace {

struct Child {
  std::string name;
  std::string role;
  std::unique_ptr<supervisor::Subprocess> process;
};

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
// no priority, since their numbers do not depend on it, only for a placement (below) for speed.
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
// 8-27 ms (median of the runs' worst tick) against 0.9-1.6 ms. Priorities by role, set on the
// running processes 0.3 s before the owner's SIGKILL (Fast DDS, 8 kills, 2026-12-18), did no
// better than one priority (periods to the standby 4 median / 9 worst, 9 % late): the standby 1
// above gave 8 / 58 and 24 % late with one safe stop (it preempts the plant), the owner 1 below
// gave 4 / 14 and 23 % late (the plant and the standby preempt its answers).
struct Scheduling {
  int fifo_priority = 0;     // granted SCHED_FIFO priority; 0: normal scheduling
  bool lock_memory = false;  // mlockall granted (and asked of the processes)
  std::vector<int> cpus;     // granted placement; empty: the kernel's
  std::vector<int> loop_cpus;  // lockstep: the plant's and its first owner's CPU; empty: the kernel's
  std::string report;        // what was asked, granted and refused, for the terminal
  nlohmann::json record;     // the same for summary.json
};

// Lockstep: the plant and its owner take turns (the plant waits for the answer, the controller
// for the next joint state), so one CPU serves both, and every hand-over between them becomes a
// wake-up on the same CPU. Measured on this 2-core VM (2026-12-22, every process on Cyclone DDS):
// in the default run the round trip from the joint state out to the command in fell from 62-68 us
// to 6.5 us at the median and the run from 12.1-12.5 s to 8.0-8.1 s; the supervisor and the
// planner, left to the kernel, run on the other CPU. Only the first owner (the strongest) joins
// the plant: with spider4-swap's standby pinned beside them too, it competed with the owner for
// the CPU and the run was no faster than with the kernel's placement (2.36-2.47 s against
// 2.05-2.45 s); with the standby left to the kernel, 1.06-1.08 s against 1.32-1.34 s, and
// 2.28-2.34 s against 2.45-2.61 s with 3 s more after the swap, when the owner runs elsewhere.
// Processes a user starts (hil node, --external) are theirs to place (taskset -c).
// Runs side by side each take a CPU no other run's loop holds (run.json's loop_cpus), the last
// free one first: in a fresh-clone CI run every lockstep run's loop went to the same CPU, a run
// beside `hil reproduce`'s crawled at 0.2x real time and its plant waited out the step timeout.
// With every CPU taken, the kernel places the run.
Scheduling plan_lockstep_placement(const supervisor::Scenario& s) {
  Scheduling out;
  const std::vector<int> allowed = dds::allowed_cpus();  // the launcher's, so every child's
  nlohmann::json record = {{"fifo_priority", 0}, {"memory_locked", false}, {"cpus", nlohmann::json::array()},
                           {"refused", nlohmann::json::array()}, {"lockstep_placement", s.lockstep_placement}};
  std::set<int> taken;
  if (s.lockstep_placement == "paired") {
    for (const auto& run : supervisor::running_runs()) taken.insert(run.loop_cpus.begin(), run.loop_cpus.end());
  }
  const auto free_cpu = std::find_if(allowed.rbegin(), allowed.rend(), [&](int c) { return !taken.count(c); });
  if (s.lockstep_placement == "paired" && allowed.size() >= 2 && free_cpu != allowed.rend()) {
    out.loop_cpus = {*free_cpu};
    const std::string cpu = std::to_string(*free_cpu);
    const supervisor::ControllerSpec* owner = supervisor::strongest_controller(s);
    const std::string pair = "the plant and " + (owner != nullptr ? owner->name : std::string("the first owner"));
    out.report = "lockstep placement: " + pair + " on CPU " + cpu +
                 ", the other processes where the kernel puts them (lockstep_placement: paired)";
    record["asked"] = "nothing (lockstep); " + pair + " on CPU " + cpu;
    record["loop_cpus"] = out.loop_cpus;
  } else {
    std::string asked = "nothing (lockstep)";
    if (s.lockstep_placement == "paired") {
      const std::string why = allowed.size() < 2 ? "one CPU allowed" : "every CPU holds another run's loop";
      asked = "nothing (lockstep; " + why + ")";
      out.report = "lockstep placement: the kernel's (" + why + ")";
    }
    record["asked"] = asked;
    record["loop_cpus"] = nlohmann::json::array();
  }
  out.record = std::move(record);
  return out;
}

Scheduling plan_scheduling(const supervisor::Scenario& s) {
  if (s.timing != "realtime") return plan_lockstep_placement(s);
  Scheduling out;
  const auto& spec = s.realtime_scheduling;
  if (spec.policy == "other") {
    out.report = "real-time scheduling: none asked (realtime_scheduling.policy: other)";
    out.record = {{"asked", "nothing (policy other)"},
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
    if (s.feed_mm_min) a.insert(a.end(), {"--feed-mm-min", exact_number(*s.feed_mm_min)});
    auto c = common(s.planner_dds, "planner");
    a.insert(a.end(), c.begin(), c.end());
    commands.push_back({"planner", "planner", a});
  }
  for (const auto& ctl : s.controllers) {
    std::vector<std::string> a{node_binary("controller"), "--robot", s.robot, "--law", ctl.law,
                               "--strength", std::to_string(ctl.strength), "--timing", s.timing,
                               "--step-timeout", exact_number(s.step_timeout_s)};
    if (!ctl.gains.empty()) a.insert(a.end(), {"--gains", ctl.gains});
    if (sched.fifo_priority > 0) {
      a.insert(a.end(), {"--rt-policy", "fifo", "--rt-priority", std::to_string(sched.fifo_priority)});
    }
    if (sched.lock_memory) a.push_back("--lock-memory");
    // Every controller gets the whole schedule: the loser withholds its answer at the swap step.
    for (const auto& sw : s.swaps) {
      a.insert(a.end(), {"--swap-at", exact_number(sw.at_s) + ":" + sw.to + ":" + std::to_string(sw.strength)});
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
                                     std::optional<int> pinned_domain, const Scheduling& sched) {
  supervisor::RunInfo info;
  info.loop_cpus = sched.loop_cpus;  // so that the runs started beside it pin their loops elsewhere
  // So that a controller joining the run (hil node --run) gets what the run's own got.
  info.fifo_priority = sched.fifo_priority;
  info.memory_locked = sched.lock_memory;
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
}  // namespace

int run(const RunRequest& request) {
  const std::string& scenario_path = request.scenario;
  const std::vector<std::string>& sets = request.sets;
  std::string out = request.out;
  const std::optional<int> pinned_domain = request.pinned_domain;
  const std::string& log_level = request.log_level;
  const std::vector<std::string>& external = request.external;
  const double wait_external_s = request.wait_external_s;
  const std::optional<int> view_port = request.view_port;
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
  try {
    // The machine as the plant will build it: one the plant would refuse is refused here.
    (void)plant::build_simulator(supervisor::plant_options(s));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil run: %s: 'plant': %s\n", s.file.c_str(), e.what());
    return 2;
  }
  if (s.security) {
    if (const std::string mixed = secured_vendor_mix(s); !mixed.empty()) {
      std::fprintf(stderr, "hil run: %s: 'security': %s\n", s.file.c_str(), mixed.c_str());
      return 2;
    }
    try {
      std::fputs(supervisor::ensure_security_folder(s.security_folder).c_str(), stdout);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil run: %s: 'security': %s\n", s.file.c_str(), e.what());
      return 2;
    }
  }
  if (out.empty()) out = (fs::path(supervisor::project_root()) / "results" / (s.name + "-" + timestamp())).string();
  std::optional<supervisor::DomainLease> lease;
  Scheduling sched;
  try {
    // The placement and the lease under one lock: launchers started together must see each
    // other's loop CPU (the lease's description holds it).
    const supervisor::PlacementLock placing;
    sched = plan_scheduling(s);
    lease.emplace(lease_domain(s, out, pinned_domain, sched));
  } catch (const supervisor::RunError& e) {
    std::fprintf(stderr, "hil run: %s\n", e.what());
    return 2;
  }
  const int domain = lease->info().domain;
  const std::string& run_id = lease->info().run_id;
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
    std::vector<std::string> view_argv{view_binary(), "--scenario", s.file, "--results", out,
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
  const supervisor::ControllerSpec* first_owner = supervisor::strongest_controller(s);
  for (const auto& c : commands) {
    if (std::find(external.begin(), external.end(), c.name) != external.end()) {
      // Started by the user, on this host or another: the exact command, for that host's shell.
      std::vector<std::string> words{"hil", "node", c.role};
      words.insert(words.end(), c.argv.begin() + 1, c.argv.end());
      // Not started here, so not on SCHED_FIFO from exec: its scheduling for every thread, taken
      // once it tracks, as a joiner's (hil node --run).
      if (c.role == "controller" && sched.fifo_priority > 0) words.push_back("--rt-once-tracking");
      std::printf("external %s: %s\n", c.name.c_str(), shell_line(words).c_str());
      continue;
    }
    supervisor::Subprocess::Options o;
    o.capture_stdout = false;
    o.stderr_file = (fs::path(out) / "logs" / (c.name + ".log")).string();
    o.fifo_priority = sched.fifo_priority;
    const bool in_loop = c.role == "plant" || (c.role == "controller" && first_owner != nullptr && c.name == first_owner->name);
    o.cpus = in_loop && !sched.loop_cpus.empty() ? sched.loop_cpus : sched.cpus;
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
    if (!external.empty()) sup_argv.insert(sup_argv.end(), {"--discovery-timeout", exact_number(wait_external_s)});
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
  if (outcome == supervisor::RunOutcome::interrupted) {
    std::fprintf(stderr, "hil run: the run was stopped before its end; its results so far are in %s\n", out.c_str());
  } else if (status != 0) {
    std::fprintf(stderr, "hil run: the run FAILED (supervisor status %d); logs in %s/logs\n", status, out.c_str());
  }
  view.linger();
  const int code = supervisor::exit_status(outcome);
  if (code == 0 && !report_made) return supervisor::kExitReportFailed;
  return code;
}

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
int tool_send(const std::string& vendor, const supervisor::ToolTarget& target, const wire::RunControl& rc) {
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

int inject(const std::string& vendor, const supervisor::ToolTarget& target, const std::vector<double>& force,
           const std::vector<double>& torque, double duration) {
  auto p = dds::Participant::create(dds::parse_vendor(vendor), supervisor::tool_participant(target));
  const supervisor::ToolResult r = supervisor::inject_wrench(*p, target, {force[0], force[1], force[2]},
                                                             {torque[0], torque[1], torque[2]}, duration);
  std::fprintf(r.status == 0 ? stdout : stderr, "hil inject: %s\n", r.message.c_str());
  return r.status;
}

int stop(const std::string& vendor, const supervisor::ToolTarget& target) {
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
std::vector<std::string> node_command_line(const std::string& role, const std::string& join_run,
                                           std::optional<int> explicit_domain, const std::vector<std::string>& options) {
  std::vector<std::string> args{node_binary(role)};
  args.insert(args.end(), options.begin(), options.end());
  const auto absent = [&](const char* opt) { return std::find(args.begin(), args.end(), opt) == args.end(); };
  if (!join_run.empty()) {
    const auto r = supervisor::find_run(join_run);
    if (absent("--domain")) args.insert(args.end(), {"--domain", std::to_string(r.domain)});
    if (absent("--run-id")) args.insert(args.end(), {"--run-id", r.run_id});
    // A secured run admits only a node with the run's certificates.
    if (!r.security.empty() && absent("--security")) args.insert(args.end(), {"--security", r.security});
    std::string scheduling;
    // A controller joining a run drives the run's robot at the run's timing, unless told otherwise.
    if (role == "controller") {
      const auto sc = supervisor::load_scenario(r.scenario);
      if (absent("--robot")) args.insert(args.end(), {"--robot", sc.robot});
      if (absent("--timing")) args.insert(args.end(), {"--timing", sc.timing});
      if (absent("--step-timeout")) args.insert(args.end(), {"--step-timeout", exact_number(sc.step_timeout_s)});
      // The run's real-time scheduling, taken once the joiner tracks the plant: at the run's
      // priority its start-up would preempt the run's owner.
      if (r.fifo_priority > 0 && absent("--rt-policy")) {
        args.insert(args.end(), {"--rt-policy", "fifo", "--rt-priority", std::to_string(r.fifo_priority), "--rt-once-tracking"});
        if (r.memory_locked && absent("--lock-memory")) args.push_back("--lock-memory");
        scheduling = "hil node: SCHED_FIFO priority " + std::to_string(r.fifo_priority) +
                     (r.memory_locked ? " and memory locked" : "") + " once it tracks the plant, as the run's controllers";
      }
    }
    std::fprintf(stderr, "hil node: %s joins run %s on DDS domain %d\n", role.c_str(), r.name.c_str(), r.domain);
    if (!scheduling.empty()) std::fprintf(stderr, "%s\n", scheduling.c_str());
  } else if (explicit_domain && absent("--domain")) {
    // An explicit --domain before `node` counts for the process too.
    args.insert(args.end(), {"--domain", std::to_string(*explicit_domain)});
  }
  return args;
}

std::vector<std::string> view_command_line(const std::string& run_name, int port, const std::string& vendor,
                                           std::optional<int> explicit_domain, const std::string& log_level) {
  // Attach to a run going on: its domain, run id, scenario and results folder.
  const auto r = supervisor::find_run(run_name);
  std::vector<std::string> args{view_binary(), "--scenario", r.scenario, "--results", r.out, "--port", std::to_string(port)};
  const auto c = node_options(vendor.empty() ? r.supervisor_dds : vendor, explicit_domain.value_or(r.domain), "hil-view",
                              log_level, r.run_id, r.security);
  args.insert(args.end(), c.begin(), c.end());
  std::fprintf(stderr, "hil view: run %s on DDS domain %d\n", r.name.c_str(), explicit_domain.value_or(r.domain));
  return args;
}

}  // namespace hil::launch
