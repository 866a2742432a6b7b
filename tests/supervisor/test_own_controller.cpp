// Bring your own controller: the bench installed into a temporary prefix, the example of
// controller/examples/own-controller built out of tree against it (find_package(hil)), started in
// a running lockstep run on that run's domain and run id, swapped to, swapped back and retired.
// What summary.json and signals.csv say about it is what a user would check.

#include "hil/supervisor/subprocess.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

struct Outcome {
  int status = -1;
  std::string output;
};

// A command line through the shell, stdout and stderr together.
Outcome shell(const std::vector<std::string>& argv, std::chrono::seconds timeout) {
  std::string line;
  for (const auto& a : argv) line.append("'").append(a).append("' ");
  supervisor::Subprocess p({"/bin/sh", "-c", line + "2>&1"});
  Outcome o;
  o.status = p.wait(timeout).value_or(-1);
  o.output = line + "\n" + p.transcript();
  return o;
}

// Runs a tool until the supervisor confirms it (a controller that just joined is refused a swap
// until it tracks as a standby); the last transcript.
Outcome until_done(const std::vector<std::string>& argv, std::chrono::seconds within) {
  const auto end = std::chrono::steady_clock::now() + within;
  Outcome last;
  while (std::chrono::steady_clock::now() < end) {
    last = shell(argv, 30s);
    if (last.status == 0) return last;
    std::this_thread::sleep_for(300ms);
  }
  return last;
}

// signals.csv as (time, owner, Cartesian tracking error = norm of the position error in m).
struct Row {
  double t = 0;
  std::string owner;
  double error = 0;
};
std::vector<Row> read_record(const fs::path& out) {
  std::ifstream in(out / "signals.csv");
  std::string line;
  std::getline(in, line);
  const auto split = [](const std::string& s) {
    std::vector<std::string> f;
    for (std::size_t a = 0, b; a <= s.size(); a = b + 1) {
      b = s.find(',', a);
      if (b == std::string::npos) b = s.size();
      f.push_back(s.substr(a, b - a));
    }
    return f;
  };
  const auto header = split(line);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t owner_col = col("owner");
  std::size_t des[3], act[3];
  for (int i = 0; i < 3; ++i) {
    const std::string axis = std::string("x").append(std::to_string(i));
    des[i] = col(axis + "_des");
    act[i] = col(axis + "_act");
  }
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    const auto f = split(line);
    if (f.size() != header.size()) continue;
    double e2 = 0;
    for (int i = 0; i < 3; ++i) e2 += std::pow(std::stod(f[des[i]]) - std::stod(f[act[i]]), 2);
    rows.push_back({std::stod(f[0]), f[owner_col], std::sqrt(e2)});
  }
  return rows;
}

// Largest and RMS error over [from, to).
struct Window {
  double max = 0, rms = 0;
  std::size_t rows = 0;
};
Window window(const std::vector<Row>& rows, double from, double to) {
  Window w;
  double sum = 0;
  for (const Row& r : rows) {
    if (r.t < from || r.t >= to) continue;
    w.max = std::max(w.max, r.error);
    sum += r.error * r.error;
    ++w.rows;
  }
  if (w.rows > 0) w.rms = std::sqrt(sum / static_cast<double>(w.rows));
  return w;
}

// The stretches of rows `owner` owns: how many, and the first and last time.
struct Stretches {
  std::size_t count = 0;
  double first_t = -1, last_t = -1;
};
Stretches stretches_of(const std::vector<Row>& rows, const std::string& owner) {
  Stretches s;
  bool in = false;
  for (const Row& r : rows) {
    if (r.owner != owner) {
      in = false;
      continue;
    }
    if (!in) ++s.count;
    in = true;
    if (s.first_t < 0) s.first_t = r.t;
    s.last_t = r.t;
  }
  return s;
}

