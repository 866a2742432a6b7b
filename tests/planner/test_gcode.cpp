// G-code reader: modal state, units, arcs in every plane, refusals with file/line/column/word.
#include "hil/planner/gcode.hpp"

#include "shared_programs.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

using hil::planner::GcodeError;
using hil::planner::MoveKind;
using hil::planner::parse_gcode;
using hil::planner::read_gcode_file;

namespace {

constexpr double kPi = std::numbers::pi;

GcodeError expect_error(const std::string& text) {
  try {
    (void)parse_gcode(text, "test.gcode");
  } catch (const GcodeError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return GcodeError("", 0, 0, "", "");
}

TEST(Gcode, LinearMovesKeepModalStateAndFeedUnits) {
  const auto p = parse_gcode("G21 G90\nG1 X10 Y0 F600\nY5\nG0 Z2\nX0\n");
  ASSERT_EQ(p.moves.size(), 4u);
  EXPECT_EQ(p.moves[0].kind, MoveKind::linear);
  EXPECT_NEAR(p.moves[0].feed, 0.01, 1e-15);  // 600 mm/min = 10 mm/s
  EXPECT_EQ(p.moves[1].kind, MoveKind::linear);  // G1 is modal
  EXPECT_TRUE(p.moves[1].end.isApprox(Eigen::Vector3d(0.010, 0.005, 0.0)));
  EXPECT_EQ(p.moves[2].kind, MoveKind::rapid);
  EXPECT_EQ(p.moves[3].kind, MoveKind::rapid);
  EXPECT_TRUE(p.moves[3].end.isApprox(Eigen::Vector3d(0.0, 0.005, 0.002)));
  EXPECT_EQ(p.moves[3].line, 5);
}

TEST(Gcode, IncrementalAndInchProgramsAccumulateInMetres) {
  const auto p = parse_gcode("G20 G91\nG1 X1 F10.\nX1 Y-0.5\nG90 X0\n");
  ASSERT_EQ(p.moves.size(), 3u);
  EXPECT_NEAR(p.moves[0].end.x(), 0.0254, 1e-15);
  EXPECT_NEAR(p.moves[1].end.x(), 0.0508, 1e-15);
  EXPECT_NEAR(p.moves[1].end.y(), -0.0127, 1e-15);
  EXPECT_NEAR(p.moves[0].feed, 10 * 0.0254 / 60.0, 1e-15);  // F in inch/min under G20
  EXPECT_NEAR(p.moves[2].end.x(), 0.0, 1e-15);
  EXPECT_NEAR(p.moves[2].end.y(), -0.0127, 1e-15);
}

TEST(Gcode, WordsWithoutSpacesCommentsLineNumbersAndCase) {
  const auto p = parse_gcode("%\nN10 g1x1.5y-2F100. (comment) ; rest\n(only a comment)\nN20G2X3.5Y-2I1J0\n%\n");
  ASSERT_EQ(p.moves.size(), 2u);
  EXPECT_EQ(p.moves[0].block_number, 10);
  EXPECT_TRUE(p.moves[0].end.isApprox(Eigen::Vector3d(1.5e-3, -2e-3, 0)));
  EXPECT_EQ(p.moves[1].kind, MoveKind::arc);
  EXPECT_EQ(p.moves[1].line, 4);
  EXPECT_NEAR(p.moves[1].sweep, -kPi, 1e-12);  // clockwise half circle
}

// Quarter arcs in each plane, both directions: the mid point must be on the expected side.
struct ArcCase {
  const char* text;
  Eigen::Vector3d mid;  // point_at(0.5), mm
  double sweep;
};

TEST(Gcode, ArcsInAllPlanesBothDirectionsIjkAndR) {
  const double s = 10.0 / std::sqrt(2.0);
  const ArcCase cases[] = {
      // G17: X→Y counterclockwise seen from +Z.
      {"G17 G3 X0 Y10 I-10 J0", {s, s, 0}, kPi / 2},
      {"G17 G3 X0 Y10 R10", {s, s, 0}, kPi / 2},
      {"G17 G2 X0 Y10 I-10 J0", {-s, -s, 0}, -3 * kPi / 2},
      {"G17 G2 X0 Y10 R-10", {-s, -s, 0}, -3 * kPi / 2},
      // G18: Z→X counterclockwise seen from +Y.
      {"G18 G3 X0 Z10 I-10 K0", {-s, 0, -s}, 3 * kPi / 2},
      {"G18 G2 X0 Z10 I-10 K0", {s, 0, s}, -kPi / 2},
      {"G18 G2 X0 Z10 R10", {s, 0, s}, -kPi / 2},
      // G19: Y→Z counterclockwise seen from +X.
      {"G19 G3 Y0 Z10 J-10 K0", {0, s, s}, kPi / 2},
      {"G19 G2 Y0 Z10 R10", {0, 10 - s, 10 - s}, -kPi / 2},  // R > 0: short arc about (Y10, Z10)
  };
  for (const ArcCase& c : cases) {
    // Start at (10, 0, 0) for G17/G18 and (0, 10, 0) for G19.
    const std::string start = std::string(c.text).rfind("G19", 0) == 0 ? "G0 Y10\n" : "G0 X10\n";
    const auto p = parse_gcode(start + "F100\n" + c.text + "\n");
    ASSERT_EQ(p.moves.size(), 2u) << c.text;
    const auto& arc = p.moves[1];
    ASSERT_EQ(arc.kind, MoveKind::arc) << c.text;
    EXPECT_NEAR(arc.radius, 0.010, 1e-12) << c.text;
    EXPECT_NEAR(arc.sweep, c.sweep, 1e-12) << c.text;
    EXPECT_TRUE((arc.point_at(0.5) * 1e3).isApprox(c.mid, 1e-9)) << c.text << " mid " << (arc.point_at(0.5) * 1e3).transpose();
    EXPECT_TRUE(arc.point_at(1.0).isApprox(arc.end, 1e-12)) << c.text;
    EXPECT_NEAR(arc.length(), 0.010 * std::abs(arc.sweep), 1e-12) << c.text;
    // The tangent is the derivative direction (checked by finite differences along u).
    const Eigen::Vector3d fd = (arc.point_at(0.30 + 1e-6) - arc.point_at(0.30 - 1e-6)).normalized();
    EXPECT_TRUE(fd.isApprox(arc.tangent_at(0.30), 1e-6)) << c.text;
  }
}

TEST(Gcode, FullCircleAndHelix) {
  const auto p = parse_gcode("G0 X5\nG17 G3 I-5 J0 Z3 F100\n");
  // Axis word Z only: a full circle rising 3 mm.
  ASSERT_EQ(p.moves.size(), 2u);
  EXPECT_NEAR(p.moves[1].sweep, 2 * kPi, 1e-12);
  EXPECT_NEAR(p.moves[1].rise, 0.003, 1e-15);
  EXPECT_NEAR(p.moves[1].length(), std::hypot(2 * kPi * 0.005, 0.003), 1e-12);
}

TEST(Gcode, SharedCircleProgramRuns) {
  HIL_SHARED_PROGRAM(file, "cncjs-circle.gcode");
  const auto p = read_gcode_file(file);
  ASSERT_EQ(p.moves.size(), 7u);
  for (int i = 1; i <= 4; ++i) {
    EXPECT_EQ(p.moves[static_cast<std::size_t>(i)].kind, MoveKind::arc);
    EXPECT_NEAR(p.moves[static_cast<std::size_t>(i)].sweep, -kPi / 2, 1e-12);
    EXPECT_NEAR(p.moves[static_cast<std::size_t>(i)].radius, 0.005, 1e-12);
  }
  EXPECT_NEAR(p.moves[1].feed, 200e-3 / 60, 1e-15);
}

TEST(Gcode, SharedXzArcProgramRuns) {
  HIL_SHARED_PROGRAM(file, "cncjs-arc-xz-plane.gcode");
  const auto p = read_gcode_file(file);
  ASSERT_EQ(p.moves.size(), 2u);
  EXPECT_EQ(p.moves[1].plane, hil::planner::ArcPlane::zx);
  EXPECT_NEAR(p.moves[1].radius, 0.020, 1e-12);
  // RS274: G2 in G18 is clockwise seen from +Y, from +Z through -X to +X: three quarters.
  EXPECT_NEAR(p.moves[1].sweep, -3 * kPi / 2, 1e-12);
}

TEST(Gcode, SharedHelicalProgramIsRefusedAtCutterCompensation) {
  HIL_SHARED_PROGRAM(file, "cncjs-helical-thread-milling.gcode");
  try {
    (void)read_gcode_file(file);
    FAIL() << "G42 must be refused";
  } catch (const GcodeError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.column(), 1);
    EXPECT_EQ(e.word(), "G42");
    EXPECT_NE(std::string(e.what()).find("cutter radius compensation"), std::string::npos) << e.what();
  }
}

TEST(Gcode, HelicalProgramWithoutCompensationParsesInInchesIncremental) {
  // The same program with the G42 D08 line removed: R-form helical arcs, G20, G91, "F100.".
  const auto p = parse_gcode(
      "G17\nG20\nG91\nG01 Z-0.6533 F100. \nG01 X0.0235 Y-0.0939 F10.\nG03 X0.0939 Y0.0939 Z0.0179 R0.0939 \n");
  ASSERT_EQ(p.moves.size(), 3u);
  const auto& arc = p.moves[2];
  EXPECT_NEAR(arc.radius, 0.0939 * 0.0254, 1e-9);
  EXPECT_NEAR(arc.rise, 0.0179 * 0.0254, 1e-12);
  EXPECT_NEAR(arc.sweep, kPi / 2, 1e-6);  // R > 0: the short counterclockwise arc
  EXPECT_TRUE(arc.point_at(1.0).isApprox(arc.end, 1e-9));
}

TEST(Gcode, MalformedProgramsNameLineColumnAndWord) {
  struct Case {
    const char* text;
    int line, column;
    const char* word;
  };
  const Case cases[] = {
      {"G1 X1 F100\nG1 X", 2, 4, "X"},                     // number missing
      {"G1 X1 F100\nG1 X2 (open comment", 2, 7, "("},      // unclosed comment
      {"G0 X1\n  G42 D08 X2\n", 2, 3, "G42"},              // cutter compensation
      {"G55\n", 1, 1, "G55"},                               // other work offset
      {"G0 X1 X2\n", 1, 7, "X2"},                           // duplicate axis
      {"G0 G1 X1\n", 1, 4, "G1"},                           // two motion words
      {"X1\n", 1, 1, "X1"},                                 // no motion mode yet
      {"G1 X1\n", 1, 1, "G1"},                              // no feed
      {"G1 X1 F100\nG1 Y1 A30\n", 2, 7, "A30"},            // rotary axis
      {"G0 X10\nG2 X0 Y10 I-9 F100\n", 2, 1, "G2"},        // end point off the circle
      {"G0 X10\nG17 G2 X0 Y10 K5 F100\n", 2, 15, "K5"},    // K not in the XY plane
      {"G0 X1\nG2 X1 R5 F100\n", 2, 7, "R5"},             // R with coincident ends
      {"G0 X1 @\n", 1, 7, "@"},                             // stray character
      {"G1 X1 F0\n", 1, 7, "F0"},                           // zero feed
      {"G0 X1\nM6\n", 2, 1, "M6"},                          // tool change
      {"G0 X1 N5\n", 1, 7, "N5"},                           // N not first
      {"G0 X1\nG1 I2 F100\n", 2, 4, "I2"},                  // I outside G2/G3
      {"G0 X0\nG2 X30 Y0 R10 F10\n", 2, 11, "R10"},         // radius too small for the chord
  };
  for (const Case& c : cases) {
    const GcodeError e = expect_error(c.text);
    EXPECT_EQ(e.file(), "test.gcode") << c.text;
    EXPECT_EQ(e.line(), c.line) << c.text << " -> " << e.what();
    EXPECT_EQ(e.column(), c.column) << c.text << " -> " << e.what();
    EXPECT_EQ(e.word(), c.word) << c.text << " -> " << e.what();
    EXPECT_FALSE(e.expected().empty());
  }
}

TEST(Gcode, AcceptedNoOpWordsAndProgramEnd) {
  const auto p = parse_gcode("G17 G21 G90 G94 G54 G40 G49 G80\nM3 S7000\nG1 X1 F100\nM5\nM30\nthis is not read\n");
  ASSERT_EQ(p.moves.size(), 1u);
  EXPECT_TRUE(p.ended);
  EXPECT_EQ(p.moves[0].spindle, hil::planner::SpindleState::clockwise);
  EXPECT_EQ(p.moves[0].spindle_rpm, 7000.0);
}

// feed_mm_min (the scenario key, hil-planner --feed-mm-min) is F of the cutting moves: the first
// programmed feed becomes it and the others keep their ratio to it.
TEST(Gcode, FeedOverrideMakesTheFirstProgrammedFeedTheGivenOne) {
  const auto p = parse_gcode("G0 X5\nG1 X1 F600\nG1 X2 F1200\n", "feeds.gcode");
  const double k = hil::planner::feed_override_for(p, 2400.0);
  EXPECT_DOUBLE_EQ(k, 4.0);
  EXPECT_DOUBLE_EQ(p.moves[1].feed * k * 60'000.0, 2400.0);
  EXPECT_DOUBLE_EQ(p.moves[2].feed * k * 60'000.0, 4800.0);
  const auto rapids = parse_gcode("G0 X5\nG0 X1\n", "rapids.gcode");
  try {
    (void)hil::planner::feed_override_for(rapids, 2400.0);
    FAIL() << "a program without a feed has nothing to scale";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rapids.gcode"), std::string::npos) << e.what();
  }
}

}  // namespace
