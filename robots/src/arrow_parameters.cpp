// Loading and validating the ARROW parameter file (robots/arrow/arrow.yaml).

#include "hil/robots/arrow.hpp"

#include "hil/yaml/strict.hpp"

#include <cmath>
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

Eigen::Vector2d vector2(const yaml::Value& v) {
  const std::vector<double> n = v.numbers(2, "m");
  return {n[0], n[1]};
}

Eigen::Vector3d vector3(const yaml::Value& v) {
  const std::vector<double> n = v.numbers(3, "m");
  return {n[0], n[1], n[2]};
}

ArrowParameters read_arrow_parameters(const std::string& yaml_path) {
  const yaml::Document doc = yaml::Document::load_file(yaml_path, "ARROW parameter file");
  yaml::Map root = doc.root().map("a mapping with sections table1, geometry, limits");
  root.only({"table1", "geometry", "limits"});
  ArrowParameters p;

  yaml::Map t1 = root["table1"].map();
  t1.only({"simple_cart_mass_kg", "parallelogram_cart_mass_kg", "simple_arm_linear_mass_kg_per_m",
           "parallelogram_arm_linear_mass_kg_per_m", "simple_arm_length_m", "parallelogram_arm_length_m",
           "platform_mass_kg", "platform_inertia_kgm2", "turntable_actuator_inertia_kgm2",
           "turntable_total_inertia_kgm2"});
  p.simple_cart_mass_kg = t1["simple_cart_mass_kg"].positive("kg");
  p.parallelogram_cart_mass_kg = t1["parallelogram_cart_mass_kg"].positive("kg");
  p.simple_arm_linear_mass_kg_per_m = t1["simple_arm_linear_mass_kg_per_m"].non_negative("kg/m");
  p.parallelogram_arm_linear_mass_kg_per_m = t1["parallelogram_arm_linear_mass_kg_per_m"].non_negative("kg/m");
  p.simple_arm_length_m = t1["simple_arm_length_m"].positive("m");
  p.parallelogram_arm_length_m = t1["parallelogram_arm_length_m"].positive("m");
  p.platform_mass_kg = t1["platform_mass_kg"].positive("kg");
  p.platform_inertia_kgm2 = t1["platform_inertia_kgm2"].positive("kg·m²");
  p.turntable_actuator_inertia_kgm2 = t1["turntable_actuator_inertia_kgm2"].non_negative("kg·m²");
  const yaml::Value total = t1["turntable_total_inertia_kgm2"];
  p.turntable_total_inertia_kgm2 = total.positive("kg·m²");
  total.require(p.turntable_total_inertia_kgm2 > 2.0 * p.turntable_actuator_inertia_kgm2,
                "must exceed 2 × turntable_actuator_inertia_kgm2 (eq. 23: I_T = 2 I_act + I_txx, I_txx > 0)");

  yaml::Map g = root["geometry"].map();
  g.only({"track_spacing_z_m", "platform_joint_z_m", "track_y_m", "outer_joint_y_m", "middle_joint_y_m", "r_m",
          "r_prime_m", "platform_body_com_m", "workspace_center_y_m", "spindle_offset_m", "gravity_mps2"});
  const yaml::Value spacing = g["track_spacing_z_m"];
  p.track_spacing_z_m = spacing.positive("m");
  p.platform_joint_z_m = g["platform_joint_z_m"].positive("m");
  spacing.require(p.track_spacing_z_m > p.platform_joint_z_m, "eq. 1 needs L_z > a (geometry.platform_joint_z_m)");
  p.track_y_m = g["track_y_m"].number("m");
  p.outer_joint_y_m = g["outer_joint_y_m"].number("m");
  const yaml::Value middle = g["middle_joint_y_m"];
  p.middle_joint_y_m = middle.number("m");
  middle.require(p.outer_joint_y_m != p.middle_joint_y_m,
                 "must differ from outer_joint_y_m: D_3 ≡ D_4 and D_1 on one vertical line leave θz unactuated");
  p.r_m = g["r_m"].non_negative("m");
  p.r_prime_m = g["r_prime_m"].non_negative("m");
  p.platform_body_com_m = vector2(g["platform_body_com_m"]);
  p.workspace_center_y_m = g["workspace_center_y_m"].number("m");
  p.spindle_offset_m = vector3(g["spindle_offset_m"]);
  p.gravity_mps2 = g["gravity_mps2"].non_negative("m/s²");

  yaml::Map l = root["limits"].map();
  l.only({"actuator_stroke_m", "y_half_range_m", "z_half_range_m", "theta_z_limit_deg", "theta_x_limit_deg",
          "linear_force_limit_n", "turntable_torque_limit_nm", "period_s"});
  p.actuator_stroke_m = l["actuator_stroke_m"].positive("m");
  p.y_half_range_m = l["y_half_range_m"].non_negative("m");
  p.z_half_range_m = l["z_half_range_m"].non_negative("m");
  const yaml::Value theta_z = l["theta_z_limit_deg"];
  const double tz = theta_z.non_negative("deg");
  theta_z.require(tz < 90.0, "must be < 90 deg");
  const yaml::Value theta_x = l["theta_x_limit_deg"];
  const double tx = theta_x.non_negative("deg");
  theta_x.require(tx < 180.0, "must be < 180 deg");
  p.theta_z_limit_rad = tz * kPi / 180.0;
  p.theta_x_limit_rad = tx * kPi / 180.0;
  p.linear_force_limit_n = l["linear_force_limit_n"].positive("N");
  p.turntable_torque_limit_nm = l["turntable_torque_limit_nm"].positive("N·m");
  p.period_s = l["period_s"].positive("s");
  return p;
}

}  // namespace

ArrowParameters load_arrow_parameters(const std::string& yaml_path) {
  ArrowParameters p = yaml::rethrow_as<std::runtime_error>([&] { return read_arrow_parameters(yaml_path); });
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