// The README's run, shortened, with PID FF owning (on Fast DDS): SPIDER4 milling the case-study-2
// part at 2400 mm/min with milling forces, the true machine 5 % heavier, calibrated (1.5 µm
// geometry offsets), with encoder noise; 16 s simulated, most of it cutting. (On the uncalibrated
// machine, 0.2 mm, which of the example and PID FF tracks better depends on the offsets drawn:
// the example README's "Measured".) (RISE FF AG's command swings by
// thousands of N·m from step to step here, README "The papers' machines, and where the simulated one differs"; a
// hand-over from it is measured in the example's README, not held to a bound.)
void write_scenario(const fs::path& file) {
  std::ofstream(file) << "name: own-controller\n"
                      << "robot: spider4\n"
                      << "program: " << HIL_SPIDER4_PROGRAM << "\n"
                      << "feed_mm_min: 2400\n"
                      << "timing: lockstep\n"
                      << "seed: 1\n"
                      << "duration_s: 16\n"
                      << "controllers:\n"
                      << "  - {name: ctl-pid-ff, law: pid_ff, strength: 20, dds: fastdds}\n"
                      << "plant: {dds: fastdds, mass_scale: 1.05, inertia_scale: 1.05, geometry_offset_m: 1.5e-6, "
                         "encoder_noise_counts: 0.5}\n"
                      << "disturbances:\n"
                      << "  milling: {enabled: true, material: styrofoam, teeth: 2, tool_diameter_mm: 6, "
                         "max_axial_depth_mm: 20, stock_min_mm: [-110, -70, -25.4], stock_max_mm: [110, 70, 0]}\n";
}

