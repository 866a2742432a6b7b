#include "hil/supervisor/scenario.hpp"

#include "hil/controller/law.hpp"
#include "hil/robots/robot.hpp"

#include "hil/yaml/strict.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

namespace hil::supervisor {

namespace fs = std::filesystem;

namespace {

using yaml::Map;
using yaml::Value;

const std::set<std::string> kVendors{"fastdds", "cyclonedds"};

// The robots; the laws each has are the controller's own list (hil::controller::law_names).
const std::set<std::string> kRobots{"arrow", "spider4"};

// Controller names travel in string<32> fields (idl/hil.idl: controller_id, applied_owner, ...).
constexpr std::size_t kMaxNameLength = 32;

// The error_code overloads throughout: a path the system refuses (a name longer than NAME_MAX,
// found by the fuzzer) is a file that is not there, not a std::filesystem_error naming no scenario.
bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

std::string resolve(const std::string& p, const fs::path& base) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  std::error_code ec;
  for (const fs::path& candidate : {base / p, fs::path(project_root()) / p}) {
    if (!path_exists(candidate)) continue;
    const fs::path canonical = fs::weakly_canonical(candidate, ec);
    if (!ec) return canonical.string();
  }
  return (base / p).lexically_normal().string();
}

int whole(const Value& v, long long min, long long max) { return static_cast<int>(v.integer(min, max)); }

void read_vec3(const Value& v, std::array<double, 3>& out) {
  const std::vector<double> n = v.numbers(3);
  std::copy(n.begin(), n.end(), out.begin());
}

void read_machine(Map& m, Scenario& s) {
  const Value node = m["plant"];
  if (!node) return;
  Map plant = node.map();
  if (const auto v = plant["dds"]) s.plant_dds = v.choice(kVendors);
  for (const plant::MachineParameter& p : plant::kMachineParameters) {
    const Value v = plant[std::string(p.key)];
    if (!v) continue;
    if (p.on != nullptr) {
      s.machine.*p.on = v.boolean();
      continue;
    }
    const double x = p.real != nullptr ? v.number(p.unit) : static_cast<double>(v.integer(LLONG_MIN, LLONG_MAX));
    if (const std::string why = plant::out_of_range(p, x); !why.empty()) v.fail(why);
    if (p.real != nullptr) s.machine.*p.real = x;
    if (p.count != nullptr) s.machine.*p.count = static_cast<int>(x);
  }
  plant.finish();
}

void read_controllers(Map& m, Scenario& s) {
  const Value list = m["controllers"];
  if (!list) return;
  if (!list.is_sequence() || list.size() == 0) list.fail("expected a non-empty list of controllers");
  const std::vector<std::string> laws = controller::law_names(s.robot);
  std::string law_list;
  for (const auto& l : laws) law_list += (law_list.empty() ? "" : ", ") + l;
  std::map<std::string, std::size_t> names;  // name -> index of the controller that has it
  std::map<int, std::size_t> strengths;      // strength -> index
  for (std::size_t i = 0; i < list.size(); ++i) {
    Map c = list.item(i).map();
    ControllerSpec spec;
    const Value law = c["law"];
    spec.law = law.text();
    // A law the robot does not have would start the run and end it with the controller's exit 2.
    if (std::find(laws.begin(), laws.end(), spec.law) == laws.end()) {
      law.fail("expected one of the laws of " + s.robot + ": " + law_list + " (got '" + spec.law + "')");
    }
    spec.name = "ctl-" + spec.law;
    const Value name = c["name"];
    if (name) spec.name = name.text();
    const Value strength = c["strength"];
    if (strength) spec.strength = whole(strength, 1, INT_MAX);
    if (const auto v = c["dds"]) spec.dds = v.choice(kVendors);
    if (const auto v = c["gains"]) spec.gains = v.text();
    c.finish();
    name.require(!spec.name.empty(), "expected a non-empty node name");
    name.require(spec.name.size() <= kMaxNameLength,
                 "expected a name of at most " + std::to_string(kMaxNameLength) + " characters (got " +
                     std::to_string(spec.name.size()) + ": '" + spec.name + "')");
    if (const auto [it, fresh] = names.emplace(spec.name, i); !fresh) {
      name.fail("expected a name no other controller has ('" + spec.name + "' is controllers[" +
                std::to_string(it->second) + "]'s)");
    }
    // Exclusive ownership between equal strengths is decided by the middleware (by GUID), not by the user.
    if (const auto [it, fresh] = strengths.emplace(spec.strength, i); !fresh) {
      strength.fail("expected a strength no other controller has (" + std::to_string(spec.strength) +
                    (strength ? "" : ", the default,") + " is controllers[" + std::to_string(it->second) + "]'s)");
    }
    s.controllers.push_back(spec);
  }
}

std::string number_text(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

void read_disturbances(Map& m, Scenario& s) {
  const Value node = m["disturbances"];
  if (!node) return;
  Map d = node.map();
  if (const Value milling = d["milling"]) {
    Map ml = milling.map();
    if (const auto v = ml["enabled"]) s.milling.enabled = v.boolean();
    if (const auto v = ml["material"]) s.milling.material = v.text();
    if (const auto v = ml["teeth"]) s.milling.teeth = whole(v, 1, 1000);
    if (const auto v = ml["tool_diameter_mm"]) s.milling.tool_diameter_mm = v.positive("mm");
    if (const auto v = ml["max_axial_depth_mm"]) s.milling.max_axial_depth_mm = v.positive("mm");
    const Value stock_min = ml["stock_min_mm"];
    if (stock_min) read_vec3(stock_min, s.milling.stock_min_mm);
    if (const auto v = ml["stock_max_mm"]) read_vec3(v, s.milling.stock_max_mm);
    for (std::size_t i = 0; i < 3; ++i) {
      stock_min.require(s.milling.stock_min_mm[i] < s.milling.stock_max_mm[i], "expected each coordinate below stock_max_mm's");
    }
    ml.finish();
  }
  if (const Value list = d["wrenches"]) {
    if (!list.is_sequence()) list.fail("expected a list of wrench events");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Map w = list.item(i).map();
      WrenchEvent e;
      if (const auto v = w["kind"]) {
        const std::string kind = v.choice({"step", "ramp", "impulse", "sine"});
        e.kind = kind == "step" ? WrenchKind::step
                 : kind == "ramp" ? WrenchKind::ramp
                 : kind == "impulse" ? WrenchKind::impulse
                                      : WrenchKind::sine;
      }
      if (const auto v = w["at_s"]) e.at_s = v.non_negative("s");
      const Value duration = w["duration_s"];
      e.duration_s = duration.positive("s");
      duration.require(e.duration_s <= robots::kMaxContactDurationS,
                       "expected at most " + number_text(robots::kMaxContactDurationS) + " s (a plant refuses longer segments)");
      if (const auto v = w["force_n"]) {
        read_vec3(v, e.force_n);
        const double norm = std::hypot(e.force_n[0], e.force_n[1], e.force_n[2]);
        v.require(norm <= robots::kMaxContactForceN, "expected a force of at most " + number_text(robots::kMaxContactForceN) +
                                                         " N (a plant refuses more), got " + number_text(norm) + " N");
      }
      if (const auto v = w["torque_nm"]) {
        read_vec3(v, e.torque_nm);
        const double norm = std::hypot(e.torque_nm[0], e.torque_nm[1], e.torque_nm[2]);
        v.require(norm <= robots::kMaxContactTorqueNm, "expected a torque of at most " +
                                                           number_text(robots::kMaxContactTorqueNm) +
                                                           " N·m (a plant refuses more), got " + number_text(norm) + " N·m");
      }
      const Value frequency = w["frequency_hz"];
      if (e.kind == WrenchKind::sine) e.frequency_hz = frequency.positive("Hz");
      else if (frequency) e.frequency_hz = frequency.number("Hz");
      w.finish();
      s.wrenches.push_back(e);
    }
  }
  d.finish();
}

void read_swaps(Map& m, Scenario& s) {
  const Value list = m["swaps"];
  if (!list) return;
  if (!list.is_sequence()) list.fail("expected a list of {at_s, to}");
  int top = 0;
  for (const auto& c : s.controllers) top = std::max(top, c.strength);
  for (std::size_t i = 0; i < list.size(); ++i) {
    Map w = list.item(i).map();
    SwapSpec sw;
    const Value at = w["at_s"];
    sw.at_s = at.positive("s");
    const Value to = w["to"];
    sw.to = to.text();
    w.finish();
    const bool known = std::any_of(s.controllers.begin(), s.controllers.end(),
                                   [&](const ControllerSpec& c) { return c.name == sw.to; });
    if (!known) {
      std::string names;
      for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
      to.fail("expected the name of one of the scenario's controllers (" + names + "; got '" + sw.to + "')");
    }
    if (!s.swaps.empty() && sw.at_s < s.swaps.back().at_s) {
      at.fail("expected a time not before the previous swap's (" + std::to_string(s.swaps.back().at_s) + " s)");
    }
    top += 10;
    sw.strength = top;
    s.swaps.push_back(sw);
  }
}

}  // namespace

