// Path and timing: S-curve against an independent integration of eq. 51, feed constancy,
// acceleration and jerk bounds, C2 continuity, deviation from the programmed geometry.
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"

#include <Eigen/Geometry>
#include "shared_programs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

using namespace hil::planner;

namespace {

std::string scientific(double v) {
  std::ostringstream os;
  os << std::scientific << v;
  return os.str();
}

PlanParameters test_parameters() {
  PlanParameters p;
  p.limits = limits_for("spider4");
  p.period_s = 0.4e-3;
  return p;
}

std::shared_ptr<const Plan> plan_text(const std::string& text, const PlanParameters& params = test_parameters()) {
  return plan_program(parse_gcode(text, "test.gcode"), params);
}

// Distance to the programmed geometry, computed independently by dense sampling of every move.
double distance_to_program(const GcodeProgram& prog, const Eigen::Vector3d& p) {
  double best = 1e9;
  for (const ProgramMove& mv : prog.moves) {
    if (mv.kind == MoveKind::linear || mv.kind == MoveKind::rapid) {
      const Eigen::Vector3d d = mv.end - mv.start;
      const double u = std::clamp((p - mv.start).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (mv.start + u * d - p).norm());
    } else {
      const int n = 400;
      int k_best = 0;
      double d_best = 1e9;
      for (int k = 0; k <= n; ++k) {
        const double d = (mv.point_at(static_cast<double>(k) / n) - p).norm();
        if (d < d_best) { d_best = d; k_best = k; }
      }
      // refine between neighbours
      double lo = std::max(0, k_best - 1) / static_cast<double>(n), hi = std::min(n, k_best + 1) / static_cast<double>(n);
      for (int it = 0; it < 60; ++it) {
        const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
        if ((mv.point_at(a) - p).norm() < (mv.point_at(b) - p).norm()) hi = b; else lo = a;
      }
      best = std::min(best, (mv.point_at(0.5 * (lo + hi)) - p).norm());
    }
  }
  return best;
}

TEST(SCurve, FollowsEq51To54AndItsDerivativesAreConsistent) {
  for (const double length : {0.5, 0.01, 1e-4}) {
    const double V = 0.4, A = 2.0, J = 40.0;
    const SCurveProfile prof(length, V, A, J);
    // Central differences of s, v, a must give v, a, j (independent of the closed forms' consistency);
    // near a jerk switch the difference of a is off by at most J·δ.
    const double d = 1e-6;
    const int n = 20000;
    for (int k = 1; k < n; ++k) {
      const double t = prof.duration() * k / n;
      const PathState st = prof.at(t), lo = prof.at(t - d), hi = prof.at(t + d);
      ASSERT_NEAR((hi.s - lo.s) / (2 * d), st.v, 1e-8) << "L=" << length << " t=" << t;
      ASSERT_NEAR((hi.v - lo.v) / (2 * d), st.a, J * d + 1e-8) << "L=" << length << " t=" << t;
      ASSERT_LE(std::abs(hi.a - lo.a) / (2 * d), J * (1 + 1e-6)) << "L=" << length << " t=" << t;
      ASSERT_LE(std::abs(st.j), J * (1 + 1e-12));
      ASSERT_LE(std::abs(st.a), A * (1 + 1e-12));
      ASSERT_LE(st.v, V * (1 + 1e-12));
      ASSERT_GE(st.v, 0.0);
    }
    EXPECT_NEAR(prof.at(prof.duration()).s, length, 1e-15);
    EXPECT_EQ(prof.at(prof.duration()).v, 0.0);
    // eq. 52-53 at the end of the jerk phase (a = J t1, v = J t1²/2) and of the ramp (v = V, a = 0).
    const double t1 = prof.peak_acceleration() / J;
    EXPECT_NEAR(prof.at(t1).a, J * t1, 1e-12);
    EXPECT_NEAR(prof.at(t1).v, J * t1 * t1 / 2, 1e-15);
    EXPECT_NEAR(prof.at(prof.ramp_time()).v, prof.cruise_speed(), 1e-12);
    EXPECT_NEAR(prof.at(prof.ramp_time()).a, 0.0, 1e-9);
    // eq. 54: the deceleration mirrors the acceleration.
    for (const double tau : {0.1, 0.5, 0.9}) {
      const double t = tau * prof.ramp_time();
      EXPECT_NEAR(prof.at(prof.duration() - t).v, prof.at(t).v, 1e-12);
      EXPECT_NEAR(prof.at(prof.duration() - t).s, length - prof.at(t).s, 1e-12);
    }
    if (length == 0.5) {
      EXPECT_TRUE(prof.reaches_requested_speed());
      EXPECT_EQ(prof.peak_acceleration(), A);
      EXPECT_EQ(prof.cruise_speed(), V);
    } else {
      EXPECT_FALSE(prof.reaches_requested_speed());
      EXPECT_LT(prof.cruise_speed(), V);
      EXPECT_NEAR(prof.cruise_time(), 0.0, 1e-9);
    }
  }
}

TEST(Spline, IsC2AtInnerPointsNaturalAtTheEndsAndInterpolates) {
  const std::vector<Eigen::Vector3d> pts{{0, 0, 0}, {0.01, 0.002, 0}, {0.02, -0.001, 0.003}, {0.025, 0.004, 0.001},
                                         {0.04, 0.0, 0.0}};
  const NaturalCubicSpline sp(pts);
  ASSERT_EQ(sp.spans(), 4);
  for (int i = 0; i < sp.spans(); ++i) {
    const double h = sp.span(i).h;
    EXPECT_NEAR(h, (pts[static_cast<std::size_t>(i + 1)] - pts[static_cast<std::size_t>(i)]).norm(), 1e-15);
    EXPECT_TRUE(sp.position(i, 0).isApprox(pts[static_cast<std::size_t>(i)], 1e-14));
    EXPECT_LT((sp.position(i, h) - pts[static_cast<std::size_t>(i + 1)]).norm(), 1e-15);
    if (i + 1 < sp.spans()) {
      EXPECT_LT((sp.first(i, h) - sp.first(i + 1, 0)).norm(), 1e-12);
      EXPECT_LT((sp.second(i, h) - sp.second(i + 1, 0)).norm(), 1e-9);
    }
  }
  EXPECT_LT(sp.second(0, 0).norm(), 1e-12);
  EXPECT_LT(sp.second(3, sp.span(3).h).norm(), 1e-9);
}

TEST(Spline, ArcLengthAndItsInverseAgainstAFineReference) {
  const std::vector<Eigen::Vector3d> pts{{0, 0, 0}, {0.005, 0.003, 0}, {0.008, 0.0, 0.002}, {0.012, 0.004, 0.0}};
  const NaturalCubicSpline sp(pts);
  for (int i = 0; i < sp.spans(); ++i) {
    const double h = sp.span(i).h;
    // Composite Simpson with 20000 panels as the reference.
    const int n = 20000;
    double ref = 0;
    for (int k = 0; k <= n; ++k) {
      const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      ref += w * sp.first(i, h * k / n).norm();
    }
    ref *= h / n / 3;
    const double gl = sp.arc_length(i, h);
    EXPECT_LT(std::abs(gl - ref) / ref, 1e-10) << "span " << i;
    const double t = sp.parameter_at_length(i, 0.37 * gl, gl);
    EXPECT_NEAR(sp.arc_length(i, t), 0.37 * gl, 1e-13);
  }
}

// Line, tangent arc, a polyline turning 2° per point, a tangent clockwise arc and a tangent line, at
// F2400: one segment, constant feed in cruise.
const char* kSmoothProgram =
    "G21 G90 G17\nG1 X20 Y0 F2400\nG3 X30 Y10 I0 J10\nG1 Y20\nX30.35 Y30\nX31.05 Y40\nX32.1 Y50\n"
    "G2 X43.0896 Y58.9011 I9.9453 J-1.0443\nG1 X53.0349 Y57.8568\n";

TEST(Plan, FeedIsConstantDuringCruise) {
  const auto plan = plan_text(kSmoothProgram);
  ASSERT_EQ(plan->segments().size(), 1u) << "the junctions turn by less than the corner threshold";
  const double F = 2400e-3 / 60;
  PathSampler sampler(plan);
  PathSample prev, cur;
  sampler.sample(0, prev);
  double worst_speed = 0, worst_chord = 0;
  int cruise = 0;
  for (std::size_t k = 1; k < sampler.size(); ++k) {
    sampler.sample(k, cur);
    if (cur.path.v == F && prev.path.v == F) {
      ++cruise;
      worst_speed = std::max(worst_speed, std::abs(cur.velocity.norm() - F) / F);
      // Independent of the planner's own velocity: the chord between consecutive samples.
      worst_chord = std::max(worst_chord, std::abs((cur.position - prev.position).norm() / plan->period() - F) / F);
    }
    prev = cur;
  }
  EXPECT_GT(cruise, 1000);
  EXPECT_LT(worst_speed, 1e-12);
  EXPECT_LT(worst_chord, 1e-6) << "feed error in cruise (chord-measured)";
  RecordProperty("cruise_feed_error_relative", scientific(worst_chord));
}

TEST(Plan, TangentialAccelerationJerkAndNormalAccelerationStayWithinLimits) {
  const auto params = test_parameters();
  for (const char* text : {kSmoothProgram, "G0 X50 Y20 Z-5\nG1 X0 Y0 Z0 F24000\nG0 X10\n"}) {
    const auto plan = plan_text(text, params);
    PathSampler sampler(plan);
    PathSample prev, cur;
    sampler.sample(0, prev);
    const double T = plan->period();
    for (std::size_t k = 1; k < sampler.size(); ++k) {
      sampler.sample(k, cur);
      ASSERT_LE(std::abs(cur.path.a), params.limits.path_acceleration * (1 + 1e-9));
      ASSERT_LE(std::abs(cur.path.j), params.limits.path_jerk * (1 + 1e-9));
      ASSERT_LE(cur.path.v * cur.path.v * cur.curvature, params.limits.normal_acceleration * 1.01);
      if (cur.segment == prev.segment) {
        // Finite differences of the sampled speed and acceleration (independent of the analytic jerk).
        EXPECT_LE(std::abs(cur.path.v - prev.path.v) / T, params.limits.path_acceleration * (1 + 1e-6));
        EXPECT_LE(std::abs(cur.path.a - prev.path.a) / T, params.limits.path_jerk * (1 + 1e-6));
      }
      prev = cur;
    }
    EXPECT_TRUE(cur.position.isApprox(plan->segments().back().spline.position(
        plan->segments().back().spline.spans() - 1, plan->segments().back().spline.span(plan->segments().back().spline.spans() - 1).h)));
    EXPECT_EQ(cur.path.v, 0.0);
  }
}

TEST(Plan, SplineStaysWithinTheStatedToleranceOfTheProgrammedGeometry) {
  const auto params = test_parameters();
  const GcodeProgram prog = parse_gcode(kSmoothProgram, "test.gcode");
  const auto plan = plan_program(prog, params);
  EXPECT_LE(plan->max_deviation(), params.path.path_tolerance);
  PathSampler sampler(plan);
  PathSample s;
  double worst = 0;
  for (std::size_t k = 0; k < sampler.size(); k += 7) {
    sampler.sample(k, s);
    worst = std::max(worst, distance_to_program(prog, s.position));
  }
  EXPECT_LE(worst, params.path.path_tolerance * 1.01) << "independently measured deviation";
  EXPECT_GT(worst, 0.0);
  RecordProperty("max_deviation_m", scientific(worst));
}

TEST(Plan, SharpCornersStopTheTool) {
  const auto plan = plan_text("G1 X10 F1200\nY10\nX0\nY0\n");
  ASSERT_EQ(plan->segments().size(), 4u);
  for (const PlannedSegment& seg : plan->segments()) {
    EXPECT_NEAR(seg.length, 0.010, 1e-12);  // straight sides: the spline is exact
    EXPECT_EQ(seg.profile.at(0).v, 0.0);
    EXPECT_EQ(seg.profile.at(seg.profile.duration()).v, 0.0);
  }
  // Just below the threshold the corner is blended without a stop.
  const double angle = 14.0 * std::numbers::pi / 180;
  const std::string text = "G1 X10 F1200\nX" + std::to_string(10 + 10 * std::cos(angle)) + " Y" +
                           std::to_string(10 * std::sin(angle)) + "\n";
  EXPECT_EQ(plan_text(text)->segments().size(), 1u);
}

TEST(Plan, BlendedCornerTooTightForTheFeedBecomesAStop) {
  // A 10° corner at 24000 mm/min: blending within 5 µm would need far more than 2 m/s².
  const double angle = 10.0 * std::numbers::pi / 180;
  const std::string text = "G1 X50 F24000\nX" + std::to_string(50 + 50 * std::cos(angle)) + " Y" +
                           std::to_string(50 * std::sin(angle)) + "\n";
  const auto fast = plan_text(text);
  EXPECT_EQ(fast->segments().size(), 2u);
}

TEST(Plan, SmallArcAtHighFeedLowersTheSpeedToTheNormalAccelerationLimit) {
  const auto params = test_parameters();
  const auto plan = plan_text("G0 X5\nG3 I-5 J0 F24000\n", params);  // v²/r = 0.16/0.005 = 32 m/s²
  ASSERT_EQ(plan->segments().size(), 2u);
  const PlannedSegment& arc = plan->segments()[1];
  EXPECT_TRUE(arc.speed_lowered_for_curvature);
  EXPECT_LE(arc.profile.cruise_speed() * arc.profile.cruise_speed() * arc.max_curvature,
            params.limits.normal_acceleration * (1 + 1e-9));
  EXPECT_NEAR(arc.length, 2 * std::numbers::pi * 0.005, 1e-6 * arc.length);  // the spline is within 5 µm
}

TEST(Plan, IncrementalInchProgramEndsWhereTheMovesAddUp) {
  const auto plan = plan_text("G20 G91\nG1 X1 F20\nY1\nX-1\nG90 G21 G0 X0 Y0\n");
  PathSampler sampler(plan);
  PathSample s;
  sampler.sample(sampler.size() - 1, s);
  EXPECT_LT(s.position.norm(), 1e-12);
  EXPECT_NEAR(plan->path_length(), 3 * 0.0254 + 0.0254, 1e-12);
  EXPECT_NEAR(plan->segments()[0].requested_speed, 20 * 0.0254 / 60, 1e-15);
}

TEST(Plan, SharedProgramsPlanAndArcsStayOnTheirCircles) {
  for (const char* name : {"cncjs-circle.gcode", "cncjs-arc-xz-plane.gcode"}) {
    HIL_SHARED_PROGRAM(file, name);
    const GcodeProgram prog = read_gcode_file(file);
    const auto plan = plan_program(prog, test_parameters());
    EXPECT_LE(plan->max_deviation(), 5e-6) << name;
    PathSampler sampler(plan);
    PathSample s;
    double worst = 0;
    for (std::size_t k = 0; k < sampler.size(); k += 11) {
      sampler.sample(k, s);
      worst = std::max(worst, distance_to_program(prog, s.position));
    }
    EXPECT_LE(worst, 5e-6 * 1.01) << name;
    sampler.sample(sampler.size() - 1, s);
    EXPECT_TRUE(s.position.isApprox(prog.moves.back().end, 1e-9)) << name;
  }
}

TEST(Plan, FeedAboveTheMachineLimitNamesTheLine) {
  try {
    (void)plan_text("G1 X10 F1000\nG1 X20 F30000\n");
    FAIL();
  } catch (const PlanError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("30000 mm/min"), std::string::npos) << e.what();
  }
  auto params = test_parameters();
  params.path.feed_override = 10.0;  // 2400 → 24000 mm/min: allowed
  const auto plan = plan_text("G1 X100 F2400\n", params);
  EXPECT_NEAR(plan->segments()[0].profile.cruise_speed(), 0.4, 1e-15);
}

TEST(Plan, SampleCountCoversTheWholeDurationAtThePeriod) {
  const auto plan = plan_text("G1 X10 F1200\n");
  PathSampler sampler(plan);
  EXPECT_GE((sampler.size() - 1) * plan->period(), plan->duration() - 1e-12);
  EXPECT_LT((sampler.size() - 2) * plan->period(), plan->duration());
  PathSample s;
  sampler.sample(sampler.size() - 1, s);
  EXPECT_EQ(s.time, plan->duration());
  EXPECT_EQ(s.line, 1);
}

}  // namespace
