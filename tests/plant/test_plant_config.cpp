// Plant configuration: defaults per robot, YAML loading, and errors that name the field.

#include "hil/plant/config.hpp"
#include "hil/plant/plant.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>

namespace hil::plant {
namespace {

using testing::AllOf;
using testing::HasSubstr;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "<no error>";
}

const hil::robots::RobotInfo& info_of(const std::string& robot) {
  static const auto arrow = hil::robots::make_robot("arrow");
  static const auto spider4 = hil::robots::make_robot("spider4");
  return robot == "arrow" ? arrow->info() : spider4->info();
}

TEST(PlantConfigDefaults, ArrowLinearAxesAndTurntableHaveTheirOwnValues) {
  const auto& info = info_of("arrow");
  const PlantConfig c = default_plant_config(info);
  ASSERT_EQ(static_cast<int>(c.encoder.resolution.size()), info.actuators);
  for (int i = 0; i < info.actuators; ++i) {
    if (info.actuator_is_angle[i]) {
      EXPECT_DOUBLE_EQ(c.encoder.resolution[i], 2.0 * std::numbers::pi / 20000.0);  // 5000 lines × 4
    } else {
      EXPECT_DOUBLE_EQ(c.encoder.resolution[i], 0.1e-6);
      EXPECT_DOUBLE_EQ(c.friction.coulomb[i], 25.0);
    }
  }
}

TEST(PlantConfigDefaults, Spider4PrincipalEncodersAreOnTheMotorSideOfThe22To1Gear) {
  const auto& info = info_of("spider4");
  const PlantConfig c = default_plant_config(info);
  ASSERT_EQ(static_cast<int>(c.encoder.resolution.size()), info.actuators);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(c.encoder.resolution[i], 2.0 * std::numbers::pi / (262144.0 * 22.0));
  EXPECT_DOUBLE_EQ(c.encoder.resolution[5], 2.0 * std::numbers::pi / (4096.0 * 30.0));  // CHA-20A-30 M1024
}

TEST(PlantConfigDefaults, UnknownRobotIsRefused) {
  hil::robots::RobotInfo info;
  info.name = "delta";
  EXPECT_THAT(error_of([&] { (void)default_plant_config(info); }), HasSubstr("'delta'"));
}

TEST(PlantConfigYaml, ReadsEveryField) {
  const PlantConfig c = parse_plant_config(R"(
robot: spider4
mismatch: {mass_scale: 1.1, inertia_scale: 0.9, geometry_offset_m: 0.0002, seed: 5}
friction:
  enabled: false
  viscous: 3.0
  coulomb: [1, 2, 3, 4, 5, 6]
encoder: {noise_counts: 0.5, seed: 99}
brake: {damping: [100, 100, 100, 100, 10, 10]}
integrator: {substeps: 3, rk4_stiffness_target: 0.2}
watchdog_periods: 8
rest_counts_per_period: 1.5
start_pose: [0.01, 0.0, 1.2, 0.0, 0.0]
)");
  EXPECT_EQ(c.robot, "spider4");
  EXPECT_DOUBLE_EQ(c.mismatch.mass_scale, 1.1);
  EXPECT_EQ(c.mismatch.seed, 5u);
  EXPECT_FALSE(c.friction.enabled);
  EXPECT_EQ(c.friction.viscous, std::vector<double>{3.0});
  EXPECT_EQ(c.friction.coulomb.size(), 6u);
  EXPECT_EQ(c.encoder.seed, 99u);
  EXPECT_EQ(c.substeps, 3);
  EXPECT_DOUBLE_EQ(c.rk4_stiffness_target, 0.2);
  EXPECT_EQ(c.watchdog_periods, 8);
  EXPECT_EQ(c.start_pose.size(), 5u);

  const PlantConfig r = resolve_plant_config(c, info_of("spider4"));
  EXPECT_EQ(r.friction.viscous, std::vector<double>(6, 3.0));  // one number for all actuators
  EXPECT_EQ(r.encoder.noise_counts, std::vector<double>(6, 0.5));
  EXPECT_EQ(r.encoder.resolution, default_plant_config(info_of("spider4")).encoder.resolution);
}

TEST(PlantConfigYaml, ErrorsNameTheSourceLineAndField) {
  EXPECT_THAT(error_of([] { (void)parse_plant_config("robot: arrow\nfriction:\n  colomb: 3\n", "s.yaml"); }),
              AllOf(HasSubstr("s.yaml:3"), HasSubstr("friction.colomb"), HasSubstr("unknown key")));
  EXPECT_THAT(error_of([] { (void)parse_plant_config("friction:\n  viscous: [1, two, 3]\n", "s.yaml"); }),
              AllOf(HasSubstr("s.yaml:2"), HasSubstr("friction.viscous[1]"), HasSubstr("'two'")));
  EXPECT_THAT(error_of([] { (void)parse_plant_config("watchdog_periods: 0\n", "s.yaml"); }),
              AllOf(HasSubstr("s.yaml:1"), HasSubstr("watchdog_periods"), HasSubstr("expected an integer from 1 to")));
  EXPECT_THAT(error_of([] { (void)parse_plant_config("integrator: {substeps: 2.5}\n", "s.yaml"); }),
              AllOf(HasSubstr("integrator.substeps"), HasSubstr("integer")));
  EXPECT_THAT(error_of([] { (void)parse_plant_config("mismatch: [1, 2]\n", "s.yaml"); }),
              AllOf(HasSubstr("mismatch"), HasSubstr("mapping")));
  EXPECT_THAT(error_of([] { (void)parse_plant_config("robot: [arrow\n", "s.yaml"); }),
              AllOf(HasSubstr("s.yaml"), HasSubstr("not valid YAML")));
  EXPECT_THAT(error_of([] { (void)load_plant_config("/nonexistent/plant.yaml"); }),
              HasSubstr("/nonexistent/plant.yaml"));
}

TEST(PlantConfigYaml, LoadsFromAFile) {
  const std::string path = testing::TempDir() + "plant_config_test.yaml";
  {
    std::ofstream out(path);
    out << "robot: arrow\nwatchdog_periods: 7\n";
  }
  const PlantConfig c = load_plant_config(path);
  EXPECT_EQ(c.watchdog_periods, 7);
  std::remove(path.c_str());
}

TEST(PlantConfigResolve, RejectsWrongSizesAndValuesNamingTheField) {
  const auto& info = info_of("arrow");
  PlantConfig c;
  c.robot = "arrow";
  c.friction.viscous = {1, 2, 3};
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }),
              AllOf(HasSubstr("friction.viscous"), HasSubstr("3 values"), HasSubstr("expected 8")));
  c = PlantConfig{};
  c.friction.coulomb = std::vector<double>(8, 1.0);
  c.friction.coulomb[4] = -1.0;
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }),
              AllOf(HasSubstr("friction.coulomb[4]"), HasSubstr(">= 0")));
  c = PlantConfig{};
  c.encoder.resolution = {0.0};
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }), HasSubstr("encoder.resolution[0]"));
  c = PlantConfig{};
  c.brake.damping = {std::nan("")};
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }), HasSubstr("brake.damping[0]"));
  c = PlantConfig{};
  c.mismatch.mass_scale = 0.0;
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }), HasSubstr("mismatch.mass_scale"));
  c = PlantConfig{};
  c.start_pose = {0.0, 0.0};
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }),
              AllOf(HasSubstr("start_pose"), HasSubstr("expected 5")));
  c = PlantConfig{};
  c.robot = "spider4";
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }),
              AllOf(HasSubstr("robot"), HasSubstr("spider4"), HasSubstr("arrow")));
  c = PlantConfig{};
  c.substeps = -1;
  EXPECT_THAT(error_of([&] { (void)resolve_plant_config(c, info); }), HasSubstr("integrator.substeps"));
}

