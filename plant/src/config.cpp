#include "hil/plant/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

namespace hil::plant {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Defaults of one kind of actuator. Sources and reasoning:
//
// ARROW linear axes (Saied et al. sec. 5.1: ETEL ILM12-060 ironless linear motors, 2500 N).
//   Ironless motors have no cogging and no magnetic attraction, so the friction is that of the
//   preloaded profile-rail carriages and cable chain: ~25 N Coulomb (1 % of the peak force) and
//   40 N·s/m viscous. Linear scales: 20 µm pitch optical scale interpolated ×200 → 0.1 µm per
//   count (the paper's Cartesian RMSE is 7 µm; a 1 µm count would be a seventh of it, and the
//   paper's k_P = 5.86e6 N/m turns each 0.1 µm count into 0.6 N).
// ARROW turntable (TMB0140-100-3RBS ETEL direct drives, 127 N·m, 5000 pulses/rev encoders):
//   5000 lines decoded in quadrature = 20000 counts/rev (314 µrad, 0.018°: consistent with the
//   paper's joint RMSE of 0.024° on the turntable). Direct drive on crossed-roller bearings:
//   0.8 N·m Coulomb, 0.5 N·m·s/rad viscous.
// SPIDER4 principal axes (Escorcia-Hernández et al. sec. V.A: WITTENSTEIN TPMA110S-022M, 1:22
//   gearhead, 3100 N·m peak, multiturn absolute encoders on the motor). Encoder assumed
//   2^18 = 262144 counts per motor revolution (an 18-bit singleturn multiturn encoder), hence
//   2π / (2^18 · 22) = 1.09 µrad per count at the rear arm (≈ 0.6 µm at L = 0.535 m).
//   Friction referred to the gearhead output: no-load running torque of a size-110 planetary
//   gearhead ≈ 1.4 N·m at the motor, × 22 ≈ 30 N·m Coulomb (1 % of peak), 8 N·m·s/rad viscous
//   (churning of the oil, ×22² from the motor side).
// SPIDER4 φ axis (STOBBER EZH501 geared servo, 200 N·m peak): output absolute encoder assumed
//   2^20 counts/rev; 4 N·m Coulomb (2 % of peak), 2 N·m·s/rad viscous.
// SPIDER4 ψ axis (HARMONIC DRIVE CHA-20A-30-H-M1024, 27 N·m peak): the part number gives a
//   1024-line motor encoder and a 30:1 harmonic gear, so 4096 · 30 = 122880 counts per output
//   revolution. Harmonic drives have a high no-load torque: 1.5 N·m Coulomb (5 % of peak),
//   0.5 N·m·s/rad viscous.
// Coulomb smoothing scale: 1 mm/s linear (a twentieth of the 1200 mm/min feed), 2 mrad/s rotary
//   (≈ 1 mm/s at the SPIDER4 rear-arm tip); below it the friction is a steep viscous slope.
// Brake damping: large enough to stop from the machines' working speeds in a few tens of ms
//   (time constant = reflected mass / damping), small enough that the force limit is reached
//   only from speeds well above the machining feed, so the braking law stays smooth.
struct ActuatorDefaults {
  double viscous;
  double coulomb;
  double velocity_scale;
  double resolution;
  double brake_damping;
};

constexpr ActuatorDefaults kArrowLinear{40.0, 25.0, 1e-3, 0.1e-6, 2000.0};
const ActuatorDefaults kArrowTurntable{0.5, 0.8, 2e-3, kTwoPi / 20000.0, 60.0};
const ActuatorDefaults kSpiderPrincipal{8.0, 30.0, 2e-3, kTwoPi / (262144.0 * 22.0), 600.0};
const ActuatorDefaults kSpiderPhi{2.0, 4.0, 2e-3, kTwoPi / 1048576.0, 100.0};
const ActuatorDefaults kSpiderPsi{0.5, 1.5, 2e-3, kTwoPi / (4096.0 * 30.0), 20.0};

void fill(PlantConfig& c, const ActuatorDefaults& d) {
  c.friction.viscous.push_back(d.viscous);
  c.friction.coulomb.push_back(d.coulomb);
  c.friction.velocity_scale.push_back(d.velocity_scale);
  c.encoder.resolution.push_back(d.resolution);
  c.encoder.noise_counts.push_back(0.0);
  c.brake.damping.push_back(d.brake_damping);
}

[[noreturn]] void field_error(const std::string& field, const std::string& what) {
  throw std::invalid_argument("plant config: field '" + field + "': " + what);
}

std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void check_vector(const std::string& field, std::vector<double>& v, const std::vector<double>& fallback,
                  int expected_size, bool strictly_positive) {
  if (v.empty()) v = fallback;
  if (static_cast<int>(v.size()) == 1 && expected_size > 1) v.assign(expected_size, v.front());
  if (static_cast<int>(v.size()) != expected_size) {
    field_error(field, "has " + std::to_string(v.size()) + " values, expected " + std::to_string(expected_size) +
                           " (one per actuator)");
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    const bool ok = std::isfinite(v[i]) && (strictly_positive ? v[i] > 0.0 : v[i] >= 0.0);
    if (!ok) {
      field_error(field + "[" + std::to_string(i) + "]",
                  "is " + number(v[i]) + ", expected a finite number " + (strictly_positive ? "> 0" : ">= 0"));
    }
  }
}

}  // namespace

