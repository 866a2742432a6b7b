#include "hil/plant/config.hpp"

#include "hil/yaml/strict.hpp"

#include <climits>

#include <cmath>
#include <numbers>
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
  const std::vector<double> rigid(static_cast<std::size_t>(n), 0.0);
  check_vector("gearhead.stiffness", c.gearhead.stiffness, rigid, n, false);
  check_vector("gearhead.backlash", c.gearhead.backlash, rigid, n, false);
  for (int i = 0; i < n; ++i) {
    if (c.gearhead.backlash[i] > 0.0 && !(c.gearhead.stiffness[i] > 0.0)) {
      field_error("gearhead.backlash[" + std::to_string(i) + "]",
                  "is " + number(c.gearhead.backlash[i]) +
                      " but gearhead.stiffness of that actuator is 0 (rigid): backlash needs a stiffness > 0");
    }
  }
  if (!(std::isfinite(c.gearhead.damping_ratio) && c.gearhead.damping_ratio >= 0.0)) {
    field_error("gearhead.damping_ratio", "is " + number(c.gearhead.damping_ratio) + ", expected a number >= 0");
  }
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

PlantConfig read_plant_config(const yaml::Document& doc) {
  PlantConfig c;
  const yaml::Value top = doc.root();
  if (top.node().IsNull()) return c;
  yaml::Map root = top.map();
  root.only({"robot", "parameter_file", "mismatch", "friction", "encoder", "brake", "gearhead", "integrator",
             "watchdog_periods", "rest_counts_per_period", "start_pose"});
  if (const auto v = root["robot"]) c.robot = v.text();
  if (const auto v = root["parameter_file"]) c.parameter_file = v.text();
  if (const auto node = root["mismatch"]) {
    yaml::Map m = node.map();
    m.only({"mass_scale", "inertia_scale", "geometry_offset_m", "seed"});
    if (const auto v = m["mass_scale"]) c.mismatch.mass_scale = v.positive();
    if (const auto v = m["inertia_scale"]) c.mismatch.inertia_scale = v.positive();
    if (const auto v = m["geometry_offset_m"]) c.mismatch.geometry_offset_m = v.non_negative("m");
    if (const auto v = m["seed"]) c.mismatch.seed = static_cast<unsigned long>(v.integer(0, LLONG_MAX));
  }
  if (const auto node = root["friction"]) {
    yaml::Map f = node.map();
    f.only({"enabled", "viscous", "coulomb", "velocity_scale"});
    if (const auto v = f["enabled"]) c.friction.enabled = v.boolean();
    if (const auto v = f["viscous"]) c.friction.viscous = v.number_or_numbers();
    if (const auto v = f["coulomb"]) c.friction.coulomb = v.number_or_numbers();
    if (const auto v = f["velocity_scale"]) c.friction.velocity_scale = v.number_or_numbers();
  }
  if (const auto node = root["encoder"]) {
    yaml::Map e = node.map();
    e.only({"resolution", "noise_counts", "seed"});
    if (const auto v = e["resolution"]) c.encoder.resolution = v.number_or_numbers();
    if (const auto v = e["noise_counts"]) c.encoder.noise_counts = v.number_or_numbers();
    if (const auto v = e["seed"]) c.encoder.seed = static_cast<unsigned long long>(v.integer(0, LLONG_MAX));
  }
  if (const auto node = root["brake"]) {
    yaml::Map b = node.map();
    b.only({"damping"});
    if (const auto v = b["damping"]) c.brake.damping = v.number_or_numbers();
  }
  if (const auto node = root["gearhead"]) {
    yaml::Map g = node.map();
    g.only({"stiffness", "backlash", "damping_ratio"});
    if (const auto v = g["stiffness"]) c.gearhead.stiffness = v.number_or_numbers();
    if (const auto v = g["backlash"]) c.gearhead.backlash = v.number_or_numbers();
    if (const auto v = g["damping_ratio"]) c.gearhead.damping_ratio = v.non_negative("");
  }
  if (const auto node = root["integrator"]) {
    yaml::Map i = node.map();
    i.only({"substeps", "rk4_stiffness_target"});
    if (const auto v = i["substeps"]) c.substeps = static_cast<int>(v.integer(0, 10000));
    if (const auto v = i["rk4_stiffness_target"]) c.rk4_stiffness_target = v.positive();
  }
  if (const auto v = root["watchdog_periods"]) c.watchdog_periods = static_cast<int>(v.integer(1, 1000000));
  if (const auto v = root["rest_counts_per_period"]) c.rest_counts_per_period = v.positive();
  if (const auto v = root["start_pose"]) c.start_pose = v.numbers();
  return c;
}

}  // namespace

PlantConfig parse_plant_config(const std::string& yaml_text, const std::string& source_name) {
  return yaml::rethrow_as<std::invalid_argument>(
      [&] { return read_plant_config(yaml::Document::parse(yaml_text, source_name)); });
}

PlantConfig load_plant_config(const std::string& yaml_file) {
  return yaml::rethrow_as<std::invalid_argument>(
      [&] { return read_plant_config(yaml::Document::load_file(yaml_file, "plant config file")); });
}

}  // namespace hil::plant
