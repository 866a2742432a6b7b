#include "hil/supervisor/scenario.hpp"

#include "hil/controller/law.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace hil::supervisor {

namespace fs = std::filesystem;

namespace {

// Reads one mapping, checking every key it has against the ones the caller consumes.
class Mapping {
 public:
  Mapping(const YAML::Node& node, std::string file, std::string path)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (!node_.IsMap()) fail(path_.empty() ? "the scenario" : path_, "a mapping of keys to values");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const {
    std::ostringstream os;
    os << file_;
    if (node_.Mark().line >= 0) os << ":" << node_.Mark().line + 1;
    os << ": '" << key << "': expected " << expected;
    throw ScenarioError(os.str());
  }
  [[noreturn]] void fail_at(const YAML::Node& at, const std::string& key, const std::string& expected) const {
    std::ostringstream os;
    os << file_;
    if (at.Mark().line >= 0) os << ":" << at.Mark().line + 1;
    os << ": '" << key << "': expected " << expected;
    throw ScenarioError(os.str());
  }

  // Fails pointing at the key's value when the mapping has it, else at the mapping itself.
  [[noreturn]] void fail_key(const std::string& key, const std::string& expected) const {
    const YAML::Node v = node_[key];
    if (v && v.Mark().line >= 0) fail_at(v, key_path(key), expected);
    fail(key_path(key), expected);
  }

  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  YAML::Node get(const std::string& key) {
    seen_.insert(key);
    return node_[key];
  }

  template <class T>
  void read(const std::string& key, T& out, const std::string& expected) {
    const YAML::Node v = get(key);
    if (!v) return;
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      fail_at(v, key_path(key), expected);
    }
  }
  template <class T>
  void read_optional(const std::string& key, std::optional<T>& out, const std::string& expected) {
    const YAML::Node v = get(key);
    if (!v) return;
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      fail_at(v, key_path(key), expected);
    }
  }
  void read_choice(const std::string& key, std::string& out, const std::set<std::string>& allowed) {
    read(key, out, "a string");
    if (node_[key] && allowed.count(out) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail_at(node_[key], key_path(key), "one of " + list + " (got '" + out + "')");
    }
  }
  void read_vec3(const std::string& key, std::array<double, 3>& out) {
    const YAML::Node v = get(key);
    if (!v) return;
    if (!v.IsSequence() || v.size() != 3) fail_at(v, key_path(key), "a list of 3 numbers");
    try {
      for (std::size_t i = 0; i < 3; ++i) out[i] = v[i].as<double>();
    } catch (const YAML::Exception&) {
      fail_at(v, key_path(key), "a list of 3 numbers");
    }
  }
  void require_positive(const std::string& key, double v) const {
    if (!(v > 0.0)) fail_at(node_[key], key_path(key), "a positive number");
  }
  void require_non_negative(const std::string& key, double v) const {
    if (!(v >= 0.0)) fail_at(node_[key], key_path(key), "a number >= 0");
  }

  // Every key not consumed is unknown.
  void finish() const {
    for (const auto& kv : node_) {
      // A key that is a list or a mapping (`[a]: 1`) has no name: as<std::string>
      // would throw yaml-cpp's BadConversion, which names no file.
      if (!kv.first.IsScalar()) fail_at(kv.first, path_.empty() ? "the scenario" : path_, "keys that are plain names");
      const std::string key = kv.first.Scalar();
      if (seen_.count(key) == 0) {
        std::string list;
        for (const auto& s : seen_) list += (list.empty() ? "" : ", ") + s;
        fail_at(kv.first, key_path(key), "a known key (" + list + ")");
      }
    }
  }

  const YAML::Node& node() const { return node_; }
  const std::string& file() const { return file_; }

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> seen_;
};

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

