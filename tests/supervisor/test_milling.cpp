// Milling contact-force model: known answers from Altintas (Manufacturing Automation, 2nd ed.,
// sec. 2.4), geometry of engagement, symmetries, and the streaming schedule.
#include "hil/supervisor/milling.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

namespace hs = hil::supervisor;
using hs::SpindleDirection;

namespace {

constexpr double kPi = std::numbers::pi;

hs::MillingParameters aluminium(int teeth = 2) {
  hs::MillingParameters p;
  p.coefficients = hs::CuttingCoefficients::aluminium_7075();
  p.tool.teeth = teeth;
  p.tool.diameter_m = 10e-3;
  p.tool.flute_length_m = 20e-3;
  p.stock.min_m = Eigen::Vector3d(-0.1, -0.1, -0.05);
  p.stock.max_m = Eigen::Vector3d(0.1, 0.1, 0.0);
  return p;
}

hs::MillingInput cut(Eigen::Vector3d tip, Eigen::Vector3d velocity, double rpm, SpindleDirection dir,
                     double angle) {
  hs::MillingInput in;
  in.tip_position_m = tip;
  in.velocity_m_s = velocity;
  in.spindle_rpm = rpm;
  in.spindle = dir;
  in.spindle_angle_rad = angle;
  return in;
}

// Average over one revolution by the midpoint rule in the spindle angle.
struct Averages {
  hs::MillingWrench wrench = hs::MillingWrench::Zero();
  double spindle_torque = 0.0;
};
Averages revolution_average(const hs::MillingModel& model, hs::MillingInput in, int steps = 72000) {
  Averages avg;
  const double alpha0 = in.spindle_angle_rad;
  for (int i = 0; i < steps; ++i) {
    in.spindle_angle_rad = alpha0 + 2.0 * kPi * (i + 0.5) / steps;
    const hs::MillingResult r = model.evaluate(in);
    avg.wrench += r.wrench / steps;
    avg.spindle_torque += r.spindle_torque_nm / steps;
  }
  return avg;
}

// Altintas eq. 2.44-2.45 (average forces, clockwise cutter fed along +x, φ from +y towards +x),
// with the axial force added by the same integration: a in mm, c (= f_z) in mm, forces in N.
Eigen::Vector3d altintas_average(const hs::CuttingCoefficients& k, int n, double a, double c, double phi_st,
                                 double phi_ex) {
  auto fx = [&](double p) {
    return n * a * c / (8 * kPi) * (k.k_tc_n_per_mm2 * std::cos(2 * p) - k.k_rc_n_per_mm2 * (2 * p - std::sin(2 * p))) +
           n * a / (2 * kPi) * (-k.k_te_n_per_mm * std::sin(p) + k.k_re_n_per_mm * std::cos(p));
  };
  auto fy = [&](double p) {
    return n * a * c / (8 * kPi) * (k.k_tc_n_per_mm2 * (2 * p - std::sin(2 * p)) + k.k_rc_n_per_mm2 * std::cos(2 * p)) -
           n * a / (2 * kPi) * (k.k_te_n_per_mm * std::cos(p) + k.k_re_n_per_mm * std::sin(p));
  };
  auto fz = [&](double p) { return n * a / (2 * kPi) * (-k.k_ac_n_per_mm2 * c * std::cos(p) + k.k_ae_n_per_mm * p); };
  return {fx(phi_ex) - fx(phi_st), fy(phi_ex) - fy(phi_st), fz(phi_ex) - fz(phi_st)};
}

}  // namespace

// ------------------------------------------------------------------------------ known answers

// Full slot (φ_st = 0, φ_ex = π), M3, feed +x. Altintas eq. 2.44-2.45 reduce to
//   F̄_x = −N a K_rc c/4 − N a K_re/π,   F̄_y = +N a K_tc c/4 + N a K_te/π,
//   F̄_z = +N a K_ac c/π + N a K_ae/2,
// the mean spindle torque to  T̄ = N a R (K_tc c/π + K_te/2),
// and the moment about the tip (load at mid-depth a/2, axial load at radius R) to
//   M̄_x = −(a/2) F̄_y,   M̄_y = (a/2) F̄_x − R (N a/2π)(K_ac c π/2 + 2 K_ae),   M̄_z = +T̄.
TEST(MillingKnownAnswers, SlottingAveragesMatchClosedForm) {
  for (int teeth : {1, 2, 3, 4}) {
    hs::MillingParameters p = aluminium(teeth);
    p.coefficients.k_ac_n_per_mm2 = 120.0;  // exercise the axial terms too
    p.coefficients.k_ae_n_per_mm = 2.5;
    const hs::MillingModel model(p);
    const double rpm = 12000.0;
    const double feed = 0.04;  // m/s = 2400 mm/min
    const hs::MillingInput in = cut({0.0, 0.0, -5e-3}, {feed, 0.0, 0.0}, rpm, SpindleDirection::clockwise, 0.3);
    const Averages avg = revolution_average(model, in);

    const auto& k = p.coefficients;
    const double n = teeth, a = 5.0, c = feed / (teeth * rpm / 60.0) * 1e3, radius = 5e-3;
    const Eigen::Vector3d f(-n * a * k.k_rc_n_per_mm2 * c / 4 - n * a * k.k_re_n_per_mm / kPi,
                            n * a * k.k_tc_n_per_mm2 * c / 4 + n * a * k.k_te_n_per_mm / kPi,
                            n * a * k.k_ac_n_per_mm2 * c / kPi + n * a * k.k_ae_n_per_mm / 2);
    // The general formula agrees with its slotting form.
    EXPECT_LT((altintas_average(k, teeth, a, c, 0.0, kPi) - f).norm(), 1e-9 * f.norm());
    const double torque = n * a * radius * (k.k_tc_n_per_mm2 * c / kPi + k.k_te_n_per_mm / 2);
    const double half_depth = 2.5e-3;
    const Eigen::Vector3d m(-half_depth * f.y(),
                            half_depth * f.x() - radius * n * a / (2 * kPi) *
                                                     (k.k_ac_n_per_mm2 * c * kPi / 2 + 2 * k.k_ae_n_per_mm),
                            torque);

    SCOPED_TRACE(::testing::Message() << "teeth " << teeth);
    // Midpoint rule over 72000 angles: the edge-force jumps at entry/exit cost O(1/steps).
    EXPECT_NEAR(avg.wrench[0], f.x(), 1e-4 * f.norm());
    EXPECT_NEAR(avg.wrench[1], f.y(), 1e-4 * f.norm());
    EXPECT_NEAR(avg.wrench[2], f.z(), 1e-4 * f.norm());
    EXPECT_NEAR(avg.spindle_torque, torque, 1e-4 * torque);
    EXPECT_NEAR(avg.wrench[3], m.x(), 1e-4 * m.norm());
    EXPECT_NEAR(avg.wrench[4], m.y(), 1e-4 * m.norm());
    EXPECT_NEAR(avg.wrench[5], m.z(), 1e-4 * m.norm());
  }
}

