// Scenario files: the shipped ones load; every kind of mistake is named by file, line and key.

#include "hil/supervisor/scenario.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace hil::supervisor {
namespace {

namespace fs = std::filesystem;

std::string write_scenario(const std::string& name, const std::string& text) {
  // One folder per process: ctest runs the tests of this file side by side, each in its own.
  const fs::path dir = fs::temp_directory_path() / ("hil-scenario-tests-" + std::to_string(::getpid()));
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

// Every scenario the project ships or its tests and deployment scripts run, so that a new check
// in the reader cannot refuse one of them unnoticed.
TEST(Scenario, AllShippedScenariosLoad) {
  const fs::path root = project_root();
  struct Folder {
    fs::path dir;
    int at_least;  // how many it holds today: a glob that finds none must not pass
  };
  const Folder folders[] = {{root / "supervisor" / "scenarios", 14},  // default.yaml and papers/
                            {root / "tests" / "supervisor" / "scenarios", 7},
                            {root / "tests" / "deploy", 3}};
  for (const auto& [dir, at_least] : folders) {
    int n = 0;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      // Sets files (papers/sets.yaml, tools-sets.yaml) list sets of scenarios; they are not one.
      const std::string name = entry.path().filename().string();
      if (entry.path().extension() != ".yaml" || name.ends_with("sets.yaml")) continue;
      EXPECT_NO_THROW(load_scenario(entry.path().string())) << entry.path();
      ++n;
    }
    EXPECT_GE(n, at_least) << dir;
  }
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

  // The range is the plant option's (hil/plant/machine.hpp): 0 is the timing's default.
  e = error_of(std::string(kGood) + "plant: {watchdog_periods: -1}\n");
  EXPECT_NE(e.find("field 'plant.watchdog_periods': expected an integer from 0 to 1000000, got -1"), std::string::npos)
      << e;
  EXPECT_EQ(load_scenario(write_scenario("wd.yaml", std::string(kGood) + "plant: {watchdog_periods: 40}\n"))
                .machine.watchdog_periods,
            40);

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

// The refusals that used to let a run start and end with a controller's exit status. Each message
// must name the file, the line of the offending value and the key path; `where` is "line: field 'key'".
void expect_refused(const std::string& text, const std::string& where, const std::string& also = "") {
  const std::string e = error_of(text);
  EXPECT_NE(e.find("bad.yaml:" + where), std::string::npos) << "wanted bad.yaml:" << where << "\n got: " << e;
  if (!also.empty()) {
    EXPECT_NE(e.find(also), std::string::npos) << "wanted " << also << "\n got: " << e;
  }
}

const char* kHead = "robot: spider4\nprogram: planner/programs/spider4-milling.gcode\ncontrollers:\n";

TEST(Scenario, RefusesALawTheRobotDoesNotHave) {
  // ARROW has pid and pidff only; SPIDER4's laws are spelt pid_ff, not pidff.
  expect_refused("robot: arrow\nprogram: planner/programs/arrow-pyramid.gcode\ncontrollers:\n"
                 "  - {name: a, law: pidff, strength: 20}\n  - {name: b, law: rise, strength: 10}\n",
                 "5: field 'controllers[1].law'", "one of the laws of arrow: pid, pidff (got 'rise')");
  expect_refused(std::string(kHead) + "  - name: a\n    law: pidff\n", "5: field 'controllers[0].law'",
                 "pid, pid_ff, rise, rise_ff, rise_ff_ag");
  expect_refused(std::string(kHead) + "  - {law: rice}\n", "4: field 'controllers[0].law'", "(got 'rice')");
  // Every law each robot has is accepted.
  for (const char* law : {"pid", "pid_ff", "rise", "rise_ff", "rise_ff_ag"}) {
    EXPECT_NO_THROW(load_scenario(write_scenario("law.yaml", std::string(kHead) + "  - {law: " + law + "}\n"))) << law;
  }
  for (const char* law : {"pid", "pidff"}) {
    EXPECT_NO_THROW(load_scenario(write_scenario(
        "law.yaml", std::string("robot: arrow\nprogram: planner/programs/arrow-pyramid.gcode\ncontrollers:\n") +
                        "  - {law: " + law + "}\n")))
        << law;
  }
}

TEST(Scenario, RefusesBadControllerNames) {
  // Same name twice, given or defaulted (ctl-<law>).
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 20}\n  - {name: a, law: pid, strength: 10}\n",
                 "5: field 'controllers[1].name'", "'a' is controllers[0]'s");
  expect_refused(std::string(kHead) + "  - {law: rise, strength: 20}\n  - {law: rise, strength: 10}\n",
                 "5: field 'controllers[1].name'", "'ctl-rise' is controllers[0]'s");
  // Longer than the wire's string<32>; 32 is accepted.
  expect_refused(std::string(kHead) + "  - {name: " + std::string(33, 'x') + ", law: rise}\n",
                 "4: field 'controllers[0].name'", "at most 32 characters");
  EXPECT_NO_THROW(load_scenario(
      write_scenario("name32.yaml", std::string(kHead) + "  - {name: " + std::string(32, 'x') + ", law: rise}\n")));
  expect_refused(std::string(kHead) + "  - law: rise\n    name: \"\"\n", "5: field 'controllers[0].name'", "non-empty");
}