void read_machine(Mapping& m, Scenario& s) {
  const YAML::Node node = m.get("plant");
  if (!node) return;
  Mapping plant(node, m.file(), "plant");
  plant.read_choice("dds", s.plant_dds, kVendors);
  plant.read("mass_scale", s.mass_scale, "a number");
  plant.require_positive("mass_scale", s.mass_scale);
  plant.read("inertia_scale", s.inertia_scale, "a number");
  plant.require_positive("inertia_scale", s.inertia_scale);
  plant.read("geometry_offset_m", s.geometry_offset_m, "a number (m)");
  plant.require_non_negative("geometry_offset_m", s.geometry_offset_m);
  plant.read_optional("encoder_noise_counts", s.encoder_noise_counts, "a number (counts)");
  if (s.encoder_noise_counts) plant.require_non_negative("encoder_noise_counts", *s.encoder_noise_counts);
  plant.read_optional("friction", s.friction, "true or false");
  plant.read_optional("watchdog_periods", s.watchdog_periods, "a whole number of periods");
  if (s.watchdog_periods && *s.watchdog_periods < 1) {
    plant.fail(plant.key_path("watchdog_periods"), "at least 1 period (got " + std::to_string(*s.watchdog_periods) + ")");
  }
  plant.read_optional("failover_after_missing", s.failover_after_missing, "a whole number of missing answers");
  if (s.failover_after_missing && *s.failover_after_missing < 0) {
    plant.fail(plant.key_path("failover_after_missing"),
               "0 (never) or more missing answers (got " + std::to_string(*s.failover_after_missing) + ")");
  }
  plant.finish();
}

void read_controllers(Mapping& m, Scenario& s) {
  const YAML::Node list = m.get("controllers");
  if (!list) return;
  if (!list.IsSequence() || list.size() == 0) m.fail_at(list, "controllers", "a non-empty list of controllers");
  const std::vector<std::string> laws = controller::law_names(s.robot);
  std::string law_list;
  for (const auto& l : laws) law_list += (law_list.empty() ? "" : ", ") + l;
  std::map<std::string, std::size_t> names;  // name -> index of the controller that has it
  std::map<int, std::size_t> strengths;      // strength -> index
  for (std::size_t i = 0; i < list.size(); ++i) {
    Mapping c(list[i], m.file(), "controllers[" + std::to_string(i) + "]");
    ControllerSpec spec;
    c.read("law", spec.law, "a law name");
    if (spec.law.empty()) c.fail(c.key_path("law"), "a law name");
    // A law the robot does not have would start the run and end it with the controller's exit 2.
    if (std::find(laws.begin(), laws.end(), spec.law) == laws.end()) {
      c.fail_key("law", "one of the laws of " + s.robot + ": " + law_list + " (got '" + spec.law + "')");
    }
    spec.name = "ctl-" + spec.law;
    c.read("name", spec.name, "a node name");
    c.read("strength", spec.strength, "a positive integer");
    c.read_choice("dds", spec.dds, kVendors);
    c.read("gains", spec.gains, "a gains file path");
    c.finish();
    if (spec.name.empty()) c.fail_key("name", "a non-empty node name");
    if (spec.name.size() > kMaxNameLength) {
      c.fail_key("name", "a name of at most " + std::to_string(kMaxNameLength) + " characters (got " +
                             std::to_string(spec.name.size()) + ": '" + spec.name + "')");
    }
    if (const auto [it, fresh] = names.emplace(spec.name, i); !fresh) {
      c.fail_key("name", "a name no other controller has ('" + spec.name + "' is controllers[" +
                             std::to_string(it->second) + "]'s)");
    }
    if (spec.strength <= 0) {
      c.fail_key("strength", "a positive integer (got " + std::to_string(spec.strength) + ")");
    }
    // Exclusive ownership between equal strengths is decided by the middleware (by GUID), not by the user.
    if (const auto [it, fresh] = strengths.emplace(spec.strength, i); !fresh) {
      c.fail_key("strength", "a strength no other controller has (" + std::to_string(spec.strength) +
                                 (c.node()["strength"] ? "" : ", the default,") + " is controllers[" +
                                 std::to_string(it->second) + "]'s)");
    }
    s.controllers.push_back(spec);
  }
}

