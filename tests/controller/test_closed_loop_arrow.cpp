// ARROW closed loop in one process: plant simulator + each law with its shipped gains.
#include "closed_loop.hpp"
#include "hil/controller/law.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>

namespace hil::controller {
namespace {

struct ArrowLoop : ::testing::Test {
  static void SetUpTestSuite() {
    nominal = robots::make_robot("arrow");
    plant::PlantConfig config = plant::default_plant_config(nominal->info());
    config.robot = "arrow";
    config.mismatch.mass_scale = 1.05;  // the machine is 5 % heavier than the model
    config.mismatch.inertia_scale = 1.05;
    sim = std::make_unique<plant::PlantSimulator>(config);
    motion.home = nominal->info().home;
    motion.amplitude = PoseVector::Zero(5);
    // 20 mm of platform travel per axis at ~40-80 mm/s, 0.1 rad of θz and θx.
    motion.amplitude << 0.01, 0.01, 0.01, 0.05, 0.05;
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
std::unique_ptr<robots::Robot> ArrowLoop::nominal;
std::unique_ptr<plant::PlantSimulator> ArrowLoop::sim;
testing::ReferenceMotion ArrowLoop::motion;
std::map<std::string, testing::LoopResult> ArrowLoop::results;

TEST_F(ArrowLoop, EveryLawConvergesOnTheReferenceMotion) {
  for (const std::string& name : law_names("arrow")) {
    const auto law = make_law("arrow", name, "", *nominal);
    const testing::LoopResult r = testing::run_closed_loop(*sim, *law, *nominal, motion, 2.0, 0, 6);
    results[name] = r;
    std::printf("arrow %-6s RMSE_TJ %.4e m  final |e| %.3e m  peak |Γ|/limit %.3f  saturated samples %ld%s\n",
                name.c_str(), r.rmse_joint, r.final_error, r.max_force_ratio, r.saturated_samples,
                r.safe_stop ? "  SAFE STOP" : "");
    EXPECT_FALSE(r.safe_stop) << name;
    EXPECT_LT(r.rmse_joint, 1e-3) << name;
    EXPECT_LT(r.final_error, 1e-3) << name;
  }
  // The papers' ordering of tracking errors, on the simulated machine (same process: ctest runs
  // every test in its own).
  {
  const double pid = results.at("pid").rmse_joint, pidff = results.at("pidff").rmse_joint;
  std::printf("PIDFF < PID: %s (%.3e, %.3e m)\n", pidff < pid ? "holds" : "does not hold", pidff, pid);
  EXPECT_LT(pidff, pid);
  }
}

}  // namespace
}  // namespace hil::controller
