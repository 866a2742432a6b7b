// The plan on the real robot models: placement, IKM with consistent q̇, q̈ (checked by finite
// differences of the IKM alone), limit checks before streaming, chunked streaming.
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/robots/robot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

using namespace hil::planner;

namespace {

std::string program_path(const std::string& name) { return std::string(HIL_PLANNER_PROGRAMS_DIR) + "/" + name; }

PlanParameters parameters_for(const hil::robots::Robot& robot, double feed_override = 1.0) {
  PlanParameters p;
  p.limits = limits_for(robot.info().name);
  p.period_s = robot.info().period_s;
  p.path.feed_override = feed_override;
  return p;
}

struct Shipped {
  const char* robot;
  const char* program;
  double feed_override;
};

class ShippedPrograms : public ::testing::TestWithParam<Shipped> {};

TEST_P(ShippedPrograms, FitTheWorkspaceAndTheActuatorsOfTheirRobot) {
  const Shipped c = GetParam();
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot(c.robot);
  const auto plan = plan_program(read_gcode_file(program_path(c.program)), parameters_for(*robot, c.feed_override));
  EXPECT_LE(plan->max_deviation(), 5e-6);
  const TrajectoryStream stream(plan, robot, default_placement(*robot));  // throws on any violation
  EXPECT_GT(stream.peak_force_ratio(), 0.0);
  EXPECT_LE(stream.peak_force_ratio(), 0.8);
  RecordProperty("duration_s", std::to_string(stream.duration()));
  RecordProperty("peak_force_ratio", std::to_string(stream.peak_force_ratio()));
}

INSTANTIATE_TEST_SUITE_P(Planner, ShippedPrograms,
                         ::testing::Values(Shipped{"arrow", "arrow-pyramid.gcode", 1.0},
                                           Shipped{"spider4", "spider4-free-motion.gcode", 1.0},
                                           Shipped{"spider4", "spider4-milling.gcode", 1.0},
                                           Shipped{"spider4", "spider4-milling.gcode", 2.0},
                                           Shipped{"spider4", "spider4-milling.gcode", 20.0},
                                           Shipped{"spider4", "spider4-milling-paper.gcode", 1.0},
                                           Shipped{"spider4", "spider4-milling-paper.gcode", 2.0},
                                           Shipped{"spider4", "spider4-milling-paper.gcode", 20.0}));

// Case study 2's part at the paper's task length: "the execution takes approximately 154 s when
// F = 1200 mm/min" and "SPIDER4 completes the task in approximately 69 s" at 2400 (sec. V-F);
// within 10 % of both (the program is written at F1200; 2400 is the feed override x2).
TEST(Planner, ThePapersPartTakesThePapersTaskTimes) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot("spider4");
  const auto program = read_gcode_file(program_path("spider4-milling-paper.gcode"));
  for (const auto& [feed_override, paper_s] : {std::pair{1.0, 154.0}, std::pair{2.0, 69.0}}) {
    const TrajectoryStream stream(plan_program(program, parameters_for(*robot, feed_override)), robot,
                                  default_placement(*robot));
    EXPECT_NEAR(stream.duration(), paper_s, 0.1 * paper_s) << "at " << 1200 * feed_override << " mm/min";
    RecordProperty("duration_s_at_" + std::to_string(static_cast<int>(1200 * feed_override)), std::to_string(stream.duration()));
  }
}

// q̇ and q̈ from the Jacobians must match central differences of the IKM positions.
void expect_consistent_joint_motion(const char* robot_name, const std::string& text) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot(robot_name);
  const auto plan = plan_program(parse_gcode(text, "test.gcode"), parameters_for(*robot));
  TrajectoryStream stream(plan, robot, default_placement(*robot));
  const double T = stream.step();
  TrajectorySample a, b, c;
  double worst_qd = 0, worst_qdd = 0, scale_qd = 0, scale_qdd = 0;
  const Placement place = default_placement(*robot);
  for (std::size_t k = 1; k + 1 < stream.total_samples(); k += 3) {
    stream.sample(k - 1, a);
    stream.sample(k, b);
    stream.sample(k + 1, c);
    if (a.line != c.line && (b.tool_velocity.norm() < 1e-9)) continue;  // across a stop
    const hil::robots::ActuatorVector qd_fd = (c.q - a.q) / (2 * T);
    const hil::robots::ActuatorVector qdd_fd = (c.q - 2 * b.q + a.q) / (T * T);
    worst_qd = std::max(worst_qd, (qd_fd - b.qd).cwiseAbs().maxCoeff());
    worst_qdd = std::max(worst_qdd, (qdd_fd - b.qdd).cwiseAbs().maxCoeff());
    scale_qd = std::max(scale_qd, b.qd.cwiseAbs().maxCoeff());
    scale_qdd = std::max(scale_qdd, b.qdd.cwiseAbs().maxCoeff());
    // The pose places the tool where the placement says.
    EXPECT_LT((robot->tool_position(b.x) - b.tool_position).norm(), 1e-9);
    EXPECT_NEAR(b.x[3], place.tool_angles[0], 1e-12);
    EXPECT_NEAR(b.x[4], place.tool_angles[1], 1e-12);
  }
  EXPECT_GT(scale_qd, 0.0);
  EXPECT_LT(worst_qd, 1e-5 * scale_qd) << robot_name;
  // Second differences see the jerk switches (O(J T)) and rounding (O(ε q / T²)).
  EXPECT_LT(worst_qdd, 2e-2 * scale_qdd + 1e-6) << robot_name;
}