std::string project_root() {
  if (const char* env = std::getenv("HIL_PROJECT_ROOT"); env != nullptr && *env != '\0') return env;
  return HIL_PROJECT_ROOT;
}

std::string default_security_folder() {
  if (const char* env = std::getenv("HIL_SECURITY_DIR"); env != nullptr && *env != '\0') return env;
  const char* home = std::getenv("HOME");
  return (fs::path(home != nullptr && *home != '\0' ? home : "/root") / ".local/share/hil/security").string();
}

std::string default_scenario_path() { return project_root() + "/supervisor/scenarios/default.yaml"; }

namespace {

// KEY=VALUE of `hil batch --set` into the tree: KEY a dotted path of mapping keys and sequence
// indices (plant.geometry_offset_m, controllers.0.law), VALUE a YAML value. Missing mappings are
// made; the strict reading that follows checks the key and the value as if the file said them.
void apply_override(YAML::Node root, const std::string& path, const ScenarioOverride& o) {
  const std::string where = path + ": --set " + o.key + "=" + o.value;
  if (o.key.empty() || o.key.front() == '.' || o.key.back() == '.' || o.key.find("..") != std::string::npos) {
    throw ScenarioError(where + ": expected KEY=VALUE with KEY a dotted path such as plant.geometry_offset_m");
  }
  YAML::Node value;
  try {
    value = YAML::Load(o.value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(where + ": the value is not valid YAML: " + e.msg);
  }
  // A scalar made here has no place in the file: a message about it names no line of the file.
  if (value.IsScalar()) value = YAML::Node(o.value);
  std::vector<std::string> parts;
  for (std::size_t a = 0, b; a <= o.key.size(); a = b + 1) {
    b = o.key.find('.', a);
    if (b == std::string::npos) b = o.key.size();
    parts.push_back(o.key.substr(a, b - a));
  }
  // Nodes are handles: walking with operator[] on the node itself would re-bind it, so the path
  // is walked with fresh handles and the last one assigned.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node here = chain.back();
    if (here.IsSequence()) {
      std::size_t index = 0;
      try {
        index = std::stoul(parts[i]);
      } catch (const std::exception&) {
        throw ScenarioError(where + ": '" + parts[i] + "' indexes a list: expected a number");
      }
      if (index >= here.size()) {
        throw ScenarioError(where + ": '" + parts[i] + "': the list has " + std::to_string(here.size()) + " entries");
      }
      chain.push_back(here[index]);
    } else {
      if (!here[parts[i]]) here[parts[i]] = YAML::Node(YAML::NodeType::Map);
      chain.push_back(here[parts[i]]);
    }
  }
  YAML::Node last = chain.back();
  if (last.IsSequence()) {
    std::size_t index = 0;
    try {
      index = std::stoul(parts.back());
    } catch (const std::exception&) {
      throw ScenarioError(where + ": '" + parts.back() + "' indexes a list: expected a number");
    }
    if (index >= last.size()) {
      throw ScenarioError(where + ": '" + parts.back() + "': the list has " + std::to_string(last.size()) + " entries");
    }
    last[index] = value;
  } else if (last.IsMap() || last.IsNull()) {
    last[parts.back()] = value;
  } else {
    throw ScenarioError(where + ": '" + o.key.substr(0, o.key.rfind('.')) + "' is a value, not a mapping");
  }
}

Scenario read_scenario(const std::string& path, const std::vector<ScenarioOverride>& overrides) {
  yaml::Document doc = yaml::Document::load_file(path, "scenario file");
  for (const auto& o : overrides) apply_override(doc.tree(), path, o);
  Scenario s;
  s.overrides = overrides;
  s.file = path;
  s.name = fs::path(path).stem().string();
  const fs::path base = fs::path(path).parent_path();
  Map m = doc.root().map("a mapping of keys to values");
  if (const auto v = m["name"]) s.name = v.text();
  if (const auto v = m["robot"]) s.robot = v.choice(kRobots);
  const Value program = m["program"];
  s.program = program.text();
  program.require(!s.program.empty(), "expected a G-code file path");
  s.program = resolve(s.program, base);
  program.require(path_exists(s.program), "expected an existing file (" + s.program + ")");
  if (const auto v = m["feed_mm_min"]) s.feed_mm_min = v.positive("mm/min");
  if (const auto v = m["timing"]) s.timing = v.choice({"lockstep", "realtime"});
  if (const auto v = m["seed"]) s.seed = static_cast<unsigned long>(v.integer(0, LLONG_MAX));
  if (const auto v = m["settle_s"]) s.settle_s = v.non_negative("s");
  if (const auto v = m["duration_s"]) s.duration_s = v.positive("s");
  if (const auto v = m["step_timeout_s"]) s.step_timeout_s = v.positive("s");
  // The DDS domain ids a port can carry.
  if (const auto v = m["domain"]) s.domain = static_cast<int>(v.integer(0, 232, "a DDS domain id"));
  if (const Value vendors = m["vendors"]) {
    Map v = vendors.map();
    if (const auto x = v["plant"]) s.plant_dds = x.choice(kVendors);
    if (const auto x = v["planner"]) s.planner_dds = x.choice(kVendors);
    if (const auto x = v["supervisor"]) s.supervisor_dds = x.choice(kVendors);
    v.finish();
  }
  read_machine(m, s);
  read_controllers(m, s);
  if (s.controllers.empty()) m["controllers"].fail("missing (expected at least one controller)");
  read_disturbances(m, s);
  read_swaps(m, s);
  if (const Value verdict = m["verdict"]) {
    Map v = verdict.map();
    if (const auto x = v["max_late_share"]) {
      s.verdict.max_late_share = x.number();
      x.require(s.verdict.max_late_share >= 0.0 && s.verdict.max_late_share <= 1.0,
                "expected a share of the steps from 0 to 1");
    }
    if (const auto x = v["allow_unrequested_owner_changes"]) s.verdict.allow_unrequested_owner_changes = x.boolean();
    if (const auto x = v["max_lost_samples"]) s.verdict.max_lost_samples = static_cast<std::uint64_t>(x.integer(0, LLONG_MAX));
    if (const auto x = v["max_plant_stall_ms"]) {
      s.verdict.max_plant_stall_ms = x.number();
      x.require(s.verdict.max_plant_stall_ms > 0.0, "expected a time in ms above 0");
    }
    v.finish();
  }
  if (const Value record = m["record"]) {
    Map r = record.map();
    if (const auto x = r["every_step"]) s.record.every_step = x.boolean();
    if (const auto x = r["topics"]) s.record.topics = x.boolean();
    r.finish();
  }
  if (const auto v = m["security"]) s.security = v.boolean();
  if (const auto v = m["security_folder"]) {
    s.security_folder = v.text();
    v.require(!s.security_folder.empty(), "expected a folder path");
    s.security_folder = fs::absolute(base / s.security_folder).lexically_normal().string();
    v.require(s.security, "needs `security: true`");
  }
  if (s.security && s.security_folder.empty()) s.security_folder = fs::absolute(default_security_folder()).string();
  if (const auto v = m["lockstep_placement"]) s.lockstep_placement = v.choice({"paired", "kernel"});
  if (const Value sched = m["realtime_scheduling"]) {
    Map r = sched.map();
    auto& rs = s.realtime_scheduling;
    if (const auto x = r["policy"]) rs.policy = x.choice({"fifo", "other"});
    // 99 is left to the kernel's own threads.
    if (const auto x = r["priority"]) rs.priority = static_cast<int>(x.integer(1, 98, "a SCHED_FIFO priority"));
    if (const auto x = r["lock_memory"]) rs.lock_memory = x.boolean();
    if (const auto x = r["cpus"]) {
      for (const long long cpu : x.integers(0, 4095, "a CPU number")) rs.cpus.push_back(static_cast<int>(cpu));
    }
    r.finish();
  }
  m.finish();
  return s;
}

}  // namespace

ScenarioOverride parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError("--set '" + text + "': expected KEY=VALUE with KEY a dotted path such as plant.geometry_offset_m");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

Scenario load_scenario(const std::string& path) { return load_scenario(path, {}); }

Scenario load_scenario(const std::string& path, const std::vector<ScenarioOverride>& overrides) {
  if (!path_exists(path)) throw ScenarioError(path + ": no such scenario file");
  return yaml::rethrow_as<ScenarioError>([&] { return read_scenario(path, overrides); });
}

const ControllerSpec* strongest_controller(const Scenario& scenario) {
  const auto it = std::max_element(scenario.controllers.begin(), scenario.controllers.end(),
                                   [](const ControllerSpec& a, const ControllerSpec& b) { return a.strength < b.strength; });
  return it == scenario.controllers.end() ? nullptr : &*it;
}

}  // namespace hil::supervisor
