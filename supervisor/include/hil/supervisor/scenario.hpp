#pragma once
// A HIL run as its user writes it (YAML). Every key is checked: an unknown key or a bad value
// is an error naming the file, the line, the key path and what was expected. Checked up front, so
// that a run the processes would refuse never starts: each controller's law is one the robot has;
// controller names are non-empty, at most 32 characters (the wire's bound) and unique; strengths
// are positive and unique (the plant breaks a tie by name, which a user would not expect);
// a swap names one of the scenario's controllers. Not checked here: that the program lies inside
// the robot's workspace (that needs the planner and the robot models).

#include "hil/plant/machine.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hil::supervisor {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ControllerSpec {
  std::string name;        // node name on the wire: 1 to 32 characters, unique; default ctl-<law>
  std::string law;         // pid, pidff (ARROW); pid, pid_ff, rise, rise_ff, rise_ff_ag (SPIDER4)
  int strength = 10;       // ownership strength at start: > 0, unique among the controllers
  std::string dds = "fastdds";
  std::string gains;       // gains file; empty: the shipped controller/gains/<robot>/<law>.yaml
};

enum class WrenchKind { step, ramp, impulse, sine };

struct WrenchEvent {
  WrenchKind kind = WrenchKind::step;
  double at_s = 0.0;          // simulation time it starts
  double duration_s = 0.0;    // step/ramp/sine: how long; impulse: its width
  std::array<double, 3> force_n{};   // step/impulse: value; ramp: final value; sine: amplitude
  std::array<double, 3> torque_nm{};
  double frequency_hz = 0.0;  // sine only
};

struct MillingSpec {
  bool enabled = false;
  std::string material = "aluminium_7075";  // a preset of hil::supervisor::milling
  int teeth = 2;
  double tool_diameter_mm = 6.0;
  double max_axial_depth_mm = 20.0;
  // Stock box in program coordinates (mm): the tool cuts while inside it.
  std::array<double, 3> stock_min_mm{-1e9, -1e9, -1e9};
  std::array<double, 3> stock_max_mm{1e9, 1e9, 0.0};
};

struct SwapSpec {
  double at_s = 0.0;
  std::string to;    // controller name
  int strength = 0;  // not read: 10 above every strength before it (controllers' and earlier swaps')
};

// When a run that completed still counts as failed (`ok: false` in summary.json, with reasons).
struct VerdictSpec {
  double max_late_share = 0.01;            // steps whose answer came late (held command), of all steps
  bool allow_unrequested_owner_changes = false;  // an owner change no swap or retirement asked for
  std::uint64_t max_lost_samples = 0;      // plant records the supervisor never received
  // Real time: the longest the plant's loop may fall behind its schedule (one tick's lateness, a
  // stall's backlog included). The default is the controllers' watchdog: a plant that stood still
  // longer than a controller may stay silent did not simulate the machine in real time. Healthy runs
  // on this 2-core VM peak at 0.3-8 ms (README, real-time benchmark).
  double max_plant_stall_ms = 25.0;
};

// How the launcher schedules the processes of a real-time run (lockstep runs do not depend on
// scheduling and ask for none). Asked for only where the launcher may (root or
// CAP_SYS_NICE); what was granted and what was refused is printed and kept in summary.json.
struct SchedulingSpec {
  std::string policy = "fifo";  // fifo: SCHED_FIFO for every thread of the run's processes; other: none
  int priority = 20;            // SCHED_FIFO priority, 1 to 98 (99 is left to the kernel's own threads)
  bool lock_memory = true;      // mlockall in the plant and the controllers
  std::vector<int> cpus;        // pin the run's processes to these CPUs; empty: the kernel places them
};

// What signals.csv holds. By default at most 1 kHz with 10 significant digits (a record to plot
// and read); every_step: every step the criteria count, with 17 digits (round-trip exact), so
// that the papers' criteria can be recomputed from the file alone. topics: record.sqlite, every
// topic of the run (supervisor/RECORD.md; about 2.8 MB per simulated second for SPIDER4), which
// `hil replay` reads; false for long soaks. hil batch writes it only with --record.
struct RecordSpec {
  bool every_step = false;
  bool topics = true;
};

// One `hil batch --set KEY=VALUE`: a dotted key path (plant.geometry_offset_m, controllers.0.law)
// and a YAML value.
struct ScenarioOverride {
  std::string key;
  std::string value;
};
// "KEY=VALUE" as a --set option says it; throws ScenarioError naming the text.
ScenarioOverride parse_override(const std::string& text);

struct Scenario {
  std::string file;              // where it was read from (for messages)
  std::vector<ScenarioOverride> overrides;  // applied to the file before it was read
  std::string name;
  std::string robot = "spider4";
  std::string program;           // G-code path, resolved against the scenario's folder
  std::optional<double> feed_mm_min;
  std::string timing = "lockstep";  // lockstep | realtime
  unsigned long seed = 1;
  double settle_s = 0.5;         // simulated time after the plan ends
  std::optional<double> duration_s;  // overrides plan duration + settle
  double step_timeout_s = 2.0;   // lockstep: an answer later than this is a fault
  std::optional<int> domain;     // pins the run's DDS domain; else the launcher gives a free one
  std::string plant_dds = "fastdds";
  std::string planner_dds = "fastdds";
  std::string supervisor_dds = "fastdds";
  std::vector<ControllerSpec> controllers;
  // Simulated machine: the `plant:` keys, one per entry of hil::plant::kMachineParameters.
  plant::MachineOptions machine;
  MillingSpec milling;
  VerdictSpec verdict;
  SchedulingSpec realtime_scheduling;
  // Lockstep: `paired` runs the plant and its first owner (the strongest controller) on one CPU,
  // the last this launcher may use, and the rest where the kernel puts them; `kernel` leaves them
  // all to the kernel. The two take turns, so one CPU loses nothing, and a wake-up on the same CPU
  // is a tenth of one across CPUs here (README, "Where a lockstep step's time goes"). The
  // figures do not depend on it. Not the default: a pinned loop cannot leave a CPU that other
  // work takes (a fresh-clone CI run beside real-time tests crawled at 0.3x real time).
  std::string lockstep_placement = "kernel";
  RecordSpec record;
  // DDS Security (dds/include/hil/dds/security.hpp): every process authenticated, encrypted and
  // held to its role's permissions. The folder is made on first use (hil security init).
  bool security = false;
  std::string security_folder;  // `security_folder`, else default_security_folder()
  std::vector<WrenchEvent> wrenches;
  std::vector<SwapSpec> swaps;
};

// Throws ScenarioError. Relative paths in the file are resolved against the file's folder,
// then against the project root.
Scenario load_scenario(const std::string& path);
// The same with KEY=VALUE overrides (hil batch --set) applied to the file's tree before it is read.
Scenario load_scenario(const std::string& path, const std::vector<ScenarioOverride>& overrides);

// The controller the plant must apply from the first step (the highest strength; strengths are
// unique), or nullptr when the scenario names none.
const ControllerSpec* strongest_controller(const Scenario& scenario);

// The shipped default: SPIDER4, RISE FF AG, the milling program at 2400 mm/min, milling on, lockstep.
std::string default_scenario_path();
std::string project_root();
// HIL_SECURITY_DIR, else ~/.local/share/hil/security: where a secured run's certificates live
// unless its scenario names a folder (not the results folder: the CA's keys outlive a run).
std::string default_security_folder();

}  // namespace hil::supervisor
