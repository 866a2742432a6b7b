// Loading and validation of SPIDER4 parameter files (robots/spider4/spider4.yaml).

#include "hil/robots/spider4.hpp"

#include "hil/yaml/strict.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hil::robots {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

Interval interval(const yaml::Value& v, double unit) {
  const std::vector<double> bounds = v.numbers(2);
  v.require(bounds[0] < bounds[1], "expected [min, max] with min < max");
  return Interval{bounds[0] * unit, bounds[1] * unit};
}

Spider4Parameters read_spider4_parameters(const std::string& yaml_path) {
  const yaml::Document doc = yaml::Document::load_file(yaml_path, "SPIDER4 parameter file");
  yaml::Map root = doc.root().map();
  root.only({"table_I", "gravity", "actuators", "control", "geometry", "wrist", "workspace"});

  Spider4Parameters p;
  yaml::Map t = root["table_I"].map();
  t.only({"rear_arm_length", "forearm_length", "base_radius", "plate_radius", "spindle_offset", "wrist_offset",
          "plate_mass", "rear_arm_mass", "forearm_mass", "rear_arm_inertia", "actuator_inertia",
          "spindle_motor_mass", "psi_motor_mass", "phi_motor_mass"});
  p.rear_arm_length = t["rear_arm_length"].positive("m");
  p.forearm_length = t["forearm_length"].positive("m");
  p.base_radius = t["base_radius"].positive("m");
  p.plate_radius = t["plate_radius"].positive("m");
  p.spindle_offset = t["spindle_offset"].positive("m");
  p.wrist_offset = t["wrist_offset"].positive("m");
  p.plate_mass = t["plate_mass"].positive("kg");
  p.rear_arm_mass = t["rear_arm_mass"].positive("kg");
  p.forearm_mass = t["forearm_mass"].positive("kg");
  p.rear_arm_inertia = t["rear_arm_inertia"].positive("kg·m²");
  p.actuator_inertia = t["actuator_inertia"].positive("kg·m²");
  p.spindle_motor_mass = t["spindle_motor_mass"].positive("kg");
  p.psi_motor_mass = t["psi_motor_mass"].positive("kg");
  p.phi_motor_mass = t["phi_motor_mass"].positive("kg");

  p.gravity = root["gravity"].positive("m/s²");

  yaml::Map a = root["actuators"].map();
  a.only({"gear_ratio", "parallel_torque_limit", "phi_torque_limit", "psi_torque_limit"});
  p.gear_ratio = a["gear_ratio"].positive();
  p.parallel_torque_limit = a["parallel_torque_limit"].positive("N·m");
  p.phi_torque_limit = a["phi_torque_limit"].positive("N·m");
  p.psi_torque_limit = a["psi_torque_limit"].positive("N·m");

  yaml::Map c = root["control"].map();
  c.only({"period_s"});
  p.period_s = c["period_s"].positive("s");

  yaml::Map g = root["geometry"].map();
  g.only({"chain_angles_deg", "rear_arm_com_distance"});
  const std::vector<double> alpha = g["chain_angles_deg"].numbers(4, "deg");
  for (int i = 0; i < 4; ++i) p.chain_angles[i] = alpha[static_cast<std::size_t>(i)] * kDegree;
  p.rear_arm_com_distance = g["rear_arm_com_distance"].positive("m");

  yaml::Map w = root["wrist"].map();
  w.only({"phi_axis_inertia", "psi_axis_inertia"});
  p.phi_axis_inertia = w["phi_axis_inertia"].positive("kg·m²");
  p.psi_axis_inertia = w["psi_axis_inertia"].positive("kg·m²");

  yaml::Map ws = root["workspace"].map();
  ws.only({"x", "y", "z", "phi_deg", "psi_deg"});
  p.workspace[0] = interval(ws["x"], 1.0);
  p.workspace[1] = interval(ws["y"], 1.0);
  p.workspace[2] = interval(ws["z"], 1.0);
  p.workspace[3] = interval(ws["phi_deg"], kDegree);
  p.workspace[4] = interval(ws["psi_deg"], kDegree);
  return p;
}

}  // namespace