TEST(Trajectory, JointVelocitiesAndAccelerationsMatchTheIkmOnArrow) {
  expect_consistent_joint_motion("arrow", "G1 X20 Y10 Z-5 F3000\nG2 X40 Y10 I10 J0\nG0 X0 Y0 Z0\n");
}

TEST(Trajectory, JointVelocitiesAndAccelerationsMatchTheIkmOnSpider4) {
  expect_consistent_joint_motion("spider4", "G1 X20 Y10 Z-5 F3000\nG18 G2 X40 Z-5 I10 K0\nG0 X0 Y0 Z0\n");
}

TEST(Trajectory, ChunksConcatenateToTheWholeTrajectory) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot("spider4");
  const auto plan = plan_program(parse_gcode("G1 X10 Y5 F2400\nG0 X0 Y0\n", "t.gcode"), parameters_for(*robot));
  TrajectoryStream stream(plan, robot, default_placement(*robot));
  TrajectoryChunk chunk;
  std::size_t expected_index = 0;
  int chunks = 0;
  TrajectorySample direct;
  TrajectoryStream reference(plan, robot, default_placement(*robot));
  while (stream.next_chunk(chunk, 777)) {
    ++chunks;
    EXPECT_EQ(chunk.first_index, expected_index);
    EXPECT_DOUBLE_EQ(chunk.start_time, std::min(expected_index * stream.step(), stream.duration()));
    EXPECT_EQ(chunk.step, robot->info().period_s);
    for (std::size_t i = 0; i < chunk.samples.size(); ++i) {
      reference.sample(expected_index + i, direct);
      ASSERT_EQ(chunk.samples[i].index, expected_index + i);
      ASSERT_EQ(chunk.samples[i].q, direct.q);
      ASSERT_EQ(chunk.samples[i].line, direct.line);
    }
    expected_index += chunk.samples.size();
    EXPECT_EQ(chunk.last, expected_index == stream.total_samples());
  }
  EXPECT_EQ(expected_index, stream.total_samples());
  EXPECT_TRUE(chunk.last);
  EXPECT_GT(chunks, 1);
  EXPECT_FALSE(stream.next_chunk(chunk, 10));
  stream.rewind();
  ASSERT_TRUE(stream.next_chunk(chunk, 10));
  EXPECT_EQ(chunk.first_index, 0u);
}

TEST(Trajectory, LeavingTheWorkspaceIsRefusedNamingTheLine) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot("spider4");
  const double reach = robot->info().workspace[0].max - robot->info().workspace[0].min;
  const std::string text = "G1 X10 F2400\nY10\nX" + std::to_string(reach * 1e3) + "\n";
  const auto plan = plan_program(parse_gcode(text, "far.gcode"), parameters_for(*robot));
  try {
    TrajectoryStream stream(plan, robot, default_placement(*robot));
    FAIL() << "the move to X" << reach * 1e3 << " must be refused";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.file(), "far.gcode");
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("workspace"), std::string::npos) << e.what();
  }
}

TEST(Trajectory, ActuatorLimitIsCheckedBeforeStreaming) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot("arrow");
  const auto plan = plan_program(parse_gcode("G1 X1 F600\nG0 X50\n", "fast.gcode"), parameters_for(*robot));
  // Keeping 99.9 % of every actuator for the feedback leaves too little for this motion.
  StreamOptions strict;
  strict.force_margin = 0.999;
  try {
    TrajectoryStream stream(plan, robot, default_placement(*robot), strict);
    FAIL() << "expected an actuator limit violation";
  } catch (const PlanError& e) {
    EXPECT_GE(e.line(), 1);
    EXPECT_NE(std::string(e.what()).find("of its limit"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(TrajectoryStream(plan, robot, default_placement(*robot)));
}

TEST(Trajectory, PlacementMovesAndRotatesTheProgram) {
  std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot("arrow");
  const auto plan = plan_program(parse_gcode("G1 X10 F600\n", "p.gcode"), parameters_for(*robot));
  Placement place = default_placement(*robot);
  place.origin += Eigen::Vector3d(0.01, 0.02, -0.01);
  place.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // program X along the base's Y
  TrajectoryStream stream(plan, robot, place);
  TrajectorySample s;
  stream.sample(stream.total_samples() - 1, s);
  EXPECT_LT((s.tool_position - (place.origin + Eigen::Vector3d(0, 0.010, 0))).norm(), 1e-12);
  EXPECT_EQ(s.line, 1);
}

}  // namespace