TEST(OwnController, BuiltOutOfTreeAgainstTheInstallJoinsARunTakesOverAndHandsBack) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path work = fs::temp_directory_path() / ("hil-own-controller-" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path prefix = work / "prefix", build = work / "build", out = work / "run";

  // 1. Install the bench (this build) and build the example against the install only.
  const Outcome installed = shell({HIL_CMAKE, "--install", HIL_BUILD_DIR, "--prefix", prefix.string()}, 120s);
  ASSERT_EQ(installed.status, 0) << installed.output;
  ASSERT_TRUE(fs::exists(prefix / "lib" / "cmake" / "hil" / "hilConfig.cmake")) << installed.output;
  const Outcome configured =
      shell({HIL_CMAKE, "-S", HIL_EXAMPLE_DIR, "-B", build.string(), "-G", HIL_CMAKE_GENERATOR,
             "-DCMAKE_MAKE_PROGRAM=" HIL_CMAKE_MAKE_PROGRAM, "-DCMAKE_CXX_COMPILER=" HIL_CXX_COMPILER,
             "-DCMAKE_PREFIX_PATH=" + prefix.string(), "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"},
            120s);
  ASSERT_EQ(configured.status, 0) << configured.output;
  const Outcome built = shell({HIL_CMAKE, "--build", build.string()}, 300s);
  ASSERT_EQ(built.status, 0) << built.output;
  const fs::path binary = build / "own-controller";
  ASSERT_TRUE(fs::exists(binary)) << built.output;
  // Against the installed headers, not the bench's sources.
  std::stringstream commands;
  commands << std::ifstream(build / "compile_commands.json").rdbuf();
  EXPECT_NE(commands.str().find((prefix / "include").string()), std::string::npos) << commands.str();
  EXPECT_EQ(commands.str().find(std::string(HIL_SOURCE_DIR) + "/dds"), std::string::npos) << commands.str();
  EXPECT_EQ(commands.str().find(std::string(HIL_BUILD_DIR) + "/"), std::string::npos) << commands.str();
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // A bad option is refused before anything goes on the wire, naming it.
  const Outcome refused = shell({binary.string(), "--kp", "1", "2", "3", "4", "5", "-6"}, 30s);
  EXPECT_EQ(refused.status, 2) << refused.output;
  EXPECT_NE(refused.output.find("--kp: -6"), std::string::npos) << refused.output;

  // 2. A lockstep run on a free domain of its own, and the same run alone beside it (the yardstick).
  write_scenario(work / "scenario.yaml");
  const fs::path reference_out = work / "alone";
  auto reference = std::make_unique<supervisor::Subprocess>(std::vector<std::string>{
      HIL_LAUNCH, "run", (work / "scenario.yaml").string(), "--out", reference_out.string(), "--log-level", "warn"});
  supervisor::Subprocess launcher(
      {HIL_LAUNCH, "run", (work / "scenario.yaml").string(), "--out", out.string(), "--log-level", "warn"});
  ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
  json run;
  std::ifstream(out / "run.json") >> run;
  ASSERT_TRUE(run.contains("domain") && run.contains("run_id")) << run.dump();

  // 3. The example on that domain with the run id (Cyclone DDS; the plant is on Fast DDS).
  supervisor::Subprocess::Options logged;
  logged.stderr_file = (work / "own-controller.log").string();
  auto own = std::make_unique<supervisor::Subprocess>(
      std::vector<std::string>{binary.string(), "--dds", "cyclonedds", "--domain", std::to_string(run["domain"].get<int>()),
                               "--run-id", run["run_id"].get<std::string>(), "--name", "ctl-own", "--strength", "5",
                               "--timing", "lockstep", "--step-timeout", "2"},
      logged);
  const auto own_log = [&] {
    std::stringstream s;
    s << std::ifstream(work / "own-controller.log").rdbuf();
    return s.str();
  };

  // 4. Swap to it from the step at 6 s (refused until it tracks), back to PID FF by law from the
  // step at 10 s, retire it. Timed swaps make the hand-over steps, and so every figure below, the
  // same on every run: on the wall clock, where the requests land in the part varies with load.
  const Outcome to_own = until_done({HIL_LAUNCH, "swap", "--run", out.string(), "--to", "ctl-own", "--at", "6"}, 60s);
  EXPECT_NE(to_own.output.find("done: swap to ctl-own from the step at t = 6 s"), std::string::npos)
      << to_own.output << own_log();
  // Refused while the first is to come, then taken.
  const Outcome back = until_done({HIL_LAUNCH, "swap", "--run", out.string(), "--to", "pid_ff", "--at", "10"}, 60s);
  EXPECT_NE(back.output.find("done: swap to ctl-pid-ff from the step at t = 10 s"), std::string::npos) << back.output;
  // A time the run is past is refused, naming it.
  const Outcome past = shell({HIL_LAUNCH, "swap", "--run", out.string(), "--to", "pid_ff", "--at", "1"}, 30s);
  EXPECT_NE(past.status, 0) << past.output;
  EXPECT_NE(past.output.find("--at 1 s has passed"), std::string::npos) << past.output;
  // Refused while it owns the plant (not forced), then taken.
  const Outcome retired = until_done({HIL_LAUNCH, "retire", "--run", out.string(), "ctl-own"}, 60s);
  EXPECT_NE(retired.output.find("done: retire ctl-own"), std::string::npos) << retired.output;
  EXPECT_EQ(own->wait(30s).value_or(-1), 0) << own_log();  // it left on RUN_SHUTDOWN, cleanly

  const int status = launcher.wait(300s).value_or(-1);
  json summary;
  std::ifstream(out / "summary.json") >> summary;
  ASSERT_FALSE(summary.is_null()) << launcher.transcript();
  EXPECT_EQ(status, 0) << launcher.transcript();
  EXPECT_TRUE(summary["ok"].get<bool>()) << summary["verdict"].dump(1);
  EXPECT_EQ(summary["samples"], summary["expected_samples"]);
  EXPECT_EQ(summary["safe_stops"], 0);
  EXPECT_EQ(summary["rejected_commands"], 0);
  EXPECT_EQ(summary["unrequested_owner_changes"], 0);

  // It joined, with its law, its vendor and its announcement, and was retired.
  ASSERT_EQ(summary["joined_controllers"].size(), 1U) << summary["joined_controllers"].dump(1);
  const json& joined = summary["joined_controllers"][0];
  EXPECT_EQ(joined["name"], "ctl-own");
  EXPECT_EQ(joined["law"], "pd_ff_bias");
  EXPECT_EQ(joined["vendor"], "cyclonedds");
  EXPECT_NE(joined["announced"].get<std::string>().find("pd_ff_bias"), std::string::npos) << joined.dump();
  EXPECT_TRUE(joined["retired"].get<bool>());
  EXPECT_TRUE(summary["foreign_participants"].empty()) << summary["foreign_participants"].dump(1);

  // Both swaps became effective: to it, and back.
  ASSERT_EQ(summary["swaps"].size(), 2U) << summary["swaps"].dump(1);
  const json& sw_in = summary["swaps"][0];
  const json& sw_out = summary["swaps"][1];
  EXPECT_EQ(sw_in["to"], "ctl-own");
  EXPECT_EQ(sw_out["from"], "ctl-own");
  EXPECT_EQ(sw_out["to"], "ctl-pid-ff");
  ASSERT_FALSE(sw_in["effective_time_s"].is_null()) << sw_in.dump();
  ASSERT_FALSE(sw_out["effective_time_s"].is_null()) << sw_out.dump();
  EXPECT_EQ(sw_in["at_time_s"], 6.0);
  EXPECT_EQ(sw_out["at_time_s"], 10.0);
  // At the step asked for: its record is stamped at the step's end, one period (0.4 ms) on.
  for (const json* sw : {&sw_in, &sw_out}) {
    const double at = (*sw)["at_time_s"].get<double>(), effective = (*sw)["effective_time_s"].get<double>();
    EXPECT_GE(effective, at) << sw->dump();
    EXPECT_LE(effective, at + 0.0004 + 1e-9) << sw->dump();
  }
  const double owned_s = sw_out["effective_time_s"].get<double>() - sw_in["effective_time_s"].get<double>();

  // The same run without anybody else (lockstep: the same numbers on any machine) says what PID FF
  // does at every step: the yardstick for the example and for the hand-overs.
  ASSERT_EQ(reference->wait(300s).value_or(-1), 0) << reference->transcript();
  const std::vector<Row> run_rows = read_record(out), alone = read_record(reference_out);
  ASSERT_EQ(run_rows.size(), alone.size());
  const double t_in = sw_in["effective_time_s"].get<double>(), t_out = sw_out["effective_time_s"].get<double>();
  // While it owned the plant: one stretch of signals.csv, from the step the plant first applied it
  // to the hand-back (the record keeps every third step of SPIDER4's 0.4 ms).
  const Stretches owned = stretches_of(run_rows, "ctl-own");
  EXPECT_EQ(owned.count, 1U);
  EXPECT_NEAR(owned.first_t, t_in, 0.0013);
  EXPECT_NEAR(owned.last_t, t_out, 0.0013);
  const Window owning = window(run_rows, t_in, t_out), pid_there = window(alone, t_in, t_out);
  const Window in_after = window(run_rows, t_in, t_in + 0.5), in_alone = window(alone, t_in, t_in + 0.5);
  const Window out_after = window(run_rows, t_out, t_out + 0.5), out_alone = window(alone, t_out, t_out + 0.5);
  std::printf("own-controller owned %.3f s simulated: Cartesian error max %.1f um, RMS %.1f um; PID FF alone over "
              "the same time: max %.1f um, RMS %.1f um\n"
              "0.5 s after the hand-over in: max %.1f um (PID FF alone %.1f), command jump %.1f N m\n"
              "0.5 s after the hand-back: max %.1f um (PID FF alone %.1f), command jump %.1f N m\n"
              "install + out-of-tree build %.1f s\n",
              owned_s, owning.max * 1e6, owning.rms * 1e6, pid_there.max * 1e6, pid_there.rms * 1e6, in_after.max * 1e6,
              in_alone.max * 1e6, sw_in["peak_command_jump"].get<double>(), out_after.max * 1e6, out_alone.max * 1e6,
              sw_out["peak_command_jump"].get<double>(), build_s);
  // It tracks, over the same stretch of the part, at least about as well as PID FF does there
  // (measured: better; see controller/examples/own-controller/README.md), and within 1 mm.
  EXPECT_LT(owning.max, 1e-3);
  EXPECT_LT(owning.rms, pid_there.rms + 20e-6);
  // Bumpless both ways: the commands do not jump, and the 0.5 s after each hand-over stay close to
  // what PID FF alone has there: within 50 µm after the hand-over in; within 150 µm after the
  // hand-back, where PID FF's slow integral (K_I/K_P = 0.5/s) takes seconds to move from where the
  // example left the plant to where it would have been (measured at 6 and 10 s: 0.2 µm over PID
  // FF alone, and 260 µm under it; a bump of 100 N·m would be about 600 µm, and the standby
  // wind-up of README.md was millimetres). A hand-back elsewhere in the part can cost more (the
  // example's README: 630 µm over PID FF alone at 6.45 s, with no jump), hence the fixed steps.
  EXPECT_LT(in_after.max, in_alone.max + 50e-6);
  EXPECT_LT(out_after.max, out_alone.max + 150e-6);
  EXPECT_LT(sw_in["peak_command_jump"].get<double>(), 200.0) << sw_in.dump();
  EXPECT_LT(sw_out["peak_command_jump"].get<double>(), 200.0) << sw_out.dump();
  // No step around a hand-over or the retirement waited for an answer: the plant logs each step
  // it waited the step timeout for ("no command answering step N (t = T s) within 2 s"). A late
  // step elsewhere is the loaded machine's (seen once, with the load average at 8), and the
  // verdict's business: `ok` holds it to 1 %.
  std::ifstream plant_log(out / "logs" / "plant.log");
  for (std::string line; std::getline(plant_log, line);) {
    const auto at = line.find("(t = ");
    double t = 0;
    if (line.find("no command answering step") == std::string::npos || at == std::string::npos ||
        std::sscanf(line.c_str() + at, "(t = %lf", &t) != 1) {
      continue;
    }
    std::printf("late step: %s\n", line.c_str());
    EXPECT_GT(std::min(std::abs(t - t_in), std::abs(t - t_out)), 0.05) << line;
  }
  const std::string log = own_log();
  EXPECT_NE(log.find("hot standby: the plant applies 'ctl-pid-ff'"), std::string::npos) << log;
  EXPECT_NE(log.find("owner: the plant applies this controller's commands"), std::string::npos) << log;
  if (!HasFailure()) fs::remove_all(work);
}

}  // namespace
}  // namespace hil::test