void read_disturbances(Mapping& m, Scenario& s) {
  const YAML::Node node = m.get("disturbances");
  if (!node) return;
  Mapping d(node, m.file(), "disturbances");
  if (const YAML::Node milling = d.get("milling")) {
    Mapping ml(milling, m.file(), "disturbances.milling");
    ml.read("enabled", s.milling.enabled, "true or false");
    ml.read("material", s.milling.material, "a material preset name");
    ml.read("teeth", s.milling.teeth, "an integer");
    if (s.milling.teeth < 1) ml.fail(ml.key_path("teeth"), "an integer >= 1");
    ml.read("tool_diameter_mm", s.milling.tool_diameter_mm, "a number (mm)");
    ml.require_positive("tool_diameter_mm", s.milling.tool_diameter_mm);
    ml.read("max_axial_depth_mm", s.milling.max_axial_depth_mm, "a number (mm)");
    ml.require_positive("max_axial_depth_mm", s.milling.max_axial_depth_mm);
    ml.read_vec3("stock_min_mm", s.milling.stock_min_mm);
    ml.read_vec3("stock_max_mm", s.milling.stock_max_mm);
    for (int i = 0; i < 3; ++i) {
      if (!(s.milling.stock_min_mm[static_cast<std::size_t>(i)] < s.milling.stock_max_mm[static_cast<std::size_t>(i)])) {
        ml.fail(ml.key_path("stock_min_mm"), "each coordinate below stock_max_mm's");
      }
    }
    ml.finish();
  }
  if (const YAML::Node list = d.get("wrenches")) {
    if (!list.IsSequence()) d.fail_at(list, "disturbances.wrenches", "a list of wrench events");
    for (std::size_t i = 0; i < list.size(); ++i) {
      Mapping w(list[i], m.file(), "disturbances.wrenches[" + std::to_string(i) + "]");
      WrenchEvent e;
      std::string kind = "step";
      w.read_choice("kind", kind, {"step", "ramp", "impulse", "sine"});
      e.kind = kind == "step" ? WrenchKind::step
               : kind == "ramp" ? WrenchKind::ramp
               : kind == "impulse" ? WrenchKind::impulse
                                    : WrenchKind::sine;
      w.read("at_s", e.at_s, "a time (s)");
      w.require_non_negative("at_s", e.at_s);
      w.read("duration_s", e.duration_s, "a duration (s)");
      w.require_positive("duration_s", e.duration_s);
      w.read_vec3("force_n", e.force_n);
      w.read_vec3("torque_nm", e.torque_nm);
      w.read("frequency_hz", e.frequency_hz, "a frequency (Hz)");
      if (e.kind == WrenchKind::sine) w.require_positive("frequency_hz", e.frequency_hz);
      w.finish();
      s.wrenches.push_back(e);
    }
  }
  d.finish();
}

