// Loading and validating the ARROW parameter file (robots/arrow/arrow.yaml).

#include "hil/robots/arrow.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace hil::robots {

void derive_arrow_chains(ArrowParameters& p) {
  // Chains 1-2 on the top track, 3-4 (parallelograms) on the middle one, 5-6 on the bottom
  // one; the two chains of a track mirror each other about the platform's yz plane.
  const double Lz = p.track_spacing_z_m;
  const double a = p.platform_joint_z_m;
  const double track_z[3] = {Lz, 0.0, -Lz};
  const double joint_z[3] = {a, 0.0, -a};
  const double joint_y[3] = {p.outer_joint_y_m, p.middle_joint_y_m, p.outer_joint_y_m};
  for (int i = 0; i < kArrowChains; ++i) {
    const int track = i / 2;
    const bool parallelogram = track == 1;
    ArrowChain& c = p.chains[static_cast<std::size_t>(i)];
    c.arm_length_m = parallelogram ? p.parallelogram_arm_length_m : p.simple_arm_length_m;
    c.arm_mass_kg = c.arm_length_m *
                    (parallelogram ? p.parallelogram_arm_linear_mass_kg_per_m : p.simple_arm_linear_mass_kg_per_m);
    c.track_y_m = p.track_y_m;
    c.track_z_m = track_z[track];
    c.platform_point_m = Eigen::Vector3d(0.0, joint_y[track], joint_z[track]);
    c.r_m = p.r_m;
    c.r_prime_m = p.r_prime_m;
    c.branch = (i % 2 == 0) ? -1.0 : 1.0;  // (−1)^i with i = 1..6
    c.offset_side = (i % 2 == 0) ? 1.0 : -1.0;
  }
}

namespace {

constexpr double kPi = 3.14159265358979323846;

class Reader {
 public:
  Reader(std::string file, YAML::Node root) : file_(std::move(file)), root_(std::move(root)) {
    if (!root_.IsMap()) fail_at(root_, "", "the file must be a map with sections table1, geometry, limits");
  }

  YAML::Node section(const std::string& name, const std::set<std::string>& fields) {
    const YAML::Node s = root_[name];
    if (!s) fail_at(root_, name, "missing section (expected a map)");
    if (!s.IsMap()) fail_at(s, name, "expected a map");
    for (const auto& kv : s) {
      // A key that is a list or a mapping (`[a]: 1`) has no name: as<std::string>
      // would throw yaml-cpp's BadConversion, which names no file.
      if (!kv.first.IsScalar()) fail_at(kv.first, name, "keys must be plain names");
      const std::string key = kv.first.Scalar();
      if (fields.count(key) == 0) fail_at(kv.first, name + "." + key, "unknown field (misspelt?)");
    }
    return s;
  }

  enum class Rule { positive, non_negative, any };

  double number(const YAML::Node& s, const std::string& section, const std::string& key, Rule rule,
                const char* unit) {
    const std::string path = section + "." + key;
    const YAML::Node n = s[key];
    if (!n) fail_at(s, path, std::string("missing field (expected a number in ") + unit + ")");
    double v = 0.0;
    try {
      if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail_at(n, path, std::string("expected a number in ") + unit);
    }
    if (!std::isfinite(v)) fail_at(n, path, "must be finite");
    if (rule == Rule::positive && !(v > 0.0)) fail_at(n, path, describe(v) + " must be > 0");
    if (rule == Rule::non_negative && !(v >= 0.0)) fail_at(n, path, describe(v) + " must be >= 0");
    return v;
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vector(const YAML::Node& s, const std::string& section, const std::string& key) {
    const std::string path = section + "." + key;
    const YAML::Node n = s[key];
    if (!n) fail_at(s, path, "missing field (expected a list of " + std::to_string(N) + " numbers in m)");
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(N))
      fail_at(n, path, "expected a list of " + std::to_string(N) + " numbers in m");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      try {
        v[i] = n[static_cast<std::size_t>(i)].as<double>();
      } catch (const YAML::Exception&) {
        fail_at(n[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]", "expected a number in m");
      }
      if (!std::isfinite(v[i])) fail_at(n, path, "must be finite");
    }
    return v;
  }

  [[noreturn]] void fail_at(const YAML::Node& n, const std::string& path, const std::string& what) const {
    std::ostringstream os;
    os << file_;
    const YAML::Mark mark = n.Mark();
    if (!mark.is_null()) os << ":" << (mark.line + 1);
    os << ": ";
    if (!path.empty()) os << "field '" << path << "': ";
    os << what;
    throw std::runtime_error(os.str());
  }

 private:
  static std::string describe(double v) {
    std::ostringstream os;
    os << "value " << v;
    return os.str();
  }

  std::string file_;
  YAML::Node root_;
};

}  // namespace

