// Scenario files: the shipped ones load; every kind of mistake is named by file, line and key.

#include "hil/supervisor/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace hil::supervisor {
namespace {

namespace fs = std::filesystem;

std::string write_scenario(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "hil-scenario-tests";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

const char* kGood = R"(robot: spider4
program: planner/programs/spider4-milling.gcode
feed_mm_min: 2400
controllers:
  - {name: a, law: rise_ff_ag, strength: 20, dds: cyclonedds}
  - {name: b, law: rise, strength: 10}
swaps:
  - {at_s: 1.5, to: b}
)";

std::string error_of(const std::string& text) {
  try {
    load_scenario(write_scenario("bad.yaml", text));
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scenario, ShippedScenariosLoad) {
  const fs::path dir = fs::path(project_root()) / "supervisor" / "scenarios";
  int n = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml" || entry.path().filename() == "sets.yaml") continue;
    EXPECT_NO_THROW(load_scenario(entry.path().string())) << entry.path();
    ++n;
  }
  EXPECT_GE(n, 14);
  const Scenario s = load_scenario(default_scenario_path());
  EXPECT_EQ(s.robot, "spider4");
  EXPECT_EQ(s.controllers.at(0).law, "rise_ff_ag");
  EXPECT_EQ(s.timing, "lockstep");
  EXPECT_TRUE(s.milling.enabled);
  EXPECT_DOUBLE_EQ(*s.feed_mm_min, 2400.0);
}

TEST(Scenario, ReadsEveryField) {
  const Scenario s = load_scenario(write_scenario("good.yaml", kGood));
  ASSERT_EQ(s.controllers.size(), 2U);
  EXPECT_EQ(s.controllers[0].dds, "cyclonedds");
  EXPECT_EQ(s.controllers[1].dds, "fastdds");
  ASSERT_EQ(s.swaps.size(), 1U);
  EXPECT_EQ(s.swaps[0].to, "b");
  EXPECT_EQ(s.swaps[0].strength, 30) << "10 above the strongest controller";
  EXPECT_TRUE(fs::exists(s.program));
}

TEST(Scenario, ErrorsNameFileLineAndKey) {
  std::string e = error_of(std::string(kGood) + "colour: red\n");
  EXPECT_NE(e.find("bad.yaml:9"), std::string::npos) << e;
  EXPECT_NE(e.find("'colour'"), std::string::npos) << e;

  e = error_of("robot: spider5\nprogram: planner/programs/spider4-milling.gcode\ncontrollers: [{law: pid}]\n");
  EXPECT_NE(e.find("'robot'"), std::string::npos) << e;
  EXPECT_NE(e.find("spider5"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: nowhere.gcode\ncontrollers: [{law: pid}]\n");
  EXPECT_NE(e.find("'program'"), std::string::npos) << e;

  e = error_of(std::string(kGood) + "plant: {watchdog_periods: 0}\n");
  EXPECT_NE(e.find("plant.watchdog_periods"), std::string::npos) << e;
  EXPECT_NE(load_scenario(write_scenario("wd.yaml", std::string(kGood) + "plant: {watchdog_periods: 40}\n"))
                .watchdog_periods.value_or(0),
            0);

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\nfeed_mm_min: fast\n"
               "controllers: [{law: pid}]\n");
  EXPECT_NE(e.find("bad.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("'feed_mm_min'"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\n"
               "controllers:\n  - {law: pid, strenght: 3}\n");
  EXPECT_NE(e.find("'controllers[0].strenght'"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\ncontrollers: [{law: pid}]\n"
               "swaps: [{at_s: 1, to: nobody}]\n");
  EXPECT_NE(e.find("'swaps[0].to'"), std::string::npos) << e;
  EXPECT_NE(e.find("nobody"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\ncontrollers: [{law: pid}]\n"
               "timing: fast\n");
  EXPECT_NE(e.find("'timing'"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\ncontrollers: [{law: pid}]\n"
               "disturbances: {milling: {enabled: true, teeth: 0}}\n");
  EXPECT_NE(e.find("'disturbances.milling.teeth'"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\ncontrollers: [{law: pid}]\n"
               "disturbances: {wrenches: [{kind: sine, at_s: 1, duration_s: 1, force_n: [1, 2]}]}\n");
  EXPECT_NE(e.find("force_n"), std::string::npos) << e;

  e = error_of("robot: spider4\nprogram: planner/programs/spider4-milling.gcode\n");
  EXPECT_NE(e.find("'controllers'"), std::string::npos) << e;

  e = error_of("robot: [spider4\n");
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
}

}  // namespace
}  // namespace hil::supervisor