Spider4Parameters load_spider4_parameters(const std::string& yaml_path) {
  const Spider4Parameters p =
      yaml::rethrow_as<std::runtime_error>([&] { return read_spider4_parameters(yaml_path); });
  try {
    validate_spider4_parameters(p, yaml_path);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
  return p;
}

void validate_spider4_parameters(const Spider4Parameters& p, const std::string& source) {
  const auto require = [&](bool ok, const std::string& field, const std::string& what) {
    if (!ok) throw std::invalid_argument(source + ": field '" + field + "': " + what);
  };
  const auto positive = [&](double v, const std::string& field) {
    require(std::isfinite(v) && v > 0.0, field, "expected a positive finite number");
  };
  positive(p.rear_arm_length, "table_I.rear_arm_length");
  positive(p.forearm_length, "table_I.forearm_length");
  positive(p.base_radius, "table_I.base_radius");
  positive(p.plate_radius, "table_I.plate_radius");
  positive(p.spindle_offset, "table_I.spindle_offset");
  positive(p.wrist_offset, "table_I.wrist_offset");
  positive(p.plate_mass, "table_I.plate_mass");
  positive(p.rear_arm_mass, "table_I.rear_arm_mass");
  positive(p.forearm_mass, "table_I.forearm_mass");
  positive(p.rear_arm_inertia, "table_I.rear_arm_inertia");
  positive(p.actuator_inertia, "table_I.actuator_inertia");
  positive(p.spindle_motor_mass, "table_I.spindle_motor_mass");
  positive(p.psi_motor_mass, "table_I.psi_motor_mass");
  positive(p.phi_motor_mass, "table_I.phi_motor_mass");
  positive(p.gravity, "gravity");
  positive(p.gear_ratio, "actuators.gear_ratio");
  positive(p.parallel_torque_limit, "actuators.parallel_torque_limit");
  positive(p.phi_torque_limit, "actuators.phi_torque_limit");
  positive(p.psi_torque_limit, "actuators.psi_torque_limit");
  positive(p.period_s, "control.period_s");
  positive(p.rear_arm_com_distance, "geometry.rear_arm_com_distance");
  positive(p.phi_axis_inertia, "wrist.phi_axis_inertia");
  positive(p.psi_axis_inertia, "wrist.psi_axis_inertia");
  require(p.rear_arm_com_distance <= p.rear_arm_length, "geometry.rear_arm_com_distance",
          "expected a distance not beyond the rear arm length L");
  require(p.forearm_length > p.rear_arm_length, "table_I.forearm_length",
          "expected l > L (a delta-like chain reaching past its rear arm)");
  for (int i = 0; i < 4; ++i) {
    require(std::isfinite(p.chain_angles[i]), "geometry.chain_angles_deg", "expected finite angles");
  }
  // The positioning device needs chains in at least two independent directions.
  bool spread = false;
  for (int i = 1; i < 4; ++i) spread = spread || std::abs(std::sin(p.chain_angles[i] - p.chain_angles[0])) > 0.1;
  require(spread, "geometry.chain_angles_deg", "expected chains in at least two distinct directions");
  const char* names[] = {"workspace.x", "workspace.y", "workspace.z", "workspace.phi_deg", "workspace.psi_deg"};
  for (int k = 0; k < 5; ++k) {
    require(std::isfinite(p.workspace[k].min) && std::isfinite(p.workspace[k].max) &&
                p.workspace[k].min < p.workspace[k].max,
            names[k], "expected [min, max] with min < max");
  }
  require(p.workspace[2].min > 0.0, "workspace.z", "expected the plate in front of the base (z > 0)");
  require(p.workspace[4].min > -std::numbers::pi / 2 && p.workspace[4].max < std::numbers::pi / 2,
          "workspace.psi_deg", "expected |psi| < 90 deg (tool pointing away from the base)");
}

}  // namespace hil::robots
