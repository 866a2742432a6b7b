// End to end: `hil run` starts plant, planner, controller(s) and supervisor as separate
// processes on real DDS (loopback), and the run's summary holds what a user would check.

#include "hil/supervisor/subprocess.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <thread>

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const fs::path kScenarios = fs::path(HIL_TEST_SOURCE_DIR) / "scenarios";

struct RunResult {
  int status = -1;
  json summary;
  std::string output;
  fs::path out;
};

// Largest |desired − actual| of one pose coordinate over a time window, from signals.csv.
double peak_error(const fs::path& out, int coordinate, double from, double to) {
  std::ifstream in(out / "signals.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
    b = line.find(',', a);
    if (b == std::string::npos) b = line.size();
    header.push_back(line.substr(a, b - a));
  }
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  // (built with append: GCC 12 warns falsely (-Wrestrict) on "x" + to_string(i) + "_des")
  const std::string stem = std::string("x").append(std::to_string(coordinate));
  const std::size_t cd = col(std::string(stem).append("_des")), ca = col(std::string(stem).append("_act"));
  double peak = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
      b = line.find(',', a);
      if (b == std::string::npos) b = line.size();
      f.push_back(line.substr(a, b - a));
    }
    const double t = std::stod(f[0]);
    if (t >= from && t <= to) peak = std::max(peak, std::abs(std::stod(f[cd]) - std::stod(f[ca])));
  }
  return peak;
}

// Each run gets its own DDS domain so that tests running side by side never meet.
RunResult hil_run(const std::string& scenario, int domain, const std::string& tag,
            const std::function<void(supervisor::Subprocess&)>& during = {}) {
  const fs::path out = fs::temp_directory_path() / ("hil-e2e-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(out);
  supervisor::Subprocess launcher({HIL_LAUNCH, "--domain", std::to_string(domain), "run",
                                   (kScenarios / scenario).string(), "--out", out.string(), "--log-level", "warn"});
  if (during) during(launcher);
  RunResult r;
  r.status = launcher.wait(240s).value_or(-1);
  r.output = launcher.transcript();
  r.out = out;
  std::ifstream in(out / "summary.json");
  if (in) in >> r.summary;
  return r;
}

void expect_sane(const RunResult& r, double max_rmse_m) {
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_TRUE(r.summary.value("ok", false)) << r.output;
  EXPECT_EQ(r.summary["samples"], r.summary["expected_samples"]);
  for (const char* k : {"rmse_cartesian_m", "mse_cartesian_m", "rmse_joint", "mse_joint", "max_cartesian_error_m"}) {
    ASSERT_TRUE(r.summary.contains(k)) << k;
    const double v = r.summary[k].get<double>();
    EXPECT_TRUE(std::isfinite(v)) << k;
    EXPECT_GE(v, 0.0) << k;
  }
  EXPECT_GT(r.summary["rmse_cartesian_m"].get<double>(), 0.0);
  EXPECT_LT(r.summary["rmse_cartesian_m"].get<double>(), max_rmse_m);
  EXPECT_EQ(r.summary["safe_stops"], 0);
  EXPECT_EQ(r.summary["rejected_commands"], 0);
  EXPECT_GT(r.summary["latency_us"]["samples"].get<double>(), 0.0);
}

TEST(HilRun, Spider4ShortLockstepRun) {
  const RunResult r = hil_run("spider4-short.yaml", 50, "spider4");
  EXPECT_EQ(r.status, 0) << r.output;
  expect_sane(r, 1e-3);
  EXPECT_GT(r.summary["milling_segments"].get<int>(), 0);
}

TEST(HilRun, ArrowShortLockstepRun) {
  const RunResult r = hil_run("arrow-short.yaml", 51, "arrow");
  EXPECT_EQ(r.status, 0) << r.output;
  expect_sane(r, 1e-3);
  EXPECT_TRUE(r.summary.contains("rmse_rotational_deg"));
}

// Lockstep numbers do not depend on which vendor each process runs.
TEST(HilRun, MixedVendorsGiveTheSameNumbers) {
  const RunResult same = hil_run("spider4-short.yaml", 52, "same");
  const RunResult mixed = hil_run("spider4-short-mixed.yaml", 53, "mixed");
  ASSERT_EQ(same.status, 0) << same.output;
  ASSERT_EQ(mixed.status, 0) << mixed.output;
  for (const char* k : {"rmse_cartesian_m", "mse_cartesian_m", "rmse_joint", "mse_joint", "max_cartesian_error_m"}) {
    EXPECT_EQ(same.summary[k].get<double>(), mixed.summary[k].get<double>()) << k;
  }
  EXPECT_EQ(same.summary["samples"], mixed.summary["samples"]);
}

TEST(HilRun, ScheduledSwapHandsOverWithABoundedTransient) {
  const RunResult r = hil_run("spider4-swap.yaml", 54, "swap");
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(r.summary["swaps"].size(), 1U) << r.output;
  const json& sw = r.summary["swaps"][0];
  EXPECT_EQ(sw["from"], "ctl-pid");
  EXPECT_EQ(sw["to"], "ctl-rise");
  // The hot standby was tracking, and takes over from a weaker law: the error over 0.5 s after
  // the plant first applied the new owner does not exceed the error over the 0.5 s before
  // (plus 10 µm).
  EXPECT_LT(sw["peak_cartesian_error_m"].get<double>(), sw["peak_cartesian_error_before_m"].get<double>() + 1e-5)
      << sw.dump();
  EXPECT_GT(sw["peak_cartesian_error_before_m"].get<double>(), 0.0);
  bool owner_changed = false;
  for (const auto& e : r.summary["events"]) {
    if (e["event"].get<std::string>().find("owner ctl-pid -> ctl-rise") != std::string::npos) owner_changed = true;
  }
  EXPECT_TRUE(owner_changed) << r.summary["events"].dump(1);
}

TEST(HilRun, InjectedWrenchRaisesTheTrackingError) {
  const RunResult calm = hil_run("spider4-short.yaml", 55, "calm");
  const RunResult pushed = hil_run("spider4-wrench.yaml", 56, "pushed");
  ASSERT_EQ(calm.status, 0) << calm.output;
  ASSERT_EQ(pushed.status, 0) << pushed.output;
  // An 800 N push along z from 0.4 s to 0.7 s (spider4-wrench.yaml): the z error in that window
  // grows several times over the calm run's, and so does the run's largest error.
  const double calm_z = peak_error(calm.out, 2, 0.4, 0.7);
  const double pushed_z = peak_error(pushed.out, 2, 0.4, 0.7);
  std::printf("peak z error 0.4-0.7 s: calm %.2f um, pushed %.2f um\n", calm_z * 1e6, pushed_z * 1e6);
  EXPECT_GT(pushed_z, 5.0 * calm_z);
  EXPECT_GT(pushed.summary["max_cartesian_error_m"].get<double>(), calm.summary["max_cartesian_error_m"].get<double>());
}

TEST(HilRun, KilledControllerMakesThePlantBrakeToASafeStop) {
  const int domain = 57;
  const RunResult r = hil_run("spider4-long.yaml", domain, "kill", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    // The controller of this run is the one started with this domain.
    // "[h]il" keeps the pattern from matching the shell that runs pkill.
    const std::string cmd = "pkill -KILL -f '[h]il-controller.*--domain " + std::to_string(domain) + " '";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  });
  EXPECT_NE(r.status, 0) << r.output;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_FALSE(r.summary["ok"].get<bool>());
  EXPECT_GE(r.summary["safe_stops"].get<int>(), 1) << r.output;
}

