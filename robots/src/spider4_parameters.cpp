// Loading and validation of SPIDER4 parameter files (robots/spider4/spider4.yaml).

#include "hil/robots/spider4.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

namespace hil::robots {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

class Reader {
 public:
  Reader(std::string file, YAML::Node root) : file_(std::move(file)), root_(std::move(root)) {}

  [[noreturn]] void fail(const std::string& field, const YAML::Node* node, const std::string& what) const {
    std::ostringstream os;
    os << file_;
    if (node != nullptr && node->IsDefined() && node->Mark().line >= 0) os << ":" << node->Mark().line + 1;
    os << ": field '" << field << "': " << what;
    throw std::runtime_error(os.str());
  }

  YAML::Node section(const std::string& name, std::initializer_list<const char*> allowed_keys) const {
    const YAML::Node node = root_[name];
    if (!node) fail(name, nullptr, "missing section");
    if (!node.IsMap()) fail(name, &node, "expected a mapping");
    reject_unknown(name, node, allowed_keys);
    return node;
  }

  void reject_unknown(const std::string& where, const YAML::Node& map,
                      std::initializer_list<const char*> allowed_keys) const {
    for (const auto& kv : map) {
      // A key that is a list or a mapping (`[a]: 1`) has no name: as<std::string>
      // would throw yaml-cpp's BadConversion, which names no file.
      if (!kv.first.IsScalar()) fail(where.empty() ? "<top>" : where, &kv.first, "keys must be plain names");
      const std::string key = kv.first.Scalar();
      bool known = false;
      for (const char* k : allowed_keys) known = known || key == k;
      if (!known) {
        std::string list;
        for (const char* k : allowed_keys) list += std::string(list.empty() ? "" : ", ") + k;
        fail(where.empty() ? key : where + "." + key, &kv.first, "unknown key (expected one of: " + list + ")");
      }
    }
  }

  double number(const YAML::Node& parent, const std::string& parent_name, const std::string& key) const {
    const std::string field = parent_name.empty() ? key : parent_name + "." + key;
    const YAML::Node node = parent[key];
    if (!node) fail(field, &parent, "missing (expected a number)");
    return scalar(node, field);
  }

  double positive(const YAML::Node& parent, const std::string& parent_name, const std::string& key) const {
    const double v = number(parent, parent_name, key);
    const std::string field = parent_name.empty() ? key : parent_name + "." + key;
    const YAML::Node node = parent[key];
    if (!(v > 0.0)) fail(field, &node, "expected a positive number, got " + str(v));
    return v;
  }

  std::vector<double> numbers(const YAML::Node& parent, const std::string& parent_name, const std::string& key,
                              std::size_t count) const {
    const std::string field = parent_name + "." + key;
    const YAML::Node node = parent[key];
    if (!node) fail(field, &parent, "missing (expected a list of " + std::to_string(count) + " numbers)");
    if (!node.IsSequence() || node.size() != count) {
      fail(field, &node, "expected a list of " + std::to_string(count) + " numbers");
    }
    std::vector<double> out;
    for (std::size_t k = 0; k < count; ++k) out.push_back(scalar(node[k], field + "[" + std::to_string(k) + "]"));
    return out;
  }

  Interval interval(const YAML::Node& parent, const std::string& parent_name, const std::string& key,
                    double unit) const {
    const std::vector<double> v = numbers(parent, parent_name, key, 2);
    const YAML::Node node = parent[key];
    if (!(v[0] < v[1])) fail(parent_name + "." + key, &node, "expected [min, max] with min < max");
    return Interval{v[0] * unit, v[1] * unit};
  }

  [[nodiscard]] const YAML::Node& root() const { return root_; }