// An M4 cutter is the mirror image of an M3 one about the feed direction: F̄_y and M̄_z change sign.
TEST(MillingKnownAnswers, CounterClockwiseSlotIsTheMirrorImage) {
  const hs::MillingParameters p = aluminium(2);
  const hs::MillingModel model(p);
  const double rpm = 9000.0, feed = 0.03;
  const Averages avg =
      revolution_average(model, cut({0.01, -0.02, -4e-3}, {feed, 0.0, 0.0}, rpm, SpindleDirection::counterclockwise, 1.1));
  const auto& k = p.coefficients;
  const double n = 2, a = 4.0, c = feed / (2 * rpm / 60.0) * 1e3;
  EXPECT_NEAR(avg.wrench[0], -n * a * k.k_rc_n_per_mm2 * c / 4 - n * a * k.k_re_n_per_mm / kPi, 0.05);
  EXPECT_NEAR(avg.wrench[1], -(n * a * k.k_tc_n_per_mm2 * c / 4 + n * a * k.k_te_n_per_mm / kPi), 0.05);
  EXPECT_NEAR(avg.wrench[5], -n * a * 5e-3 * (k.k_tc_n_per_mm2 * c / kPi + k.k_te_n_per_mm / 2), 1e-4);
}

// Partial immersion from the overlap of the tool disc with the stock footprint: with the tool
// centre R/2 inside the +y edge, teeth cut from φ_st = arccos(1/2) = π/3 to φ_ex = π (down
// milling); with the centre on the −y edge, from 0 to π/2 (up milling, half immersion).
TEST(MillingKnownAnswers, PartialImmersionAtStockEdgesMatchesAltintas) {
  const hs::MillingParameters p = aluminium(3);
  const hs::MillingModel model(p);
  const double rpm = 10000.0, feed = 0.05, radius = 5e-3;
  const double c = feed / (3 * rpm / 60.0) * 1e3;
  struct Case {
    double centre_y;
    double phi_st, phi_ex;
  };
  for (const Case& cs : {Case{0.1 - radius / 2, kPi / 3, kPi}, Case{-0.1, 0.0, kPi / 2},
                         Case{0.1 - radius * std::cos(2.0), 2.0, kPi}}) {
    const Averages avg =
        revolution_average(model, cut({0.0, cs.centre_y, -3e-3}, {feed, 0.0, 0.0}, rpm, SpindleDirection::clockwise, 0.0));
    const Eigen::Vector3d expected = altintas_average(p.coefficients, 3, 3.0, c, cs.phi_st, cs.phi_ex);
    SCOPED_TRACE(::testing::Message() << "phi_st " << cs.phi_st << " phi_ex " << cs.phi_ex);
    EXPECT_NEAR(avg.wrench[0], expected.x(), 2e-4 * expected.norm());
    EXPECT_NEAR(avg.wrench[1], expected.y(), 2e-4 * expected.norm());
    EXPECT_NEAR(avg.wrench[2], expected.z(), 2e-4 * expected.norm() + 1e-12);
  }
}

