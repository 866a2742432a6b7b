// The machine's parameters have one table (hil/plant/machine.hpp): hil-plant's options are built
// from it, the launcher's argument list parses back into the same values, and a value out of a
// parameter's range is refused with the table's words.
#include "plant_node.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace hil::plant {
namespace {

// Parses `args` as hil-plant's command line; returns CLI11's message when it refuses them.
std::string parse(const std::vector<std::string>& args, PlantOptions& out) {
  CLI::App app;
  add_plant_options(app, out);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(MachineOptions, TheLaunchersArgumentsParseBackIntoTheSameMachine) {
  PlantOptions given;
  given.robot = "spider4";
  given.machine = MachineOptions{1.07, 0.93, 1.25e-4, 0.37, false, 17, 0, 220.0, 1.0, 0.07, 3};
  PlantOptions parsed;
  ASSERT_EQ(parse(plant_arguments(given), parsed), "");
  EXPECT_EQ(parsed.robot, "spider4");
  for (const MachineParameter& p : kMachineParameters) {
    SCOPED_TRACE(std::string(p.key));
    if (p.real != nullptr) {
      EXPECT_EQ(parsed.machine.*p.real, given.machine.*p.real);  // bit for bit
    }
    if (p.count != nullptr) {
      EXPECT_EQ(parsed.machine.*p.count, given.machine.*p.count);
    }
    if (p.on != nullptr) {
      EXPECT_EQ(parsed.machine.*p.on, given.machine.*p.on);
    }
  }
  // The defaults give the defaults back.
  PlantOptions defaults;
  ASSERT_EQ(parse(plant_arguments(PlantOptions{}), defaults), "");
  EXPECT_TRUE(defaults.machine.friction);
  EXPECT_EQ(defaults.machine.failover_after_missing, MachineOptions{}.failover_after_missing);
}

TEST(MachineOptions, AnOptionOutOfItsRangeIsRefusedInTheTablesWords) {
  for (const MachineParameter& p : kMachineParameters) {
    if (p.on != nullptr) continue;
    SCOPED_TRACE(std::string(p.key));
    PlantOptions o;
    const std::string error = parse({std::string(p.flag), "-1"}, o);
    EXPECT_NE(error.find(out_of_range(p, -1.0)), std::string::npos) << error;
    EXPECT_FALSE(out_of_range(p, -1.0).empty());
  }
  PlantOptions o;
  EXPECT_NE(parse({"--mass-scale", "heavy"}, o).find("expected a number, got 'heavy'"), std::string::npos);
  EXPECT_EQ(out_of_range(kMachineParameters[0], 1.0), "");
}

// The scenario's catalogue units (N·m/arcmin, arcmin) reach the plant in radians, on the
// actuators that have a rotor behind a gearhead, and nowhere else.
TEST(MachineOptions, GearheadsInCatalogueUnitsReachTheGearedActuatorsInRadians) {
  PlantOptions o;
  o.robot = "spider4";
  o.machine.gearhead_stiffness_nm_per_arcmin = 220.0;
  o.machine.gearhead_backlash_arcmin = 1.0;
  const PlantConfig c = make_plant_config(o);
  const double arcmin = 3.14159265358979323846 / 10800.0;
  ASSERT_EQ(c.gearhead.stiffness.size(), 6U);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(c.gearhead.stiffness[i], 756'304.3, 0.1);  // 220 N·m per 2.909e-4 rad
    EXPECT_NEAR(c.gearhead.backlash[i], arcmin, 1e-12);
  }
  EXPECT_EQ(c.gearhead.stiffness[4], 0.0);  // the wrist's gears are not modelled
  EXPECT_EQ(c.gearhead.stiffness[5], 0.0);
  EXPECT_TRUE(make_plant_config(PlantOptions{}).gearhead.stiffness.empty());  // rigid unless asked

  // Refused, naming the scenario key and why.
  const auto refusal = [](const PlantOptions& options) -> std::string {
    try {
      (void)make_plant_config(options);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  PlantOptions arrow;
  arrow.robot = "arrow";
  arrow.machine.gearhead_stiffness_nm_per_arcmin = 220.0;
  const std::string direct_drive = refusal(arrow);
  EXPECT_NE(direct_drive.find("plant.gearhead_stiffness_nm_per_arcmin"), std::string::npos) << direct_drive;
  EXPECT_NE(direct_drive.find("no geared actuator"), std::string::npos) << direct_drive;
  PlantOptions loose;
  loose.robot = "spider4";
  loose.machine.gearhead_backlash_arcmin = 1.0;
  const std::string no_spring = refusal(loose);
  EXPECT_NE(no_spring.find("plant.gearhead_backlash_arcmin"), std::string::npos) << no_spring;
}

// plant.integrator_substeps (--substeps): the plant integrates with that many RK4 sub-steps, and
// 0 leaves the count to the drive's stiffness (PlantSimulator's automatic choice).
TEST(MachineOptions, TheSubstepsOptionReachesTheIntegrator) {
  PlantOptions o;
  o.robot = "spider4";
  const PlantSimulator automatic(make_plant_config(o));
  EXPECT_GT(automatic.substeps(), 1);  // SPIDER4's smoothed Coulomb friction is stiff
  o.machine.integrator_substeps = 1;
  EXPECT_EQ(PlantSimulator(make_plant_config(o)).substeps(), 1);
  o.machine.integrator_substeps = 7;
  PlantOptions parsed;
  ASSERT_EQ(parse(plant_arguments(o), parsed), "");
  EXPECT_EQ(PlantSimulator(make_plant_config(parsed)).substeps(), 7);
}

}  // namespace
}  // namespace hil::plant