void read_swaps(Mapping& m, Scenario& s) {
  const YAML::Node list = m.get("swaps");
  if (!list) return;
  if (!list.IsSequence()) m.fail_at(list, "swaps", "a list of {at_s, to}");
  int top = 0;
  for (const auto& c : s.controllers) top = std::max(top, c.strength);
  for (std::size_t i = 0; i < list.size(); ++i) {
    Mapping w(list[i], m.file(), "swaps[" + std::to_string(i) + "]");
    SwapSpec sw;
    w.read("at_s", sw.at_s, "a time (s)");
    w.require_positive("at_s", sw.at_s);
    w.read("to", sw.to, "a controller name");
    w.finish();
    const bool known = std::any_of(s.controllers.begin(), s.controllers.end(),
                                   [&](const ControllerSpec& c) { return c.name == sw.to; });
    if (!known) {
      std::string list;
      for (const auto& c : s.controllers) list += (list.empty() ? "" : ", ") + c.name;
      w.fail_key("to", "the name of one of the scenario's controllers (" + list + "; got '" + sw.to + "')");
    }
    if (!s.swaps.empty() && sw.at_s < s.swaps.back().at_s) {
      w.fail(w.key_path("at_s"), "a time not before the previous swap's (" + std::to_string(s.swaps.back().at_s) + " s)");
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

}  // namespace

Scenario load_scenario(const std::string& path) { return load_scenario(path, {}); }

Scenario load_scenario(const std::string& path, const std::vector<ScenarioOverride>& overrides) {
  if (!path_exists(path)) throw ScenarioError(path + ": no such scenario file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(path + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  for (const auto& o : overrides) apply_override(root, path, o);
  Scenario s;
  s.overrides = overrides;
  s.file = path;
  s.name = fs::path(path).stem().string();
  const fs::path base = fs::path(path).parent_path();
  Mapping m(root, path, "");
  m.read("name", s.name, "a string");
  m.read_choice("robot", s.robot, kRobots);
  m.read("program", s.program, "a G-code file path");
  if (s.program.empty()) m.fail("program", "a G-code file path");
  s.program = resolve(s.program, base);
  if (!path_exists(s.program)) m.fail_at(root["program"], "program", "an existing file (" + s.program + ")");
  m.read_optional("feed_mm_min", s.feed_mm_min, "a feed (mm/min)");
  if (s.feed_mm_min) m.require_positive("feed_mm_min", *s.feed_mm_min);
  m.read_choice("timing", s.timing, {"lockstep", "realtime"});
  m.read("seed", s.seed, "a non-negative integer");
  m.read("settle_s", s.settle_s, "a duration (s)");
  m.require_non_negative("settle_s", s.settle_s);
  m.read_optional("duration_s", s.duration_s, "a duration (s)");
  if (s.duration_s) m.require_positive("duration_s", *s.duration_s);
  m.read("step_timeout_s", s.step_timeout_s, "a duration (s)");
  m.require_positive("step_timeout_s", s.step_timeout_s);
  m.read_optional("domain", s.domain, "a DDS domain id (an integer)");
  if (s.domain && (*s.domain < 0 || *s.domain > 232)) {
    m.fail_at(root["domain"], "domain", "a DDS domain id from 0 to 232 (got " + std::to_string(*s.domain) + ")");
  }
  if (const YAML::Node vendors = m.get("vendors")) {
    Mapping v(vendors, path, "vendors");
    v.read_choice("plant", s.plant_dds, kVendors);
    v.read_choice("planner", s.planner_dds, kVendors);
    v.read_choice("supervisor", s.supervisor_dds, kVendors);
    v.finish();
  }
  read_machine(m, s);
  read_controllers(m, s);
  if (s.controllers.empty()) m.fail("controllers", "at least one controller");
  read_disturbances(m, s);
  read_swaps(m, s);
  if (const YAML::Node verdict = m.get("verdict")) {
    Mapping v(verdict, path, "verdict");
    v.read("max_late_share", s.verdict.max_late_share, "a share of the steps (0 to 1)");
    if (!(s.verdict.max_late_share >= 0.0 && s.verdict.max_late_share <= 1.0)) {
      v.fail_at(verdict["max_late_share"], "verdict.max_late_share", "a share of the steps from 0 to 1");
    }
    v.read("allow_unrequested_owner_changes", s.verdict.allow_unrequested_owner_changes, "true or false");
    v.read("max_lost_samples", s.verdict.max_lost_samples, "a whole number of samples");
    v.finish();
  }
  if (const YAML::Node record = m.get("record")) {
    Mapping r(record, path, "record");
    r.read("every_step", s.record.every_step, "true or false");
    r.finish();
  }
  if (const YAML::Node sched = m.get("realtime_scheduling")) {
    Mapping r(sched, path, "realtime_scheduling");
    auto& rs = s.realtime_scheduling;
    r.read_choice("policy", rs.policy, {"fifo", "other"});
    r.read("priority", rs.priority, "a SCHED_FIFO priority, 1 to 98");
    if (rs.priority < 1 || rs.priority > 98) r.fail_key("priority", "a SCHED_FIFO priority, 1 to 98");
    r.read("lock_memory", rs.lock_memory, "true or false");
    r.read("cpus", rs.cpus, "a list of CPU numbers");
    if (std::any_of(rs.cpus.begin(), rs.cpus.end(), [](int c) { return c < 0; })) {
      r.fail_key("cpus", "CPU numbers of 0 or more");
    }
    r.finish();
  }
  m.finish();
  return s;
}

const ControllerSpec* strongest_controller(const Scenario& scenario) {
  const auto it = std::max_element(scenario.controllers.begin(), scenario.controllers.end(),
                                   [](const ControllerSpec& a, const ControllerSpec& b) { return a.strength < b.strength; });
  return it == scenario.controllers.end() ? nullptr : &*it;
}

}  // namespace hil::supervisor