int default_watchdog_periods(double period_s, bool realtime) {
  if (!realtime) return PlantConfig{}.watchdog_periods;
  return static_cast<int>(std::ceil(kRealtimeWatchdogS / period_s - 1e-9));
}

PlantConfig default_plant_config(const hil::robots::RobotInfo& info) {
  PlantConfig c;
  c.robot = info.name;
  if (info.name == "arrow") {
    for (int i = 0; i < info.actuators; ++i) {
      const bool rotary = i < static_cast<int>(info.actuator_is_angle.size()) && info.actuator_is_angle[i];
      fill(c, rotary ? kArrowTurntable : kArrowLinear);
    }
  } else if (info.name == "spider4") {
    for (int i = 0; i < info.actuators; ++i) fill(c, i < 4 ? kSpiderPrincipal : (i == 4 ? kSpiderPhi : kSpiderPsi));
  } else {
    throw std::invalid_argument("plant config: no defaults for robot '" + info.name +
                                "': expected 'arrow' or 'spider4'");
  }
  return c;
}

PlantConfig resolve_plant_config(const PlantConfig& config, const hil::robots::RobotInfo& info) {
  if (config.robot != info.name) {
    field_error("robot", "is '" + config.robot + "' but the robot model is '" + info.name + "'");
  }
  const PlantConfig d = default_plant_config(info);
  PlantConfig c = config;
  const int n = info.actuators;
  check_vector("friction.viscous", c.friction.viscous, d.friction.viscous, n, false);
  check_vector("friction.coulomb", c.friction.coulomb, d.friction.coulomb, n, false);
  check_vector("friction.velocity_scale", c.friction.velocity_scale, d.friction.velocity_scale, n, true);
  check_vector("encoder.resolution", c.encoder.resolution, d.encoder.resolution, n, true);
  check_vector("encoder.noise_counts", c.encoder.noise_counts, d.encoder.noise_counts, n, false);
  check_vector("brake.damping", c.brake.damping, d.brake.damping, n, true);
  if (c.substeps < 0 || c.substeps > 10000) {
    field_error("integrator.substeps", "is " + std::to_string(c.substeps) + ", expected 0 (automatic) to 10000");
  }
  if (!(c.rk4_stiffness_target > 0.0 && c.rk4_stiffness_target <= 2.0)) {
    field_error("integrator.rk4_stiffness_target",
                "is " + number(c.rk4_stiffness_target) + ", expected in (0, 2] (RK4 is stable up to 2.78)");
  }
  if (c.watchdog_periods < 1) {
    field_error("watchdog_periods", "is " + std::to_string(c.watchdog_periods) + ", expected >= 1");
  }
  if (!(std::isfinite(c.rest_counts_per_period) && c.rest_counts_per_period > 0.0)) {
    field_error("rest_counts_per_period", "is " + number(c.rest_counts_per_period) + ", expected > 0");
  }
  const auto& m = c.mismatch;
  if (!(std::isfinite(m.mass_scale) && m.mass_scale > 0.0)) {
    field_error("mismatch.mass_scale", "is " + number(m.mass_scale) + ", expected > 0");
  }
  if (!(std::isfinite(m.inertia_scale) && m.inertia_scale > 0.0)) {
    field_error("mismatch.inertia_scale", "is " + number(m.inertia_scale) + ", expected > 0");
  }
  if (!(std::isfinite(m.geometry_offset_m) && m.geometry_offset_m >= 0.0)) {
    field_error("mismatch.geometry_offset_m", "is " + number(m.geometry_offset_m) + ", expected >= 0");
  }
  if (!c.start_pose.empty() && static_cast<int>(c.start_pose.size()) != info.dof) {
    field_error("start_pose", "has " + std::to_string(c.start_pose.size()) + " values, expected " +
                                  std::to_string(info.dof) + " (one per operational coordinate) or none");
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// YAML

namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& field, const std::string& what) const {
    std::ostringstream os;
    os << source_;
    if (node.IsDefined() && node.Mark().line >= 0) os << ":" << node.Mark().line + 1;
    os << ": field '" << field << "': " << what;
    throw std::invalid_argument(os.str());
  }

  void only_keys(const YAML::Node& map, const std::string& where, const std::set<std::string>& keys) const {
    if (!map.IsMap()) fail(map, where.empty() ? "<top>" : where, "expected a mapping");
    for (const auto& kv : map) {
      // A key that is a list or a mapping (`[a]: 1`) has no name: as<std::string>
      // would throw yaml-cpp's BadConversion, which names no file.
      if (!kv.first.IsScalar()) fail(kv.first, where.empty() ? "<top>" : where, "keys must be plain names");
      const std::string key = kv.first.Scalar();
      if (!keys.contains(key)) {
        std::string list;
        for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
        fail(kv.first, where.empty() ? key : where + "." + key, "unknown key; expected one of: " + list);
      }
    }
  }

  double real(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected a number");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, field, "expected a number, got '" + n.Scalar() + "'");
    }
  }

  long long integer(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected an integer");
    try {
      return n.as<long long>();
    } catch (const YAML::Exception&) {
      fail(n, field, "expected an integer, got '" + n.Scalar() + "'");
    }
  }

  bool boolean(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected true or false");
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, field, "expected true or false, got '" + n.Scalar() + "'");
    }
  }

  std::string text(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected a string");
    return n.Scalar();
  }

  std::vector<double> reals(const YAML::Node& n, const std::string& field) const {
    if (n.IsScalar()) return {real(n, field)};
    if (!n.IsSequence()) fail(n, field, "expected a number or a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(real(n[i], field + "[" + std::to_string(i) + "]"));
    return v;
  }

 private:
  std::string source_;
};