TEST(Scenario, RefusesBadStrengths) {
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 0}\n", "4: field 'controllers[0].strength'",
                 "an integer >= 1");
  expect_refused(std::string(kHead) + "  - law: rise\n    strength: -5\n", "5: field 'controllers[0].strength'",
                 "an integer >= 1");
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 2.5}\n", "4: field 'controllers[0].strength'",
                 "an integer >= 1");
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: strong}\n", "4: field 'controllers[0].strength'",
                 "an integer >= 1");
  // Equal strengths: which one owns the command topic would be the middleware's choice.
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 20}\n  - {name: b, law: pid, strength: 20}\n",
                 "5: field 'controllers[1].strength'", "20 is controllers[0]'s");
  // Both left at the default strength (10) is the same mistake.
  expect_refused(std::string(kHead) + "  - {name: a, law: rise}\n  - {name: b, law: pid}\n",
                 "5: field 'controllers[1].strength'", "10, the default, is controllers[0]'s");
}

TEST(Scenario, RefusesASwapToNoController) {
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 20}\n  - {name: b, law: pid, strength: 10}\n"
                 "swaps:\n  - {at_s: 1.0, to: b}\n  - at_s: 2.0\n    to: c\n",
                 "9: field 'swaps[1].to'", "(a, b; got 'c')");
  // A swap names a controller, not a law.
  expect_refused(std::string(kHead) + "  - {name: a, law: rise, strength: 20}\n  - {name: b, law: pid, strength: 10}\n"
                 "swaps: [{at_s: 1.0, to: pid}]\n",
                 "6: field 'swaps[0].to'", "got 'pid'");
}

}  // namespace
}  // namespace hil::supervisor

