// ARROW closed loop in one process: plant simulator + each law with its shipped gains.
#include "closed_loop.hpp"
#include "hil/controller/law.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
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

// A motion faster than the actuators can follow, so the commands saturate, under PIDFF with three
// readings of eq. 45's K_AWP: none (K_AWP = 0, the integral winds up), Table 2's 0.00166 read per
// sample (a tracking time T_s / K_AWP = 0.12 s), and the shipped one, K_AWP inside K_I T_s tuned
// to 2.45e-6 (a per-sample correction of 0.01, 20 ms). The measurement that keeps the tuned value
// (controller/gains/arrow/): on the pyramid nothing saturates and Table 3 is the same under all
// three; here the published gain lets the error grow twenty times more than the tuned one.
std::string gains_variant(const std::string& reading, const std::string& k_awp) {
  std::ifstream in(default_gains_file("arrow", "pidff"));
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string key = "    k_awp: ";  // the parallel module's, the first group
  const auto at = s.find(key) + key.size();
  s.replace(at, s.find(' ', at) - at, k_awp);
  if (const auto r = s.find("\nk_awp_reading:"); r != std::string::npos) s.erase(r + 1, s.find('\n', r + 1) - r);
  s.insert(s.find("law: pidff\n") + 11, std::string("k_awp_reading: ").append(reading).append("\n"));
  const std::string file = std::string(::testing::TempDir()).append("arrow-pidff-").append(reading).append("-").append(k_awp).append(".yaml");
  std::ofstream(file) << s;
  return file;
}

TEST_F(ArrowLoop, WhereTheCommandsSaturateTheTunedAntiWindupRecoversBestOfThree) {
  testing::ReferenceMotion fast = motion;
  fast.amplitude *= 3.0;  // 30 mm and 0.15 rad, at 30 rad/s and up: beyond the 2500 N motors
  fast.omega = 30.0;
  std::map<std::string, testing::LoopResult> r;
  for (const auto& [reading, k] : {std::pair<std::string, std::string>{"per_sample", "0"}, {"per_sample", "0.00166"},
                                  {"through_integral_gain", "2.45e-6"}}) {
    const auto law = make_law("arrow", "pidff", gains_variant(reading, k), *nominal);
    r[k] = testing::run_closed_loop(*sim, *law, *nominal, fast, 3.0, 0, 6);
    std::printf("K_AWP %-8s (%s): RMSE_TJ %.4e m, final |e| %.3e m, saturated samples %ld%s\n", k.c_str(),
                reading.c_str(), r[k].rmse_joint, r[k].final_error, r[k].saturated_samples,
                r[k].safe_stop ? ", SAFE STOP" : "");
  }
  EXPECT_GT(r["2.45e-6"].saturated_samples, 1000);  // the motion does saturate
  EXPECT_TRUE(r["0"].safe_stop);                    // wound up: the plant's limits stop it
  EXPECT_FALSE(r["0.00166"].safe_stop);
  EXPECT_FALSE(r["2.45e-6"].safe_stop);
  EXPECT_LT(r["2.45e-6"].rmse_joint, 0.2 * r["0.00166"].rmse_joint);
}

}  // namespace
}  // namespace hil::controller