PlantConfig parse_node(const YAML::Node& root, const Reader& r) {
  PlantConfig c;
  if (!root.IsDefined() || root.IsNull()) return c;
  r.only_keys(root, "",
              {"robot", "parameter_file", "mismatch", "friction", "encoder", "brake", "integrator",
               "watchdog_periods", "rest_counts_per_period", "start_pose"});
  if (root["robot"]) c.robot = r.text(root["robot"], "robot");
  if (root["parameter_file"]) c.parameter_file = r.text(root["parameter_file"], "parameter_file");
  if (const auto m = root["mismatch"]) {
    r.only_keys(m, "mismatch", {"mass_scale", "inertia_scale", "geometry_offset_m", "seed"});
    if (m["mass_scale"]) c.mismatch.mass_scale = r.real(m["mass_scale"], "mismatch.mass_scale");
    if (m["inertia_scale"]) c.mismatch.inertia_scale = r.real(m["inertia_scale"], "mismatch.inertia_scale");
    if (m["geometry_offset_m"]) {
      c.mismatch.geometry_offset_m = r.real(m["geometry_offset_m"], "mismatch.geometry_offset_m");
    }
    if (m["seed"]) {
      const long long s = r.integer(m["seed"], "mismatch.seed");
      if (s < 0) r.fail(m["seed"], "mismatch.seed", "expected a non-negative integer");
      c.mismatch.seed = static_cast<unsigned long>(s);
    }
  }
  if (const auto f = root["friction"]) {
    r.only_keys(f, "friction", {"enabled", "viscous", "coulomb", "velocity_scale"});
    if (f["enabled"]) c.friction.enabled = r.boolean(f["enabled"], "friction.enabled");
    if (f["viscous"]) c.friction.viscous = r.reals(f["viscous"], "friction.viscous");
    if (f["coulomb"]) c.friction.coulomb = r.reals(f["coulomb"], "friction.coulomb");
    if (f["velocity_scale"]) c.friction.velocity_scale = r.reals(f["velocity_scale"], "friction.velocity_scale");
  }
  if (const auto e = root["encoder"]) {
    r.only_keys(e, "encoder", {"resolution", "noise_counts", "seed"});
    if (e["resolution"]) c.encoder.resolution = r.reals(e["resolution"], "encoder.resolution");
    if (e["noise_counts"]) c.encoder.noise_counts = r.reals(e["noise_counts"], "encoder.noise_counts");
    if (e["seed"]) {
      const long long s = r.integer(e["seed"], "encoder.seed");
      if (s < 0) r.fail(e["seed"], "encoder.seed", "expected a non-negative integer");
      c.encoder.seed = static_cast<unsigned long long>(s);
    }
  }
  if (const auto b = root["brake"]) {
    r.only_keys(b, "brake", {"damping"});
    if (b["damping"]) c.brake.damping = r.reals(b["damping"], "brake.damping");
  }
  if (const auto i = root["integrator"]) {
    r.only_keys(i, "integrator", {"substeps", "rk4_stiffness_target"});
    if (i["substeps"]) {
      const long long s = r.integer(i["substeps"], "integrator.substeps");
      if (s < 0 || s > 10000) r.fail(i["substeps"], "integrator.substeps", "expected 0 (automatic) to 10000");
      c.substeps = static_cast<int>(s);
    }
    if (i["rk4_stiffness_target"]) {
      c.rk4_stiffness_target = r.real(i["rk4_stiffness_target"], "integrator.rk4_stiffness_target");
    }
  }
  if (root["watchdog_periods"]) {
    const long long w = r.integer(root["watchdog_periods"], "watchdog_periods");
    if (w < 1 || w > 1000000) r.fail(root["watchdog_periods"], "watchdog_periods", "expected 1 to 1000000");
    c.watchdog_periods = static_cast<int>(w);
  }
  if (root["rest_counts_per_period"]) {
    c.rest_counts_per_period = r.real(root["rest_counts_per_period"], "rest_counts_per_period");
  }
  if (root["start_pose"]) {
    if (!root["start_pose"].IsSequence()) r.fail(root["start_pose"], "start_pose", "expected a list of numbers");
    c.start_pose = r.reals(root["start_pose"], "start_pose");
  }
  return c;
}

}  // namespace

PlantConfig parse_plant_config(const std::string& yaml_text, const std::string& source_name) {
  const Reader reader(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw std::invalid_argument(source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  return parse_node(root, reader);
}

PlantConfig load_plant_config(const std::string& yaml_file) {
  std::ifstream in(yaml_file);
  if (!in) throw std::invalid_argument(yaml_file + ": cannot open the plant config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_plant_config(buffer.str(), yaml_file);
}

}  // namespace hil::plant