namespace hil::supervisor {
namespace {

TEST(Scenario, VerdictThresholdsHaveStatedDefaultsAndAreChecked) {
  const Scenario d = load_scenario(write_scenario("verdict-default.yaml", std::string(kGood)));
  EXPECT_EQ(d.verdict.max_late_share, 0.01);
  EXPECT_FALSE(d.verdict.allow_unrequested_owner_changes);
  EXPECT_EQ(d.verdict.max_lost_samples, 0U);
  EXPECT_EQ(d.verdict.max_plant_stall_ms, 25.0);
  const Scenario s = load_scenario(write_scenario(
      "verdict.yaml", std::string(kGood) +
                          "verdict: {max_late_share: 0.25, allow_unrequested_owner_changes: true, max_lost_samples: 3,"
                          " max_plant_stall_ms: 100}\n"));
  EXPECT_EQ(s.verdict.max_late_share, 0.25);
  EXPECT_TRUE(s.verdict.allow_unrequested_owner_changes);
  EXPECT_EQ(s.verdict.max_lost_samples, 3U);
  EXPECT_EQ(s.verdict.max_plant_stall_ms, 100.0);
  const std::string stall = error_of(std::string(kGood) + "verdict: {max_plant_stall_ms: 0}\n");
  EXPECT_NE(stall.find("bad.yaml:9: field 'verdict.max_plant_stall_ms': expected a time in ms above 0"),
            std::string::npos)
      << stall;
  const std::string share = error_of(std::string(kGood) + "verdict: {max_late_share: 1.5}\n");
  EXPECT_NE(share.find("bad.yaml:9: field 'verdict.max_late_share': expected a share of the steps from 0 to 1"),
            std::string::npos)
      << share;
  const std::string key = error_of(std::string(kGood) + "verdict: {max_late: 0.1}\n");
  EXPECT_NE(key.find("verdict.max_late"), std::string::npos) << key;
}

TEST(Scenario, RealTimeSchedulingHasStatedDefaultsAndIsChecked) {
  const Scenario d = load_scenario(write_scenario("sched-default.yaml", std::string(kGood)));
  EXPECT_EQ(d.realtime_scheduling.policy, "fifo");
  EXPECT_EQ(d.realtime_scheduling.priority, 20);
  EXPECT_TRUE(d.realtime_scheduling.lock_memory);
  EXPECT_TRUE(d.realtime_scheduling.cpus.empty());
  const Scenario s = load_scenario(write_scenario(
      "sched.yaml", std::string(kGood) + "realtime_scheduling: {policy: fifo, priority: 40, lock_memory: false, cpus: [1]}\n"));
  EXPECT_EQ(s.realtime_scheduling.priority, 40);
  EXPECT_FALSE(s.realtime_scheduling.lock_memory);
  EXPECT_EQ(s.realtime_scheduling.cpus, std::vector<int>{1});
  const std::string prio = error_of(std::string(kGood) + "realtime_scheduling: {priority: 99}\n");
  EXPECT_NE(prio.find("bad.yaml:9: field 'realtime_scheduling.priority': expected a SCHED_FIFO priority, an integer from 1 to 98"),
            std::string::npos)
      << prio;
  const std::string policy = error_of(std::string(kGood) + "realtime_scheduling: {policy: rr}\n");
  EXPECT_NE(policy.find("'realtime_scheduling.policy'"), std::string::npos) << policy;
  const std::string cpus = error_of(std::string(kGood) + "realtime_scheduling: {cpus: [-1]}\n");
  EXPECT_NE(cpus.find("'realtime_scheduling.cpus[0]': expected a CPU number, an integer from 0 to 4095"), std::string::npos) << cpus;
}

TEST(Scenario, LockstepPlacementIsTheKernelsByDefaultAndIsChecked) {
  EXPECT_EQ(load_scenario(write_scenario("placement-default.yaml", std::string(kGood))).lockstep_placement, "kernel");
  const Scenario k = load_scenario(write_scenario("placement.yaml", std::string(kGood) + "lockstep_placement: paired\n"));
  EXPECT_EQ(k.lockstep_placement, "paired");
  const std::string bad = error_of(std::string(kGood) + "lockstep_placement: one_cpu\n");
  EXPECT_NE(bad.find("bad.yaml:9: field 'lockstep_placement'"), std::string::npos) << bad;
  EXPECT_NE(bad.find("paired"), std::string::npos) << bad;
}

// The scenario's `plant:` keys are the machine table's (hil/plant/machine.hpp), refused in its words,
// the same words hil-plant's options use (MachineOptions.* in tests/plant).
TEST(Scenario, PlantKeysAreTheMachineTablesWithItsRanges) {
  for (const plant::MachineParameter& p : plant::kMachineParameters) {
    SCOPED_TRACE(std::string(p.key));
    const std::string key(p.key);
    if (p.on != nullptr) {
      const Scenario off = load_scenario(write_scenario("m.yaml", std::string(kGood) + "plant: {" + key + ": false}\n"));
      EXPECT_FALSE(off.machine.*p.on);
      EXPECT_NE(error_of(std::string(kGood) + "plant: {" + key + ": maybe}\n")
                    .find("field 'plant." + key + "': expected true or false, got 'maybe'"),
                std::string::npos);
      continue;
    }
    const std::string e = error_of(std::string(kGood) + "plant: {" + key + ": -1}\n");
    EXPECT_NE(e.find("bad.yaml:9: field 'plant." + key + "': " + plant::out_of_range(p, -1.0)), std::string::npos) << e;
    const Scenario s = load_scenario(write_scenario("m.yaml", std::string(kGood) + "plant: {" + key + ": 3}\n"));
    if (p.real != nullptr) {
      EXPECT_EQ(s.machine.*p.real, 3.0);
    }
    if (p.count != nullptr) {
      EXPECT_EQ(s.machine.*p.count, 3);
    }
  }
}

}  // namespace
}  // namespace hil::supervisor