TEST(PlantSimulatorConstruction, BuildsTheTrueRobotWithTheMismatchAndChoosesSubsteps) {
  PlantConfig c;
  c.robot = "spider4";
  c.mismatch.mass_scale = 1.2;
  const PlantSimulator plant(c);
  EXPECT_EQ(plant.info().name, "spider4");
  EXPECT_DOUBLE_EQ(plant.period_s(), plant.info().period_s);
  EXPECT_GE(plant.substeps(), 1);
  // The automatic count keeps h·λ_max at or below the stated target.
  EXPECT_LE(plant.period_s() / plant.substeps() * plant.stiffness_rate(), c.rk4_stiffness_target + 1e-12);
  if (plant.substeps() > 1) {
    EXPECT_GT(plant.period_s() / (plant.substeps() - 1) * plant.stiffness_rate(), c.rk4_stiffness_target);
  }
  // The true machine is heavier than the nominal one: more energy at the same speed.
  const auto nominal = hil::robots::make_robot("spider4");
  const hil::robots::PoseVector v = hil::robots::PoseVector::Constant(plant.info().dof, 0.1);
  EXPECT_GT(plant.robot().kinetic_energy(plant.info().home, v), nominal->kinetic_energy(plant.info().home, v));
}

TEST(PlantSimulatorConstruction, WarnsWhenTheWatchdogIsShorterThanOneAndAHalfPeriods) {
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(16);
  auto logger = std::make_shared<spdlog::logger>("plant-test", sink);
  const auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  PlantConfig c;
  c.watchdog_periods = 1;
  const PlantSimulator one(c);
  c.watchdog_periods = 2;
  const PlantSimulator two(c);
  spdlog::set_default_logger(previous);
  const auto lines = sink->last_formatted();
  int warnings = 0;
  for (const auto& l : lines) warnings += l.find("shorter than 1.5 control periods") != std::string::npos;
  EXPECT_EQ(warnings, 1);
}

// Real time: a watchdog of 25 ms whatever the rate (ARROW 5 kHz, SPIDER4 2.5 kHz); lockstep keeps
// the 5 periods of the config (there a silent period is a whole step timeout).
TEST(PlantConfigDefaults, TheRealTimeWatchdogIsATimeAndLockstepKeepsFivePeriods) {
  EXPECT_EQ(default_watchdog_periods(0.0002, true), 125);
  EXPECT_EQ(default_watchdog_periods(0.0004, true), 63);  // 25.2 ms: never shorter than 25 ms
  EXPECT_EQ(default_watchdog_periods(0.0002, false), 5);
  EXPECT_EQ(default_watchdog_periods(0.0004, false), PlantConfig{}.watchdog_periods);
}

}  // namespace
}  // namespace hil::plant