// `hil swap` and `hil inject` act on a running run from another terminal, through DDS.
TEST(HilRun, SwapAndInjectFromAnotherTerminal) {
  const int domain = 58;
  const RunResult r = hil_run("spider4-tools.yaml", domain, "tools", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    supervisor::Subprocess swap({HIL_LAUNCH, "--domain", std::to_string(domain), "swap", "--to", "rise_ff_ag"});
    EXPECT_EQ(swap.wait(30s).value_or(-1), 0) << swap.transcript();
    supervisor::Subprocess inject({HIL_LAUNCH, "--domain", std::to_string(domain), "inject", "--force", "0", "0",
                                   "300", "--duration", "0.2", "--dds", "cyclonedds"});
    EXPECT_EQ(inject.wait(30s).value_or(-1), 0) << inject.transcript();
  });
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  ASSERT_EQ(r.summary["swaps"].size(), 1U) << r.summary.dump(1);
  EXPECT_TRUE(r.summary["swaps"][0]["requested"].get<bool>());
  EXPECT_EQ(r.summary["swaps"][0]["to"], "ctl-rise");
  EXPECT_EQ(r.summary["injected_wrenches"], 1);
  bool owner_changed = false;
  for (const auto& e : r.summary["events"]) {
    if (e["event"].get<std::string>().find("owner ctl-pid -> ctl-rise") != std::string::npos) owner_changed = true;
  }
  EXPECT_TRUE(owner_changed) << r.summary["events"].dump(1);
}

TEST(HilRun, ScenarioErrorNamesTheKey) {
  const fs::path bad = fs::temp_directory_path() / "hil-bad-scenario.yaml";
  std::ofstream(bad) << "robot: spider4\nprogram: " << (kScenarios.parent_path() / "programs/spider4-short.gcode").string()
                     << "\ncontrollers: [{law: rise, strenght: 3}]\n";
  supervisor::Subprocess launcher({HIL_LAUNCH, "run", bad.string()});
  const int status = launcher.wait(30s).value_or(-1);
  EXPECT_EQ(status, 2);
  // The message goes to stderr, which the launcher inherits; check it through a second run
  // with stderr captured into the transcript.
  supervisor::Subprocess sh({"/bin/sh", "-c", std::string(HIL_LAUNCH) + " run " + bad.string() + " 2>&1"});
  sh.wait(30s);
  EXPECT_NE(sh.transcript().find("controllers[0].strenght"), std::string::npos) << sh.transcript();
}

}  // namespace
}  // namespace hil::test
