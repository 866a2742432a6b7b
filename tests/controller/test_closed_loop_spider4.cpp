// SPIDER4 closed loop in one process: plant simulator + each law with its shipped gains.
#include "closed_loop.hpp"
#include "hil/controller/law.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

namespace hil::controller {
namespace {

struct Spider4Loop : ::testing::Test {
  static void SetUpTestSuite() {
    nominal = robots::make_robot("spider4");
    plant::PlantConfig config = plant::default_plant_config(nominal->info());
    config.robot = "spider4";
    config.mismatch.mass_scale = 1.05;  // the machine is 5 % heavier than the model
    config.mismatch.inertia_scale = 1.05;
    sim = std::make_unique<plant::PlantSimulator>(config);
    motion.home = nominal->info().home;
    motion.amplitude = PoseVector::Zero(5);
    // ±20 mm plate motion at about 40 mm/s peak (the paper's 2400 mm/min) and a wrist motion.
    motion.amplitude << 0.01, 0.01, 0.01, 0.05, 0.03;
    motion.omega = 2.0;
  }
  static void TearDownTestSuite() {
    sim.reset();
    nominal.reset();
  }
  static std::unique_ptr<robots::Robot> nominal;
  static std::unique_ptr<plant::PlantSimulator> sim;
  static testing::ReferenceMotion motion;
  static std::map<std::string, testing::LoopResult> results;
};
std::unique_ptr<robots::Robot> Spider4Loop::nominal;
std::unique_ptr<plant::PlantSimulator> Spider4Loop::sim;
testing::ReferenceMotion Spider4Loop::motion;
std::map<std::string, testing::LoopResult> Spider4Loop::results;

// What each law gives on this motion, measured on 2026-12-16 (Release, x86-64; the same to the last
// printed digit on two runs: in-process and deterministic). A law is held to twice its figure; a
// figure below half of it is a failure too, since a loop that measured no error (or the reference
// against itself) would otherwise pass. A change beyond either bound is to be explained, then
// re-measured here.
struct Measured {
  double rmse_joint;   // rad
  double final_error;  // rad
};
const std::map<std::string, Measured> kMeasured{
    {"pid", {3.1974e-03, 1.116e-03}},        {"pid_ff", {6.8718e-04, 4.801e-04}},
    {"rise", {9.6795e-05, 3.091e-05}},       {"rise_ff", {2.8642e-05, 2.708e-05}},
    {"rise_ff_ag", {2.5068e-05, 2.610e-05}},
};
constexpr double kMargin = 2.0;

TEST_F(Spider4Loop, EveryLawConvergesOnTheReferenceMotion) {
  ASSERT_EQ(kMeasured.size(), law_names("spider4").size()) << "a law without a measured figure";
  for (const std::string& name : law_names("spider4")) {
    const auto law = make_law("spider4", name, "", *nominal);
    const testing::LoopResult r = testing::run_closed_loop(*sim, *law, *nominal, motion, 3.0, 0, 4);
    results[name] = r;
    std::printf("spider4 %-11s RMSE_J %.4e rad  final |e| %.3e rad  peak |Γ|/limit %.3f  saturated samples %ld%s\n",
                name.c_str(), r.rmse_joint, r.final_error, r.max_force_ratio, r.saturated_samples,
                r.safe_stop ? "  SAFE STOP" : "");
    EXPECT_FALSE(r.safe_stop) << name;
    const Measured& m = kMeasured.at(name);
    EXPECT_LT(r.rmse_joint, kMargin * m.rmse_joint) << name;
    EXPECT_GT(r.rmse_joint, m.rmse_joint / kMargin) << name;
    EXPECT_LT(r.final_error, kMargin * m.final_error) << name;
    EXPECT_GT(r.final_error, m.final_error / kMargin) << name;
  }
  // The papers' ordering of tracking errors, on the simulated machine (same process: ctest runs
  // every test in its own).
  {
  const auto rmse = [](const std::string& n) { return results.at(n).rmse_joint; };
  std::printf("RISE FF AG < RISE FF < RISE: %s (%.3e, %.3e, %.3e)\n",
              rmse("rise_ff_ag") < rmse("rise_ff") && rmse("rise_ff") < rmse("rise") ? "holds" : "does not hold",
              rmse("rise_ff_ag"), rmse("rise_ff"), rmse("rise"));
  std::printf("RISE FF AG < PID FF < PID: %s (%.3e, %.3e, %.3e)\n",
              rmse("rise_ff_ag") < rmse("pid_ff") && rmse("pid_ff") < rmse("pid") ? "holds" : "does not hold",
              rmse("rise_ff_ag"), rmse("pid_ff"), rmse("pid"));
  EXPECT_LT(rmse("rise_ff_ag"), rmse("rise_ff"));
  EXPECT_LT(rmse("rise_ff"), rmse("rise"));
  EXPECT_LT(rmse("rise_ff_ag"), rmse("pid_ff"));
  EXPECT_LT(rmse("pid_ff"), rmse("pid"));
  }
}

}  // namespace
}  // namespace hil::controller