ArrowParameters load_arrow_parameters(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error(yaml_path + ": cannot open the ARROW parameter file");
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << yaml_path << ":" << (e.mark.line + 1) << ":" << (e.mark.column + 1) << ": YAML syntax error: " << e.msg;
    throw std::runtime_error(os.str());
  }
  Reader r(yaml_path, root);
  using Rule = Reader::Rule;
  ArrowParameters p;

  const YAML::Node t1 = r.section(
      "table1", {"simple_cart_mass_kg", "parallelogram_cart_mass_kg", "simple_arm_linear_mass_kg_per_m",
                 "parallelogram_arm_linear_mass_kg_per_m", "simple_arm_length_m", "parallelogram_arm_length_m",
                 "platform_mass_kg", "platform_inertia_kgm2", "turntable_actuator_inertia_kgm2",
                 "turntable_total_inertia_kgm2"});
  p.simple_cart_mass_kg = r.number(t1, "table1", "simple_cart_mass_kg", Rule::positive, "kg");
  p.parallelogram_cart_mass_kg = r.number(t1, "table1", "parallelogram_cart_mass_kg", Rule::positive, "kg");
  p.simple_arm_linear_mass_kg_per_m =
      r.number(t1, "table1", "simple_arm_linear_mass_kg_per_m", Rule::non_negative, "kg/m");
  p.parallelogram_arm_linear_mass_kg_per_m =
      r.number(t1, "table1", "parallelogram_arm_linear_mass_kg_per_m", Rule::non_negative, "kg/m");
  p.simple_arm_length_m = r.number(t1, "table1", "simple_arm_length_m", Rule::positive, "m");
  p.parallelogram_arm_length_m = r.number(t1, "table1", "parallelogram_arm_length_m", Rule::positive, "m");
  p.platform_mass_kg = r.number(t1, "table1", "platform_mass_kg", Rule::positive, "kg");
  p.platform_inertia_kgm2 = r.number(t1, "table1", "platform_inertia_kgm2", Rule::positive, "kg·m²");
  p.turntable_actuator_inertia_kgm2 =
      r.number(t1, "table1", "turntable_actuator_inertia_kgm2", Rule::non_negative, "kg·m²");
  p.turntable_total_inertia_kgm2 = r.number(t1, "table1", "turntable_total_inertia_kgm2", Rule::positive, "kg·m²");
  if (!(p.turntable_total_inertia_kgm2 > 2.0 * p.turntable_actuator_inertia_kgm2)) {
    r.fail_at(t1["turntable_total_inertia_kgm2"], "table1.turntable_total_inertia_kgm2",
              "must exceed 2 × turntable_actuator_inertia_kgm2 (eq. 23: I_T = 2 I_act + I_txx, I_txx > 0)");
  }

  const YAML::Node g = r.section(
      "geometry", {"track_spacing_z_m", "platform_joint_z_m", "track_y_m", "outer_joint_y_m", "middle_joint_y_m",
                   "r_m", "r_prime_m", "platform_body_com_m", "workspace_center_y_m", "spindle_offset_m",
                   "gravity_mps2"});
  p.track_spacing_z_m = r.number(g, "geometry", "track_spacing_z_m", Rule::positive, "m");
  p.platform_joint_z_m = r.number(g, "geometry", "platform_joint_z_m", Rule::positive, "m");
  if (!(p.track_spacing_z_m > p.platform_joint_z_m)) {
    r.fail_at(g["track_spacing_z_m"], "geometry.track_spacing_z_m",
              "eq. 1 needs L_z > a (geometry.platform_joint_z_m)");
  }
  p.track_y_m = r.number(g, "geometry", "track_y_m", Rule::any, "m");
  p.outer_joint_y_m = r.number(g, "geometry", "outer_joint_y_m", Rule::any, "m");
  p.middle_joint_y_m = r.number(g, "geometry", "middle_joint_y_m", Rule::any, "m");
  if (p.outer_joint_y_m == p.middle_joint_y_m) {
    r.fail_at(g["middle_joint_y_m"], "geometry.middle_joint_y_m",
              "must differ from outer_joint_y_m: D_3 ≡ D_4 and D_1 on one vertical line leave θz unactuated");
  }
  p.r_m = r.number(g, "geometry", "r_m", Rule::non_negative, "m");
  p.r_prime_m = r.number(g, "geometry", "r_prime_m", Rule::non_negative, "m");
  p.platform_body_com_m = r.vector<2>(g, "geometry", "platform_body_com_m");
  p.workspace_center_y_m = r.number(g, "geometry", "workspace_center_y_m", Rule::any, "m");
  p.spindle_offset_m = r.vector<3>(g, "geometry", "spindle_offset_m");
  p.gravity_mps2 = r.number(g, "geometry", "gravity_mps2", Rule::non_negative, "m/s²");

  const YAML::Node l = r.section(
      "limits", {"actuator_stroke_m", "y_half_range_m", "z_half_range_m", "theta_z_limit_deg", "theta_x_limit_deg",
                 "linear_force_limit_n", "turntable_torque_limit_nm", "period_s"});
  p.actuator_stroke_m = r.number(l, "limits", "actuator_stroke_m", Rule::positive, "m");
  p.y_half_range_m = r.number(l, "limits", "y_half_range_m", Rule::non_negative, "m");
  p.z_half_range_m = r.number(l, "limits", "z_half_range_m", Rule::non_negative, "m");
  const double tz = r.number(l, "limits", "theta_z_limit_deg", Rule::non_negative, "deg");
  if (!(tz < 90.0)) r.fail_at(l["theta_z_limit_deg"], "limits.theta_z_limit_deg", "must be < 90 deg");
  const double tx = r.number(l, "limits", "theta_x_limit_deg", Rule::non_negative, "deg");
  if (!(tx < 180.0)) r.fail_at(l["theta_x_limit_deg"], "limits.theta_x_limit_deg", "must be < 180 deg");
  p.theta_z_limit_rad = tz * kPi / 180.0;
  p.theta_x_limit_rad = tx * kPi / 180.0;
  p.linear_force_limit_n = r.number(l, "limits", "linear_force_limit_n", Rule::positive, "N");
  p.turntable_torque_limit_nm = r.number(l, "limits", "turntable_torque_limit_nm", Rule::positive, "N·m");
  p.period_s = r.number(l, "limits", "period_s", Rule::positive, "s");

  derive_arrow_chains(p);
  // Reachability of the whole eq. 25 box is a property of the combination of fields: build
  // the model once so that a bad file fails here, with its name.
  try {
    const ArrowRobot probe(p);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(yaml_path + ": fields 'geometry' and 'limits' do not fit together: " + e.what());
  }
  return p;
}

}  // namespace hil::robots