 private:
  double scalar(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail(field, &node, "expected a number");
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(field, &node, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(field, &node, "expected a finite number");
    return v;
  }

  static std::string str(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

  std::string file_;
  YAML::Node root_;
};

}  // namespace

Spider4Parameters load_spider4_parameters(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(yaml_path + ": cannot open SPIDER4 parameter file");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(yaml_path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) throw std::runtime_error(yaml_path + ": expected a mapping at the top level");

  const Reader r(yaml_path, root);
  r.reject_unknown("", root, {"table_I", "gravity", "actuators", "control", "geometry", "wrist", "workspace"});

  Spider4Parameters p;
  const YAML::Node t = r.section("table_I", {"rear_arm_length", "forearm_length", "base_radius", "plate_radius",
                                             "spindle_offset", "wrist_offset", "plate_mass", "rear_arm_mass",
                                             "forearm_mass", "rear_arm_inertia", "actuator_inertia",
                                             "spindle_motor_mass", "psi_motor_mass", "phi_motor_mass"});
  p.rear_arm_length = r.positive(t, "table_I", "rear_arm_length");
  p.forearm_length = r.positive(t, "table_I", "forearm_length");
  p.base_radius = r.positive(t, "table_I", "base_radius");
  p.plate_radius = r.positive(t, "table_I", "plate_radius");
  p.spindle_offset = r.positive(t, "table_I", "spindle_offset");
  p.wrist_offset = r.positive(t, "table_I", "wrist_offset");
  p.plate_mass = r.positive(t, "table_I", "plate_mass");
  p.rear_arm_mass = r.positive(t, "table_I", "rear_arm_mass");
  p.forearm_mass = r.positive(t, "table_I", "forearm_mass");
  p.rear_arm_inertia = r.positive(t, "table_I", "rear_arm_inertia");
  p.actuator_inertia = r.positive(t, "table_I", "actuator_inertia");
  p.spindle_motor_mass = r.positive(t, "table_I", "spindle_motor_mass");
  p.psi_motor_mass = r.positive(t, "table_I", "psi_motor_mass");
  p.phi_motor_mass = r.positive(t, "table_I", "phi_motor_mass");

  if (!root["gravity"]) r.fail("gravity", nullptr, "missing (expected a positive number, m/s^2)");
  p.gravity = r.positive(root, "", "gravity");

  const YAML::Node a =
      r.section("actuators", {"gear_ratio", "parallel_torque_limit", "phi_torque_limit", "psi_torque_limit"});
  p.gear_ratio = r.positive(a, "actuators", "gear_ratio");
  p.parallel_torque_limit = r.positive(a, "actuators", "parallel_torque_limit");
  p.phi_torque_limit = r.positive(a, "actuators", "phi_torque_limit");
  p.psi_torque_limit = r.positive(a, "actuators", "psi_torque_limit");

  const YAML::Node c = r.section("control", {"period_s"});
  p.period_s = r.positive(c, "control", "period_s");

  const YAML::Node g = r.section("geometry", {"chain_angles_deg", "rear_arm_com_distance"});
  const std::vector<double> alpha = r.numbers(g, "geometry", "chain_angles_deg", 4);
  for (int i = 0; i < 4; ++i) p.chain_angles[i] = alpha[i] * kDegree;
  p.rear_arm_com_distance = r.positive(g, "geometry", "rear_arm_com_distance");

  const YAML::Node w = r.section("wrist", {"phi_axis_inertia", "psi_axis_inertia"});
  p.phi_axis_inertia = r.positive(w, "wrist", "phi_axis_inertia");
  p.psi_axis_inertia = r.positive(w, "wrist", "psi_axis_inertia");

  const YAML::Node ws = r.section("workspace", {"x", "y", "z", "phi_deg", "psi_deg"});
  p.workspace[0] = r.interval(ws, "workspace", "x", 1.0);
  p.workspace[1] = r.interval(ws, "workspace", "y", 1.0);
  p.workspace[2] = r.interval(ws, "workspace", "z", 1.0);
  p.workspace[3] = r.interval(ws, "workspace", "phi_deg", kDegree);
  p.workspace[4] = r.interval(ws, "workspace", "psi_deg", kDegree);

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