// One instant checked against Altintas eq. 2.40 in the feed frame, evaluated by hand: a single
// tooth at φ = π/3 in a slot.
TEST(MillingKnownAnswers, SingleToothInstantMatchesProjection) {
  hs::MillingParameters p = aluminium(1);
  p.moment_about_tip = false;
  const hs::MillingModel model(p);
  const double rpm = 6000.0, feed = 0.02;  // f_z = 0.2 mm
  // M3, feed +x (β = 0): φ_0 = α + π/2, so φ = π/3 needs α = −π/6.
  const hs::MillingResult r =
      model.evaluate(cut({0.0, 0.0, -2e-3}, {feed, 0.0, 0.0}, rpm, SpindleDirection::clockwise, -kPi / 6));
  const auto& k = p.coefficients;
  const double phi = kPi / 3, a = 2.0, h = 0.2 * std::sin(phi);
  const double ft = k.k_tc_n_per_mm2 * a * h + k.k_te_n_per_mm * a;
  const double fr = k.k_rc_n_per_mm2 * a * h + k.k_re_n_per_mm * a;
  EXPECT_EQ(r.engaged_teeth, 1);
  EXPECT_NEAR(r.feed_per_tooth_m, 0.2e-3, 1e-15);
  EXPECT_NEAR(r.axial_depth_m, 2e-3, 1e-15);
  EXPECT_NEAR(r.wrench[0], -ft * std::cos(phi) - fr * std::sin(phi), 1e-9);
  EXPECT_NEAR(r.wrench[1], ft * std::sin(phi) - fr * std::cos(phi), 1e-9);
  EXPECT_EQ(r.wrench[2], 0.0);
  EXPECT_EQ(r.wrench.tail<3>(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(r.spindle_torque_nm, ft * 5e-3, 1e-12);
  EXPECT_NEAR(r.spindle_power_w, ft * 5e-3 * 2 * kPi * rpm / 60, 1e-9);
}

// ------------------------------------------------------------------------------- no cutting

TEST(MillingEngagement, NoCuttingGivesZeroWrench) {
  const hs::MillingModel model(aluminium(2));
  const Eigen::Vector3d v(0.03, 0.01, 0.0);
  auto wrench_at = [&](Eigen::Vector3d tip, Eigen::Vector3d vel, double rpm, SpindleDirection dir) {
    hs::MillingWrench max_abs = hs::MillingWrench::Zero();
    int engaged = 0;
    for (int i = 0; i < 64; ++i) {
      const hs::MillingResult r = model.evaluate(cut(tip, vel, rpm, dir, 2 * kPi * i / 64));
      max_abs = max_abs.cwiseMax(r.wrench.cwiseAbs());
      engaged += r.engaged_teeth;
    }
    return std::make_pair(max_abs.maxCoeff(), engaged);
  };
  // The same cut with a live spindle does load the tool (the cases below are not vacuous).
  EXPECT_GT(wrench_at({0.0, 0.0, -5e-3}, v, 8000, SpindleDirection::clockwise).first, 10.0);
  // Tip above the top face.
  EXPECT_EQ(wrench_at({0.0, 0.0, 1e-4}, v, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  // Outside the footprint by more than the radius (x and y sides, and a corner).
  EXPECT_EQ(wrench_at({0.1 + 5.001e-3, 0.0, -5e-3}, v, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  EXPECT_EQ(wrench_at({0.0, -0.1 - 5.001e-3, -5e-3}, v, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  EXPECT_EQ(wrench_at({0.104, 0.104, -5e-3}, v, 8000, SpindleDirection::counterclockwise), std::make_pair(0.0, 0));
  // Below the stock by more than the flute length.
  EXPECT_EQ(wrench_at({0.0, 0.0, -0.05 - 20.001e-3}, v, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  // Spindle off (M5), or S = 0 with M3.
  EXPECT_EQ(wrench_at({0.0, 0.0, -5e-3}, v, 8000, SpindleDirection::off), std::make_pair(0.0, 0));
  EXPECT_EQ(wrench_at({0.0, 0.0, -5e-3}, v, 0.0, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  // No horizontal feed: the tool spins in its own pocket (vertical motion is not modelled).
  EXPECT_EQ(wrench_at({0.0, 0.0, -5e-3}, {0.0, 0.0, 0.0}, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  EXPECT_EQ(wrench_at({0.0, 0.0, -5e-3}, {0.0, 0.0, -0.01}, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
  // Non-finite input is refused without a throw.
  EXPECT_EQ(wrench_at({NAN, 0.0, -5e-3}, v, 8000, SpindleDirection::clockwise), std::make_pair(0.0, 0));
}

// As the feed tends to zero only the edge forces remain: slot averages −N a K_re/π, N a K_te/π.
TEST(MillingEngagement, VanishingFeedLeavesTheEdgeForces) {
  const hs::MillingParameters p = aluminium(2);
  const hs::MillingModel model(p);
  const Averages avg =
      revolution_average(model, cut({0.0, 0.0, -5e-3}, {1e-8, 0.0, 0.0}, 8000, SpindleDirection::clockwise, 0.0));
  const double n = 2, a = 5.0;
  EXPECT_NEAR(avg.wrench[0], -n * a * p.coefficients.k_re_n_per_mm / kPi, 0.02);
  EXPECT_NEAR(avg.wrench[1], n * a * p.coefficients.k_te_n_per_mm / kPi, 0.02);
}

TEST(MillingEngagement, AxialDepthIsTheFluteOverlapWithTheStock) {
  hs::MillingParameters p = aluminium(2);
  p.stock.min_m.z() = -0.03;
  const hs::MillingModel model(p);
  const Eigen::Vector3d v(0.02, 0.0, 0.0);
  auto depth = [&](double z_tip) {
    return model.evaluate(cut({0.0, 0.0, z_tip}, v, 6000, SpindleDirection::clockwise, 0.0)).axial_depth_m;
  };
  EXPECT_NEAR(depth(-7e-3), 7e-3, 1e-15);     // a_p = z_top − z_tip
  EXPECT_NEAR(depth(-0.025), 20e-3, 1e-15);   // buried deeper than the flute: a_p = flute length
  EXPECT_NEAR(depth(-0.04), 10e-3, 1e-15);    // through the bottom: z_tip + flute − z_bottom
  EXPECT_EQ(depth(0.001), 0.0);
}

// ----------------------------------------------------------------------------- symmetries

TEST(MillingSymmetry, ForceIsLinearInDepthAndAffineInFeedPerTooth) {
  hs::MillingParameters p = aluminium(3);
  const hs::MillingModel model(p);
  p.coefficients.k_te_n_per_mm = p.coefficients.k_re_n_per_mm = 0.0;
  const hs::MillingModel cutting_only(p);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0.0, 2 * kPi);
  const Eigen::Vector3d dir = Eigen::Vector3d(0.6, -0.8, 0.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double alpha = angle(rng);
    auto force = [&](const hs::MillingModel& m, double depth, double speed) -> Eigen::Vector3d {
      return m.wrench(cut({0.0, 0.0, -depth}, speed * dir, 7000, SpindleDirection::clockwise, alpha)).head<3>();
    };
    const Eigen::Vector3d f1 = force(model, 2e-3, 0.02);
    EXPECT_LT((force(model, 4e-3, 0.02) - 2.0 * f1).norm(), 1e-9 * (1.0 + f1.norm()));
    // Affine in f_z with both parts, linear in f_z for the cutting part alone.
    const Eigen::Vector3d f2 = force(model, 2e-3, 0.04), f3 = force(model, 2e-3, 0.06);
    EXPECT_LT(((f3 - f2) - (f2 - f1)).norm(), 1e-9 * (1.0 + f3.norm()));
    const Eigen::Vector3d c1 = force(cutting_only, 2e-3, 0.02);
    EXPECT_LT((force(cutting_only, 2e-3, 0.04) - 2.0 * c1).norm(), 1e-9 * (1.0 + c1.norm()));
    EXPECT_LT((force(cutting_only, 6e-3, 0.06) - 9.0 * c1).norm(), 1e-9 * (1.0 + c1.norm()));
  }
}

// Turning the feed by β turns the wrench by β, once the spindle angle is shifted so that every
// tooth keeps its immersion: φ_j = α + j·2π/N_t + π/2 ± β.
TEST(MillingSymmetry, WrenchRotatesWithTheFeedDirection) {
  const hs::MillingModel model(aluminium(3));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (SpindleDirection dir : {SpindleDirection::clockwise, SpindleDirection::counterclockwise}) {
    const double sign = dir == SpindleDirection::clockwise ? 1.0 : -1.0;
    for (int trial = 0; trial < 50; ++trial) {
      const double alpha = angle(rng), beta = angle(rng);
      const hs::MillingWrench reference =
          model.wrench(cut({0.0, 0.0, -5e-3}, {0.03, 0.0, 0.0}, 9000, dir, alpha + sign * beta));
      const hs::MillingWrench turned = model.wrench(
          cut({0.0, 0.0, -5e-3}, {0.03 * std::cos(beta), 0.03 * std::sin(beta), 0.0}, 9000, dir, alpha));
      const Eigen::Matrix3d rz = Eigen::AngleAxisd(beta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      EXPECT_LT((turned.head<3>() - rz * reference.head<3>()).norm(), 1e-9 * (1.0 + reference.norm()));
      EXPECT_LT((turned.tail<3>() - rz * reference.tail<3>()).norm(), 1e-9 * (1.0 + reference.norm()));
    }
  }
}

TEST(MillingSymmetry, PeriodicInSpindleAngleWithTheToothPitch) {
  for (int teeth : {2, 3, 4}) {
    const hs::MillingModel model(aluminium(teeth));
    const double pitch = 2 * kPi / teeth;
    double largest_half_pitch_change = 0.0;
    for (int i = 0; i < 200; ++i) {
      const double alpha = 0.0314159 * i + 0.001;
      auto w = [&](double a) {
        return model.wrench(cut({0.02, 0.01, -4e-3}, {0.02, 0.025, 0.0}, 7000, SpindleDirection::clockwise, a));
      };
      const hs::MillingWrench base = w(alpha);
      EXPECT_LT((w(alpha + pitch) - base).norm(), 1e-9 * (1.0 + base.norm())) << "teeth " << teeth << " i " << i;
      EXPECT_LT((w(alpha - 3 * pitch) - base).norm(), 1e-9 * (1.0 + base.norm()));
      largest_half_pitch_change = std::max(largest_half_pitch_change, (w(alpha + pitch / 2) - base).norm());
    }
    // The force does vary within a pitch (so the check above is not trivially met).
    EXPECT_GT(largest_half_pitch_change, 10.0) << "teeth " << teeth;
  }
}

// ------------------------------------------------------------------------------ validation

TEST(MillingParameters, InvalidFieldsAreNamed) {
  auto expect_error = [](hs::MillingParameters p, const std::string& field) {
    try {
      const hs::MillingModel model(p, "cell.yaml: milling");
      ADD_FAILURE() << "accepted bad " << field;
    } catch (const hs::MillingError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cell.yaml: milling"), std::string::npos) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
      EXPECT_NE(what.find("expected"), std::string::npos) << what;
    }
  };
  hs::MillingParameters p = aluminium();
  EXPECT_NO_THROW(hs::MillingModel{p});
  p.tool.diameter_m = -1.0;
  expect_error(p, "tool.diameter_m");
  p = aluminium();
  p.tool.teeth = 0;
  expect_error(p, "tool.teeth");
  p = aluminium();
  p.tool.flute_length_m = NAN;
  expect_error(p, "tool.flute_length_m");
  p = aluminium();
  p.coefficients.k_tc_n_per_mm2 = -5.0;
  expect_error(p, "coefficients.k_tc_n_per_mm2");
  p = aluminium();
  p.coefficients.k_re_n_per_mm = INFINITY;
  expect_error(p, "coefficients.k_re_n_per_mm");
  p = aluminium();
  p.stock.max_m.z() = p.stock.min_m.z();
  expect_error(p, "stock.max_m.z");
  p = aluminium();
  p.stock.min_m.y() = NAN;
  expect_error(p, "stock.min_m.y");

  EXPECT_THROW((void)hs::CuttingCoefficients::by_name("titanium"), hs::MillingError);
  try {
    (void)hs::CuttingCoefficients::by_name("titanium");
  } catch (const hs::MillingError& e) {
    EXPECT_NE(std::string(e.what()).find("aluminium_7075, styrofoam"), std::string::npos) << e.what();
  }
  EXPECT_EQ(hs::CuttingCoefficients::by_name("styrofoam").k_tc_n_per_mm2,
            hs::CuttingCoefficients::styrofoam().k_tc_n_per_mm2);
  EXPECT_EQ(hs::CuttingCoefficients::by_name("aluminium_7075").k_tc_n_per_mm2, 796.0);

  const hs::MillingModel model(aluminium());
  hs::MillingScheduleOptions o;
  o.segments_per_tooth_pass = 3;
  EXPECT_THROW(hs::MillingSchedule(model, o), hs::MillingError);
  o = {};
  o.quadrature_points = 0;
  EXPECT_THROW(hs::MillingSchedule(model, o), hs::MillingError);
  o = {};
  o.max_segment_s = 0.0;
  EXPECT_THROW(hs::MillingSchedule(model, o), hs::MillingError);
}

// Styrofoam at SPIDER4's case-study conditions gives forces of the order of 0.1 N.
TEST(MillingParameters, StyrofoamLoadsAreSmall) {
  hs::MillingParameters p = aluminium(2);
  p.coefficients = hs::CuttingCoefficients::styrofoam();
  p.stock.min_m = Eigen::Vector3d(-0.1, -0.07, -0.0254);  // 1 in plate
  const hs::MillingModel model(p);
  const Averages avg =
      revolution_average(model, cut({0.0, 0.0, -5e-3}, {0.02, 0.0, 0.0}, 7000, SpindleDirection::clockwise, 0.0), 7200);
  const double norm = avg.wrench.head<3>().norm();
  EXPECT_GT(norm, 0.05);
  EXPECT_LT(norm, 0.5);
}

// -------------------------------------------------------------------------------- schedule

namespace {

// A straight cut along a line, entering the stock from outside: spindle off for the first
// 20 ms, M3 S12000 until 0.1 s, then S8000. Sampled at SPIDER4's 0.4 ms.
constexpr double kStep = 0.4e-3;
constexpr double kSpindleOn = 0.02, kSpeedChange = 0.1;
const Eigen::Vector3d kStart(-0.106, 0.02, -5e-3);  // the tool disc reaches the stock at 25 ms
const Eigen::Vector3d kFeed(0.04, 0.01, 0.0);

double rpm_at(double t) { return t < kSpindleOn ? 0.0 : (t < kSpeedChange ? 12000.0 : 8000.0); }
SpindleDirection spindle_at(double t) { return t < kSpindleOn ? SpindleDirection::off : SpindleDirection::clockwise; }

std::vector<hs::PathSample> straight_cut(int count) {
  std::vector<hs::PathSample> samples;
  for (int i = 0; i < count; ++i) {
    hs::PathSample s;
    s.time_s = 0.01 + i * kStep;
    s.position_m = kStart + kFeed * s.time_s;
    s.velocity_m_s = kFeed;
    s.spindle_rpm = rpm_at(s.time_s);
    s.spindle = spindle_at(s.time_s);
    samples.push_back(s);
  }
  return samples;
}

// The spindle angle of that path, integrated by hand (angle 0 at the first sample).
double angle_at(double t) {
  const double on = std::max(0.0, std::min(t, kSpeedChange) - kSpindleOn);
  const double after = std::max(0.0, t - kSpeedChange);
  return 2 * kPi * (12000.0 / 60.0 * on + 8000.0 / 60.0 * after);
}

}  // namespace

TEST(MillingSchedule, SegmentsAreContiguousAtTheToothPassingRate) {
  const hs::MillingModel model(aluminium(2));
  hs::MillingScheduleOptions options;
  options.segments_per_tooth_pass = 8;
  const hs::MillingSchedule prototype(model, options);
  hs::MillingSchedule schedule = prototype;
  const std::vector<hs::PathSample> samples = straight_cut(501);  // 0.01 s .. 0.21 s
  std::vector<hs::WrenchSegment> segments;
  schedule.feed(samples, segments);
  schedule.finish(segments);
  ASSERT_FALSE(segments.empty());

  EXPECT_EQ(segments.front().start_time_s, samples.front().time_s);
  const hs::WrenchSegment& last = segments.back();
  EXPECT_NEAR(last.start_time_s + last.duration_s, samples.back().time_s, 1e-15);
  const double fast = 60.0 / (2 * 12000.0 * 8), slow = 60.0 / (2 * 8000.0 * 8);
  int fast_count = 0, slow_count = 0, idle_count = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const hs::WrenchSegment& s = segments[i];
    ASSERT_GT(s.duration_s, 0.0) << i;
    if (i + 1 < segments.size()) {
      EXPECT_NEAR(s.start_time_s + s.duration_s, segments[i + 1].start_time_s, 1e-15) << i;
    }
    const double end = s.start_time_s + s.duration_s;
    if (end <= kSpindleOn) {
      // Spindle off: max_segment_s pieces carrying no force.
      EXPECT_EQ(s.wrench, hs::MillingWrench::Zero()) << i;
      if (end < kSpindleOn - 1e-12) {
        EXPECT_NEAR(s.duration_s, options.max_segment_s, 1e-15) << i;
      }
      ++idle_count;
    } else if (s.start_time_s > kSpindleOn + fast && end < kSpeedChange) {
      EXPECT_NEAR(s.duration_s, fast, 1e-12) << i;
      ++fast_count;
    } else if (s.start_time_s > kSpeedChange + slow && i + 1 < segments.size()) {
      EXPECT_NEAR(s.duration_s, slow, 1e-12) << i;
      ++slow_count;
    }
  }
  EXPECT_EQ(idle_count, 2);  // 10-15 ms, 15-20 ms
  // 80 ms at 400 Hz tooth passing × 8, and 110 ms at 266.7 Hz × 8, less the boundary segments.
  EXPECT_NEAR(fast_count, 0.08 * 3200, 3);
  EXPECT_NEAR(slow_count, 0.11 * 8000.0 / 60 * 2 * 8, 2);
  // Every grid boundary sits at a multiple of 2π/(N_t K) of spindle angle.
  for (const hs::WrenchSegment& s : segments) {
    const double t = s.start_time_s;
    if (t <= kSpindleOn + fast) continue;
    const double grid = angle_at(t) / (2 * kPi / 16);
    EXPECT_NEAR(grid, std::round(grid), 1e-6) << t;
  }
}

TEST(MillingSchedule, IncrementalFeedingEqualsOneShot) {
  const hs::MillingModel model(aluminium(3));
  hs::MillingScheduleOptions options;
  options.segments_per_tooth_pass = 5;
  options.initial_spindle_angle_rad = 0.7;
  const std::vector<hs::PathSample> samples = straight_cut(401);

  hs::MillingSchedule one_shot(model, options);
  std::vector<hs::WrenchSegment> reference;
  one_shot.feed(samples, reference);
  one_shot.finish(reference);

  for (const std::vector<std::size_t>& sizes :
       {std::vector<std::size_t>{100}, std::vector<std::size_t>{1}, std::vector<std::size_t>{7, 1, 33, 100, 2}}) {
    hs::MillingSchedule streamed(model, options);
    std::vector<hs::WrenchSegment> segments;
    std::size_t at = 0, chunk = 0;
    double emitted_until = samples.front().time_s;
    while (at < samples.size()) {
      const std::size_t n = std::min(sizes[chunk++ % sizes.size()], samples.size() - at);
      streamed.feed(std::span<const hs::PathSample>(samples).subspan(at, n), segments);
      at += n;
      // Only segments the samples so far cover are out.
      EXPECT_LE(streamed.emitted_until(), samples[at - 1].time_s);
      EXPECT_GE(streamed.emitted_until(), emitted_until);
      emitted_until = streamed.emitted_until();
      if (!segments.empty()) {
        EXPECT_NEAR(segments.back().start_time_s + segments.back().duration_s, streamed.emitted_until(), 1e-15);
      }
    }
    streamed.finish(segments);
    ASSERT_EQ(segments.size(), reference.size());
    for (std::size_t i = 0; i < segments.size(); ++i) {
      EXPECT_EQ(segments[i].start_time_s, reference[i].start_time_s) << i;
      EXPECT_EQ(segments[i].duration_s, reference[i].duration_s) << i;
      EXPECT_EQ(segments[i].wrench, reference[i].wrench) << i;
    }
  }
}

// Each segment's value against an independent, fine average of the model along the exact path.
TEST(MillingSchedule, SegmentValuesAreIntervalAveragesOfTheModel) {
  hs::MillingParameters p = aluminium(2);
  const hs::MillingModel full(p);
  p.coefficients.k_te_n_per_mm = p.coefficients.k_re_n_per_mm = 0.0;
  const hs::MillingModel cutting_only(p);
  const std::vector<hs::PathSample> samples = straight_cut(501);

  struct Case {
    const hs::MillingModel* model;
    int points;
    double tolerance;  // fraction of the largest instantaneous force
    double revolution_tolerance;
  };
  // The reference is a 4000-point midpoint rule, whose own error at the jumps (≈ jump/4000, a
  // few 0.01 N) dominates what is measured for 3 and 8 Gauss points per piece of constant
  // engagement; 1 point (the piece's midpoint) is visibly coarser.
  for (const Case& cs : {Case{&cutting_only, 3, 5e-4, 2e-5}, Case{&full, 3, 5e-4, 2e-5}, Case{&full, 8, 5e-4, 2e-5},
                         Case{&full, 1, 0.05, 0.02}}) {
    hs::MillingScheduleOptions options;
    options.quadrature_points = cs.points;
    hs::MillingSchedule schedule(*cs.model, options);
    std::vector<hs::WrenchSegment> segments;
    schedule.feed(samples, segments);
    schedule.finish(segments);

    double peak = 0.0, worst = 0.0;
    Eigen::Vector3d scheduled_impulse = Eigen::Vector3d::Zero(), exact_impulse = Eigen::Vector3d::Zero();
    const double window_start = 0.05, window_end = 0.09;  // 16 revolutions at S12000 inside the stock
    for (const hs::WrenchSegment& s : segments) {
      constexpr int kFine = 4000;
      hs::MillingWrench exact = hs::MillingWrench::Zero();
      for (int i = 0; i < kFine; ++i) {
        const double t = s.start_time_s + s.duration_s * (i + 0.5) / kFine;
        const hs::MillingWrench w =
            cs.model->wrench(cut(kStart + kFeed * t, kFeed, rpm_at(t), spindle_at(t), angle_at(t)));
        exact += w / kFine;
        peak = std::max(peak, w.head<3>().norm());
      }
      worst = std::max(worst, (s.wrench.head<3>() - exact.head<3>()).norm());
      if (s.start_time_s >= window_start && s.start_time_s < window_end) {
        scheduled_impulse += s.wrench.head<3>() * s.duration_s;
        exact_impulse += exact.head<3>() * s.duration_s;
      }
    }
    SCOPED_TRACE(::testing::Message() << "points " << cs.points << " peak " << peak << " N, worst " << worst
                                      << " N, impulse error " << (scheduled_impulse - exact_impulse).norm()
                                      << " of " << exact_impulse.norm());
    std::printf("quadrature %d points, %s: peak %.1f N, worst segment error %.4f N, impulse error %.3g of %.4f N·s\n",
                cs.points, cs.model == &full ? "edge + cutting" : "cutting only", peak, worst,
                (scheduled_impulse - exact_impulse).norm(), exact_impulse.norm());
    EXPECT_GT(peak, 50.0);
    EXPECT_LT(worst, cs.tolerance * peak);
    EXPECT_LT((scheduled_impulse - exact_impulse).norm(), cs.revolution_tolerance * exact_impulse.norm());
  }
}

TEST(MillingSchedule, RefusesBadSamples) {
  const hs::MillingModel model(aluminium(2));
  hs::MillingSchedule schedule(model);
  std::vector<hs::WrenchSegment> out;
  std::vector<hs::PathSample> samples = straight_cut(10);
  schedule.feed(std::span<const hs::PathSample>(samples).first(5), out);
  // Time going backwards, named by its index in the whole stream.
  std::vector<hs::PathSample> bad(samples.begin() + 5, samples.end());
  bad[2].time_s = bad[1].time_s;
  try {
    schedule.feed(bad, out);
    ADD_FAILURE() << "accepted a repeated time";
  } catch (const hs::MillingError& e) {
    EXPECT_NE(std::string(e.what()).find("sample 7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("time_s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(schedule.samples_fed(), 5u);  // the refused batch left no trace
  bad = {samples.begin() + 5, samples.end()};
  bad[0].velocity_m_s.y() = NAN;
  EXPECT_THROW(schedule.feed(bad, out), hs::MillingError);
  bad[0].velocity_m_s.y() = 0.0;
  bad[0].spindle_rpm = -1.0;
  EXPECT_THROW(schedule.feed(bad, out), hs::MillingError);
  schedule.feed(std::span<const hs::PathSample>(samples).subspan(5), out);
  schedule.finish(out);
  EXPECT_NEAR(out.back().start_time_s + out.back().duration_s, samples.back().time_s, 1e-15);
  EXPECT_THROW(schedule.feed(samples, out), std::logic_error);
}

// ------------------------------------------------------------------------ material memory

namespace {

hs::MillingParameters small_block(int teeth) {
  hs::MillingParameters p = aluminium(teeth);
  p.stock.min_m = Eigen::Vector3d(-0.03, -0.02, -0.02);
  p.stock.max_m = Eigen::Vector3d(0.03, 0.02, 0.0);
  return p;
}

// Clears a straight pass along x at height y, depth z, in steps of half a cell (as the schedule).
void cut_pass(hs::StockMaterial& material, double y, double z) {
  const double step = 0.5 * material.cell_m();
  for (int i = 0; -0.04 + i * step <= 0.04; ++i) material.remove_tool_at({-0.04 + i * step, y, z});
}

}  // namespace

TEST(MillingMaterial, FreshStockMatchesTheBoxAndASlotRemovesItsVolume) {
  const hs::MillingModel model(small_block(2));
  hs::StockMaterial material(model, 0.05e-3);
  EXPECT_EQ(material.removed_volume_m3(), 0.0);
  EXPECT_EQ(material.top_at(0.0, 0.0), 0.0);
  EXPECT_EQ(material.top_at(0.031, 0.0), -INFINITY);
  for (int i = 0; i < 40; ++i) {
    const hs::MillingInput in = cut({0.001, -0.002, -4e-3}, {0.03, 0.02, 0.0}, 9000, SpindleDirection::clockwise, 0.1 * i);
    EXPECT_EQ(model.wrench(in, material), model.wrench(in));
  }
  // A 4 mm deep slot across the 60 mm block: 60 × (D − 2 half-diagonals) × 4 mm, to a cell.
  cut_pass(material, 0.0, -4e-3);
  const double width = 10e-3 - std::numbers::sqrt2 * 0.05e-3;
  EXPECT_NEAR(material.removed_volume_m3(), 0.06 * width * 4e-3, 0.06 * 0.05e-3 * 4e-3);
  EXPECT_EQ(material.top_at(0.0, 0.0), -4e-3);
  EXPECT_EQ(material.top_at(0.0, 0.006), 0.0);
}

// A pass 8 mm beside an earlier one at the same depth: the teeth cut only from
// φ_st = arccos(s/R − 1) = arccos(0.6) to π (Altintas eq. 2.44-2.45), not the full slot.
TEST(MillingMaterial, StepOverPassSeesItsRadialImmersion) {
  const hs::MillingParameters p = small_block(3);
  const hs::MillingModel model(p);
  hs::StockMaterial material(model, 0.05e-3);
  cut_pass(material, 8e-3, -3e-3);
  const double rpm = 10000.0, feed = 0.05;
  hs::MillingInput in = cut({0.0, 0.0, -3e-3}, {feed, 0.0, 0.0}, rpm, SpindleDirection::clockwise, 0.0);
  Averages avg;
  constexpr int kSteps = 36000;
  for (int i = 0; i < kSteps; ++i) {
    in.spindle_angle_rad = 2 * kPi * (i + 0.5) / kSteps;
    avg.wrench += model.wrench(in, material) / kSteps;
  }
  const double c = feed / (3 * rpm / 60.0) * 1e3;
  const Eigen::Vector3d expected = altintas_average(p.coefficients, 3, 3.0, c, std::acos(0.6), kPi);
  const Eigen::Vector3d slot = altintas_average(p.coefficients, 3, 3.0, c, 0.0, kPi);
  std::printf("step-over pass: %.2f %% from Altintas' partial immersion, slot is %.1f %% away\n",
              100 * (avg.wrench.head<3>() - expected).norm() / expected.norm(), 100 * (slot - expected).norm() / expected.norm());
  // The wall is resolved to a cell half-diagonal (0.035 mm): φ_st to ≈ 0.01 rad.
  EXPECT_LT((avg.wrench.head<3>() - expected).norm(), 0.01 * expected.norm())
      << avg.wrench.head<3>().transpose() << " vs " << expected.transpose();
  EXPECT_GT((slot - expected).norm(), 0.2 * expected.norm());  // the two are far apart
}

// A second layer along the first one's path cuts only what is left under it: every tooth away
// from the wall (φ in [0.3, π − 0.3]) meets exactly the box model's force at the layer depth.
TEST(MillingMaterial, SecondLayerCutsOnlyTheRemainingDepth) {
  const hs::MillingModel model(small_block(1));
  hs::StockMaterial material(model, 0.05e-3);
  cut_pass(material, 0.0, -5e-3);
  int compared = 0;
  for (int i = 0; i < 360; ++i) {
    const double alpha = 2 * kPi * (i + 0.5) / 360;
    const double phi = std::remainder(alpha + kPi / 2, 2 * kPi);  // M3, feed +x
    if (phi < 0.3 || phi > kPi - 0.3) continue;
    const hs::MillingInput deep = cut({0.0, 0.0, -10e-3}, {0.03, 0.0, 0.0}, 8000, SpindleDirection::clockwise, alpha);
    const hs::MillingInput shallow = cut({0.0, 0.0, -5e-3}, {0.03, 0.0, 0.0}, 8000, SpindleDirection::clockwise, alpha);
    const Eigen::Vector3d f = model.wrench(deep, material).head<3>();
    EXPECT_LT((f - model.wrench(shallow).head<3>()).norm(), 1e-9 * f.norm()) << alpha;
    EXPECT_GT(f.norm(), 10.0);
    ++compared;
  }
  EXPECT_GT(compared, 140);  // 40 % of the revolution
}

// Retracing a pass at its own depth finds only the grid's sliver at the walls: teeth within
// about arccos(1 − 2h/R) of the feed normal (h the cell half-diagonal) still see material.
TEST(MillingMaterial, RetracingAPassFindsOnlyTheWallSliver) {
  const hs::MillingParameters p = small_block(2);
  const hs::MillingModel model(p);
  for (double cell : {0.25e-3, 0.05e-3}) {
    hs::StockMaterial material(model, cell);
    cut_pass(material, 0.0, -5e-3);
    const hs::MillingInput in = cut({0.0, 0.0, -5e-3}, {0.04, 0.0, 0.0}, 12000, SpindleDirection::clockwise, 0.0);
    hs::MillingWrench retrace = hs::MillingWrench::Zero();
    for (int i = 0; i < 7200; ++i) {
      hs::MillingInput at = in;
      at.spindle_angle_rad = 2 * kPi * (i + 0.5) / 7200;
      retrace += model.wrench(at, material) / 7200;
    }
    const Eigen::Vector3d slot = revolution_average(model, in, 7200).wrench.head<3>();
    const double ratio = retrace.head<3>().norm() / slot.norm();
    std::printf("retrace at cell %.2f mm: %.1f %% of the slot force\n", cell * 1e3, 100 * ratio);
    EXPECT_LT(ratio, cell > 0.1e-3 ? 0.06 : 0.015);
  }
}

// Streamed through the schedule: two parallel passes 8 mm apart; the second one's mean force is
// the partial immersion with material tracking and the full slot without.
TEST(MillingMaterial, ScheduleRemembersThePreviousPass) {
  const hs::MillingParameters p = small_block(3);
  const hs::MillingModel model(p);
  const double feed = 0.08, rpm = 12000.0, depth = -3e-3;
  // Pass 1 at y = 8 mm, up and over, pass 2 at y = 0, both fed along +x from x = −40 mm.
  const std::vector<Eigen::Vector3d> corners{{-0.04, 8e-3, depth}, {0.04, 8e-3, depth}, {0.04, 8e-3, 5e-3},
                                             {-0.04, 0.0, 5e-3},  {-0.04, 0.0, depth}, {0.04, 0.0, depth}};
  std::vector<hs::PathSample> samples;
  double t = 0.0;
  for (std::size_t leg = 0; leg + 1 < corners.size(); ++leg) {
    const Eigen::Vector3d d = corners[leg + 1] - corners[leg];
    const double duration = d.norm() / feed;
    const int n = static_cast<int>(std::ceil(duration / kStep));
    for (int i = 0; i < n; ++i) {
      hs::PathSample s;
      s.time_s = t + duration * i / n;
      s.position_m = corners[leg] + d * (static_cast<double>(i) / n);
      s.velocity_m_s = d / duration;
      s.spindle_rpm = rpm;
      s.spindle = SpindleDirection::clockwise;
      samples.push_back(s);
    }
    t += duration;
  }
  const double pass2_start = t - 0.08 / feed;
  const double c = feed / (3 * rpm / 60.0) * 1e3;
  for (bool track : {true, false}) {
    hs::MillingScheduleOptions options;
    options.track_material = track;
    options.material_cell_m = 0.1e-3;
    hs::MillingSchedule schedule(model, options);
    std::vector<hs::WrenchSegment> segments;
    schedule.feed(samples, segments);
    schedule.finish(segments);
    // Mean over the middle of pass 2 (x in [−10, 10] mm).
    Eigen::Vector3d impulse = Eigen::Vector3d::Zero();
    double span = 0.0;
    for (const hs::WrenchSegment& s : segments) {
      if (s.start_time_s >= pass2_start + 0.03 / feed && s.start_time_s < pass2_start + 0.05 / feed) {
        impulse += s.wrench.head<3>() * s.duration_s;
        span += s.duration_s;
      }
    }
    const Eigen::Vector3d mean = impulse / span;
    const Eigen::Vector3d expected = altintas_average(p.coefficients, 3, 3.0, c, track ? std::acos(0.6) : 0.0, kPi);
    std::printf("schedule, second pass, material %s: mean force %.2f %% from the expected immersion\n",
                track ? "tracked" : "not tracked", 100 * (mean - expected).norm() / expected.norm());
    EXPECT_LT((mean - expected).norm(), (track ? 0.03 : 0.002) * expected.norm())
        << "track " << track << ": " << mean.transpose() << " vs " << expected.transpose();
    if (track) {
      // Pass 1 (a slot, 80 mm of it over the 60 mm block) and pass 2 (the remaining 2 mm) are gone.
      const double removed = schedule.material()->removed_volume_m3();
      EXPECT_NEAR(removed, 0.06 * (10e-3 + 8e-3) * 3e-3, 0.06 * 0.5e-3 * 3e-3);
    } else {
      EXPECT_EQ(schedule.material(), nullptr);
    }
  }
}
