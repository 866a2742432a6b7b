// The shipped gain files load for the real models, and bad files are refused with the file,
// field and line named.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/law.hpp"
#include "hil/controller/spider4_laws.hpp"
#include "hil/robots/spider4.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <filesystem>
#include <fstream>

namespace hil::controller {
namespace {

TEST(GainsFiles, EveryShippedLawLoadsForItsRobot) {
  for (const char* robot_name : {"arrow", "spider4"}) {
    const auto robot = robots::make_robot(robot_name);
    for (const std::string& law : law_names(robot_name)) {
      const auto built = make_law(robot_name, law, "", *robot);
      EXPECT_EQ(built->name(), law);
      EXPECT_DOUBLE_EQ(built->sample_period(), robot->info().period_s) << robot_name << " " << law;
    }
  }
}

TEST(GainsFiles, UnknownNamesAreRefused) {
  const auto robot = robots::make_robot("spider4");
  EXPECT_THROW((void)make_law("spider4", "pidff", "", *robot), std::invalid_argument);  // ARROW's name
  EXPECT_THROW((void)make_law("arrow", "pid", "", *robot), std::invalid_argument);      // wrong model
  EXPECT_THROW((void)law_names("delta"), std::invalid_argument);
}

std::string write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("hil_gains_" + name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

void expect_error(const std::string& file, std::string_view law, const std::vector<std::string>& needles) {
  const auto robot = robots::make_robot("arrow");
  try {
    (void)make_law("arrow", law, file, *robot);
    FAIL() << "accepted " << file;
  } catch (const GainsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    for (const auto& n : needles) EXPECT_NE(what.find(n), std::string::npos) << "missing '" << n << "' in: " << what;
  }
}

const char* kGood = R"(robot: arrow
law: pid
groups:
  parallel_module:
    actuators: [0, 1, 2, 3, 4, 5]
    kp: 1000
    ki: 10
    kd: 10
    k_awp: 0.0001
  turntable:
    actuators: [6, 7]
    kp: 100
    ki: 1
    kd: 1
    k_awp: 0.0001
)";

TEST(GainsFiles, ErrorsNameFileFieldAndLine) {
  const auto robot = robots::make_robot("arrow");
  EXPECT_NO_THROW((void)make_law("arrow", "pid", write("good", kGood), *robot));
  std::string s = kGood;
  expect_error(write("negative", std::string(s).replace(s.find("kd: 10"), 6, "kd: -1")), "pid", {"kd", "q"});
  expect_error(write("typo", std::string(s).replace(s.find("kd: 10"), 6, "kdd: 1")), "pid",
               {"groups.parallel_module.kdd", ":8"});
  expect_error(write("text", std::string(s).replace(s.find("kp: 100\n"), 8, "kp: lots\n")), "pid",
               {"groups.turntable.kp", ":12", "expected a number, got 'lots'"});
  expect_error(write("missing", std::string(s).replace(s.find("[6, 7]"), 6, "[6]")), "pid", {"actuators", "index 7"});
  expect_error(write("law", kGood), "pidff", {"law", "'pidff'"});
  expect_error(write("yaml", "robot: [arrow"), "pid", {"not valid YAML"});
  expect_error("/nonexistent/gains.yaml", "pid", {"cannot open the gains file"});
}

TEST(Spider4Model, ProjectorAgreesWithTheModelsRH) {
  const auto robot = robots::make_robot("spider4");
  const auto& spider = dynamic_cast<const robots::Spider4&>(*robot);
  PoseVector x = robot->info().home;
  x[0] += 0.05;
  x[2] += 0.05;
  x[3] = 0.3;
  InverseJacobian J;
  robot->inverse_jacobian(x, J);
  ActuatorMatrix R;
  range_projector(J, R);
  robots::Spider4ChainMatrix RH;
  spider.null_space_projector(x.head<3>(), RH);
  EXPECT_LT((R.topLeftCorner(4, 4) - RH).norm(), 1e-9);
  EXPECT_LT((R.bottomRightCorner(2, 2) - Eigen::Matrix2d::Identity()).norm(), 1e-9);
  EXPECT_LT((R * R - R).norm(), 1e-9);
}

TEST(ArrowModel, RegularisationProjectorOnTheRealModel) {
  const auto robot = robots::make_robot("arrow");
  PoseVector x = robot->info().home;
  InverseJacobian J;
  robot->inverse_jacobian(x, J);
  ActuatorMatrix R;
  range_projector(J, R);
  EXPECT_LT((R * R - R).norm(), 1e-9);
  EXPECT_NEAR(R.trace(), 5.0, 1e-9);
  // The antagonistic forces of 8 actuators for 5 coordinates: 3 directions, all removed.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(J.transpose()), Eigen::ComputeFullV);
  for (int k = 5; k < 8; ++k) EXPECT_LT((R * ActuatorVector(svd.matrixV().col(k))).norm(), 1e-9);
}

}  // namespace
}  // namespace hil::controller
