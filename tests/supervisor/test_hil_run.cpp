// End to end: `hil run` starts plant, planner, controller(s) and supervisor as separate
// processes on real DDS (loopback), and the run's summary holds what a user would check.

#include "hil/planner/gcode.hpp"
#include "hil/robots/forward_kinematics.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "hil/supervisor/topic_record.hpp"
#include "run_harness.hpp"
#include "run_records.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sched.h>
#include <csignal>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <algorithm>
#include <limits>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <iomanip>
#include <set>
#include <sstream>
#include <thread>

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
const fs::path kScenarios = fs::path(HIL_TEST_SOURCE_DIR) / "scenarios";

struct RunResult {
  int status = -1;
  json summary;
  std::string output;
  fs::path out;
};

// signals.csv as columns of numbers, by header name (the owner column reads as 0).
std::map<std::string, std::vector<double>> record_columns(const fs::path& out) {
  std::ifstream in(out / "signals.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
    b = line.find(',', a);
    if (b == std::string::npos) b = line.size();
    names.push_back(line.substr(a, b - a));
  }
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::size_t i = 0;
    for (std::size_t a = 0, b; a <= line.size(); a = b + 1, ++i) {
      b = line.find(',', a);
      if (b == std::string::npos) b = line.size();
      const std::string cell = line.substr(a, b - a);
      columns[names.at(i)].push_back(cell.empty() || names[i] == "owner" ? 0.0 : std::stod(cell));
    }
  }
  return columns;
}

// Largest |desired − actual| of one pose coordinate over a time window, from signals.csv.
double peak_error(const fs::path& out, int coordinate, double from, double to) {
  const auto r = record_columns(out);
  // (built with append: GCC 12 warns falsely (-Wrestrict) on "x" + to_string(i) + "_des")
  const std::string stem = std::string("x").append(std::to_string(coordinate));
  const auto& t = r.at("t");
  const auto& des = r.at(std::string(stem).append("_des"));
  const auto& act = r.at(std::string(stem).append("_act"));
  double peak = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= from && t[i] <= to) peak = std::max(peak, std::abs(des[i] - act[i]));
  }
  return peak;
}

constexpr int kAnyDomain = -1;  // the launcher gives the run a free domain of its own

struct StartedRun {
  std::unique_ptr<supervisor::Subprocess> launcher;
  fs::path out;
};

// `prefix`: a command the launcher runs under (setpriv, to run it unprivileged); `sets`: the
// run's `--set KEY=VALUE` edits of the scenario.
StartedRun start_run(const std::string& scenario, int domain, const std::string& tag,
                     const std::vector<std::string>& prefix = {}, const std::vector<std::string>& sets = {}) {
  StartedRun s;
  s.out = fs::temp_directory_path() / ("hil-e2e-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(s.out);
  std::vector<std::string> argv = prefix;
  argv.push_back(HIL_LAUNCH);
  if (domain != kAnyDomain) argv.insert(argv.end(), {"--domain", std::to_string(domain)});
  argv.insert(argv.end(), {"run", (kScenarios / scenario).string(), "--out", s.out.string(), "--log-level", "warn"});
  for (const auto& kv : sets) argv.insert(argv.end(), {"--set", kv});
  s.launcher = std::make_unique<supervisor::Subprocess>(argv);
  return s;
}

RunResult finish_run(StartedRun& s) {
  RunResult r;
  r.status = s.launcher->wait(300s).value_or(-1);
  r.output = s.launcher->transcript();
  r.out = s.out;
  r.summary = read_json(s.out / "summary.json");
  return r;
}

// Tests that pin a domain use their own (tests/CMakeLists.txt), so that tests side by side never meet.
RunResult hil_run(const std::string& scenario, int domain, const std::string& tag,
            const std::function<void(supervisor::Subprocess&)>& during = {},
            const std::vector<std::string>& prefix = {}, const std::vector<std::string>& sets = {}) {
  StartedRun s = start_run(scenario, domain, tag, prefix, sets);
  if (during) during(*s.launcher);
  return finish_run(s);
}

std::vector<std::string> deterministic_record(const RunResult& r) { return hil::test::deterministic_record(r.out, r.summary); }

// Rows whose diagnostics columns hold the applied law's internals (diag0 not empty).
std::size_t rows_with_diagnostics(const fs::path& out) {
  std::ifstream in(out / "signals.csv");
  std::string line;
  std::getline(in, line);
  const std::size_t diag0 = static_cast<std::size_t>(std::count(line.begin(), line.begin() + static_cast<long>(line.find("diag0")), ','));
  std::size_t n = 0;
  while (std::getline(in, line)) {
    std::size_t commas = 0, pos = 0;
    while (commas < diag0 && (pos = line.find(',', pos)) != std::string::npos) {
      ++commas;
      ++pos;
    }
    if (pos < line.size() && line[pos] != ',') ++n;
  }
  return n;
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

// The papers' criteria recomputed from signals.csv alone (a scenario with record.every_step:
// every step the supervisor counts, 17 significant digits), written from the papers' equations
// rather than from the supervisor's metrics code. The desired and actual columns are the same
// doubles the supervisor subtracted, summed in the same order, so the agreement is to rounding.
struct Criteria {
  std::size_t rows = 0;
  double rmse_cartesian = 0, mse_cartesian = 0, rmse_joint = 0, mse_joint = 0, max_cartesian = 0;
  double rmse_rotational_deg = 0, rmse_turntable = 0;  // ARROW only
};

Criteria criteria_from_record(const fs::path& out, const std::string& robot) {
  const auto r = record_columns(out);
  const auto error = [&](std::size_t row, const std::string& stem) {
    return r.at(std::string(stem).append("_des"))[row] - r.at(std::string(stem).append("_act"))[row];
  };
  const auto named = [](char axis, int i) { return std::string(1, axis).append(std::to_string(i)); };
  // ARROW (Saied et al.): eq. 55 over x, y, z; eq. 56 over θz, θx (pose 3, 4); eq. 57 over the 6
  // linear actuators; eq. 58 over the 2 turntable motors. SPIDER4 (Escorcia-Hernández et al.):
  // eq. 57 over x, y, z; eq. 58 over motors 1-4; eq. 59-60 their MSE, the mean summed |error|.
  const bool arrow = robot == "arrow";
  const int joints = arrow ? 6 : 4;
  double sum_c = 0, abs_c = 0, sum_j = 0, abs_j = 0, sum_r = 0, sum_t = 0;
  Criteria c;
  c.rows = r.at("t").size();
  for (std::size_t row = 0; row < c.rows; ++row) {
    double cart_sq = 0;
    for (int i = 0; i < 3; ++i) {
      const double e = error(row, named('x', i));
      cart_sq += e * e;
      abs_c += std::abs(e);
    }
    sum_c += cart_sq;
    c.max_cartesian = std::max(c.max_cartesian, std::sqrt(cart_sq));
    for (int i = 0; i < joints; ++i) {
      const double e = error(row, named('q', i));
      sum_j += e * e;
      abs_j += std::abs(e);
    }
    if (arrow) {
      for (int i : {3, 4}) sum_r += std::pow(error(row, named('x', i)), 2);
      for (int i : {6, 7}) sum_t += std::pow(error(row, named('q', i)), 2);
    }
  }
  const double n = static_cast<double>(c.rows);
  c.rmse_cartesian = std::sqrt(sum_c / n);
  c.mse_cartesian = abs_c / n;
  c.rmse_joint = std::sqrt(sum_j / n);
  c.mse_joint = abs_j / n;
  c.rmse_rotational_deg = std::sqrt(sum_r / n) * 180.0 / kPi;
  c.rmse_turntable = std::sqrt(sum_t / n);
  return c;
}

// summary.json's `diagnostics` against the full-rate record's diag columns (one controller owns
// the whole run): the same range of every internal the law names, and RISE FF AG's adaptive
// gains never below their floors, K_s >= K_2 = 16455 and Λ2 >= K_3 = 1 (eq. 17-18, gains file).
void expect_diagnostics_match_record(const RunResult& r, const std::string& owner) {
  const auto rec = record_columns(r.out);
  // A column's range over the rows with a law's diagnostics (an empty cell reads as 0; K_s is never 0).
  const auto applied_range = [&](const std::string& column) {
    const auto& ks = rec.at("diag0");
    const auto& values = rec.at(column);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (ks[k] == 0.0) continue;
      lo = std::min(lo, values[k]);
      hi = std::max(hi, values[k]);
    }
    return std::pair{lo, hi};
  };
  ASSERT_TRUE(r.summary["diagnostics"].contains(owner)) << r.summary["diagnostics"].dump(1);
  const json& d = r.summary["diagnostics"][owner];
  EXPECT_EQ(d["law"], "rise_ff_ag");
  // Every step but the first, which no command was applied at yet.
  EXPECT_EQ(d["steps_applied"].get<std::uint64_t>() + 1, r.summary["samples"].get<std::uint64_t>());
  const std::vector<std::string> names{"Ks1",  "Ks2",  "Ks3",  "Ks4",  "Lambda2_1", "Lambda2_2", "Lambda2_3", "Lambda2_4",
                                       "eta1", "eta2", "eta3", "eta4", "nu1",       "nu2",       "nu3",       "nu4"};
  ASSERT_EQ(d["range"].size(), names.size()) << d.dump(1);
  for (std::size_t i = 0; i < names.size(); ++i) {
    SCOPED_TRACE(names[i]);
    const auto [lo, hi] = applied_range(std::string("diag").append(std::to_string(i)));
    EXPECT_NEAR(d["range"][names[i]]["min"].get<double>(), lo, 1e-9 * std::max(1.0, std::abs(lo)));
    EXPECT_NEAR(d["range"][names[i]]["max"].get<double>(), hi, 1e-9 * std::max(1.0, std::abs(hi)));
    if (i < 4) {
      EXPECT_GE(lo, 16455.0 - 1e-6);
    } else if (i < 8) {
      EXPECT_GE(lo, 1.0 - 1e-9);
    }
  }
  // The commands' range per actuator (the papers' Figs. 14, 19, 24), over the same rows.
  ASSERT_EQ(d["command_range"].size(), 6U) << d.dump(1);
  for (std::size_t a = 0; a < 6; ++a) {
    const std::string column = std::string("u").append(std::to_string(a));
    SCOPED_TRACE(column);
    const auto [lo, hi] = applied_range(column);
    EXPECT_LT(lo, hi);
    EXPECT_NEAR(d["command_range"][a]["min"].get<double>(), lo, 1e-9 * std::max(1.0, std::abs(lo)));
    EXPECT_NEAR(d["command_range"][a]["max"].get<double>(), hi, 1e-9 * std::max(1.0, std::abs(hi)));
  }
  // The gains adapted: above their floors at some step.
  EXPECT_GT(d["range"]["Ks1"]["max"].get<double>(), 16455.0 * 1.01);
  EXPECT_GT(d["range"]["Lambda2_1"]["max"].get<double>(), 1.5);
}

void expect_summary_matches_record(const RunResult& r) {
  const std::string robot = r.summary["robot"].get<std::string>();
  const Criteria c = criteria_from_record(r.out, robot);
  // Which samples count: every step with a desired sample, and no other.
  EXPECT_EQ(c.rows, r.summary["samples"].get<std::size_t>() - r.summary["samples_without_desired"].get<std::size_t>());
  EXPECT_EQ(r.summary["samples_without_desired"], 0);
  const auto near = [&](const char* key, double recomputed) {
    const double reported = r.summary[key].get<double>();
    EXPECT_NEAR(recomputed, reported, 1e-12 * std::abs(reported)) << key;
  };
  near("rmse_cartesian_m", c.rmse_cartesian);
  near("mse_cartesian_m", c.mse_cartesian);
  near("rmse_joint", c.rmse_joint);
  near("mse_joint", c.mse_joint);
  near("max_cartesian_error_m", c.max_cartesian);
  if (robot == "arrow") {
    near("rmse_rotational_deg", c.rmse_rotational_deg);
    near("rmse_turntable_joint_rad", c.rmse_turntable);
  }
}

// The papers' way, recomputed from the record: joint errors against the encoder columns
// (q<i>_enc), Cartesian errors against the pose the nominal kinematics give for those readings
// (hil::robots::forward_kinematics, itself checked against the IKM in test_forward_kinematics),
// each step solved from the desired pose, summed here in the record's order.
void expect_encoder_criteria_match_record(const RunResult& r) {
  const std::string robot_name = r.summary["robot"].get<std::string>();
  const auto robot = robots::make_robot(robot_name);
  const auto rec = record_columns(r.out);
  const json& enc = r.summary["measured_from_encoders"];
  ASSERT_TRUE(enc.is_object()) << r.summary.dump(1);
  const int joints = robot_name == "arrow" ? 6 : 4;  // the papers' joint criteria (eq. 57 / eq. 58)
  const int actuators = robot->info().actuators, dof = robot->info().dof;
  const std::size_t rows = rec.at("t").size();
  double sum_j = 0, sum_c = 0, max_c = 0;
  robots::ActuatorVector q(actuators);
  robots::PoseVector x(dof), desired(dof);
  for (std::size_t row = 0; row < rows; ++row) {
    for (int i = 0; i < actuators; ++i) q[i] = rec.at(std::string("q").append(std::to_string(i)).append("_enc"))[row];
    for (int i = 0; i < dof; ++i) desired[i] = rec.at(std::string("x").append(std::to_string(i)).append("_des"))[row];
    for (int i = 0; i < joints; ++i) {
      sum_j += std::pow(rec.at(std::string("q").append(std::to_string(i)).append("_des"))[row] - q[i], 2);
    }
    x = desired;
    ASSERT_TRUE(robots::forward_kinematics(*robot, q, x).converged) << "row " << row + 2;
    const double c = (desired - x).head(3).norm();
    sum_c += c * c;
    max_c = std::max(max_c, c);
  }
  const double n = static_cast<double>(rows);
  EXPECT_EQ(enc["samples"].get<std::size_t>(), rows);
  EXPECT_EQ(enc["kinematics_failures"], 0);
  EXPECT_NEAR(std::sqrt(sum_j / n), enc["rmse_joint"].get<double>(), 1e-12 * enc["rmse_joint"].get<double>());
  // The supervisor starts each step from the previous solution, the test from the desired pose:
  // the same least-squares pose to the solver's tolerance.
  EXPECT_NEAR(std::sqrt(sum_c / n), enc["rmse_cartesian_m"].get<double>(), 1e-9 * enc["rmse_cartesian_m"].get<double>());
  EXPECT_NEAR(max_c, enc["max_cartesian_error_m"].get<double>(), 1e-9 * max_c);
  std::printf("%s from the encoders: RMSE Cartesian %.4f um (true pose %.4f), joint %.6g (true %.6g)\n",
              robot_name.c_str(), enc["rmse_cartesian_m"].get<double>() * 1e6,
              r.summary["rmse_cartesian_m"].get<double>() * 1e6, enc["rmse_joint"].get<double>(),
              r.summary["rmse_joint"].get<double>());
}

// Which desired sample the supervisor paired with the plant's step k, checked against the planner
// library run here on the scenario's program (nominal robot, default placement, no feed override,
// as these scenarios leave them): row k must hold the plan's sample k, and after the plan's last
// sample the final pose, held (the plan ends at rest). The same library code gives the same
// doubles, and the record's 17 digits read back exactly, so any shift of one step (a pairing with
// k − 1 or k + 1) or a sample taken from the wrong chunk shows as a difference. At t = 0 the plant
// starts on the plan's first sample, so the first row's error is zero (to rounding).
void expect_desired_is_the_plans_sample_of_each_step(const RunResult& r, const fs::path& program) {
  const std::string robot_name = r.summary["robot"].get<std::string>();
  std::shared_ptr<const robots::Robot> robot = robots::make_robot(robot_name, {}, "");
  planner::PlanParameters params;
  params.limits = planner::limits_for(robot_name);
  params.period_s = robot->info().period_s;
  planner::TrajectoryStream stream(planner::plan_program(planner::read_gcode_file(program.string()), params), robot,
                                   planner::default_placement(*robot));
  const auto rec = record_columns(r.out);
  const auto& t = rec.at("t");
  ASSERT_FALSE(t.empty());
  const std::size_t n = stream.total_samples();
  planner::TrajectorySample expected;
  std::size_t mismatched = 0, beyond_plan = 0;
  std::string first;
  for (std::size_t row = 0; row < t.size(); ++row) {
    const auto k = static_cast<std::size_t>(std::llround(t[row] / params.period_s));
    ASSERT_EQ(k, row) << "signals.csv row " << row + 2 << " is not step " << row << " (t = " << t[row] << ")";
    if (k >= n) ++beyond_plan;
    stream.sample(std::min(k, n - 1), expected);
    const int poses = static_cast<int>(expected.x.size()), joints = static_cast<int>(expected.q.size());
    const auto check = [&](const std::string& column, double want) {
      const double got = rec.at(column)[row];
      if (got != want && mismatched++ == 0) {
        std::ostringstream os;
        os << std::setprecision(17) << column << " at step " << k << ": " << got << ", the plan's " << want;
        first = os.str();
      }
    };
    for (int i = 0; i < poses; ++i) check(std::string("x").append(std::to_string(i)).append("_des"), expected.x[i]);
    for (int i = 0; i < joints; ++i) check(std::string("q").append(std::to_string(i)).append("_des"), expected.q[i]);
  }
  EXPECT_EQ(mismatched, 0U) << "first: " << first;
  EXPECT_GT(beyond_plan, 0U) << "the run ends with the plan: nothing checks the held final sample";
  for (int i = 0; i < 3; ++i) {
    const std::string stem = std::string("x").append(std::to_string(i));
    EXPECT_NEAR(rec.at(stem + "_des")[0], rec.at(stem + "_act")[0], 1e-12) << stem;  // FKM of the IKM: rounding
  }
  std::printf("%s: %zu rows, each the plan's sample of its step (%zu after the plan's %zu samples)\n",
              robot_name.c_str(), t.size(), beyond_plan, n);
}

// The run's record (record.sqlite) holds every step's plant record and every answer of the
// controller process, and `hil replay` of the recorded law, in this process, answers the recorded
// joint states with exactly the commands the controller process sent: bit for bit, a regression
// check that can be trusted. Another law differs, and a tolerance of 0 then fails.
void expect_record_replays_its_owner(const RunResult& r, const std::string& law, const std::string& other_law) {
  const fs::path file = r.out / "record.sqlite";
  ASSERT_TRUE(fs::exists(file)) << r.output;
  EXPECT_EQ(r.summary["record"], "record.sqlite");
  const supervisor::RecordReader record(file.string());
  EXPECT_EQ(record.count("truth"), r.summary["samples"].get<std::uint64_t>());
  EXPECT_GE(record.count("commands"), r.summary["samples"].get<std::uint64_t>());
  EXPECT_GT(record.count("plan"), 0U);
  EXPECT_GT(record.count("node_status"), 0U);
  EXPECT_GE(record.count("run_control"), 2U);  // start, shutdown
  EXPECT_GT(record.count("wrenches"), 0U);     // milling
  std::uint64_t next = 0;
  record.each_truth([&](const wire::PlantTruth& t) { EXPECT_EQ(t.sequence_number, next++); });

  supervisor::Subprocess same({HIL_LAUNCH, "replay", r.out.string(), "--controller", law, "--tolerance", "0"});
  EXPECT_EQ(same.wait(120s).value_or(-1), 0) << same.transcript();
  EXPECT_NE(same.transcript().find("identical at every step"), std::string::npos) << same.transcript();
  supervisor::Subprocess other({HIL_LAUNCH, "replay", r.out.string(), "--controller", other_law, "--tolerance", "0"});
  EXPECT_EQ(other.wait(120s).value_or(-1), 1) << other.transcript();
  EXPECT_NE(other.transcript().find("largest:"), std::string::npos) << other.transcript();
}

TEST(HilRun, Spider4ShortLockstepRun) {
  const RunResult r = hil_run("spider4-short.yaml", 50, "spider4");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.summary["outcome"], "ok");
  expect_sane(r, 1e-3);
  EXPECT_GT(r.summary["milling_segments"].get<int>(), 0);
  expect_summary_matches_record(r);
  expect_desired_is_the_plans_sample_of_each_step(r, kScenarios.parent_path() / "programs" / "spider4-short.gcode");
  expect_encoder_criteria_match_record(r);
  expect_diagnostics_match_record(r, "ctl-main");
  expect_record_replays_its_owner(r, "rise_ff_ag", "rise_ff");
}

TEST(HilRun, ArrowShortLockstepRun) {
  const RunResult r = hil_run("arrow-short.yaml", 51, "arrow");
  EXPECT_EQ(r.status, 0) << r.output;
  expect_sane(r, 1e-3);
  EXPECT_TRUE(r.summary.contains("rmse_rotational_deg"));
  expect_summary_matches_record(r);
  expect_desired_is_the_plans_sample_of_each_step(r, kScenarios.parent_path() / "programs" / "arrow-short.gcode");
  expect_encoder_criteria_match_record(r);
}

// The README's headline figures (the default run, supervisor/scenarios/default.yaml, "Measured
// figures"), pinned to the digits printed there: lockstep makes them a function of the scenario, so
// a change that moves them is a change to the model, a law, the planner or the record, to be
// explained in the README and here. About 35 s of wall time on this machine.
TEST(HilRun, TheDefaultRunGivesTheReadmeFigures) {
  const RunResult r = hil_run(fs::path(HIL_TEST_SOURCE_DIR).parent_path().parent_path() / "supervisor" / "scenarios" /
                                  "default.yaml",
                              kAnyDomain, "default");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_readme_figures(r.summary);
}

// Milling, end to end: a straight full slot along +x in aluminium 7075 (spider4-slot.yaml: M3
// at 12000 rpm, 2 teeth, 6 mm tool, 0.5 mm deep, 300 mm/min, so f_z = 0.0125 mm). Over the
// steady part of the cut the wrench the plant applied, as signals.csv records it, must average
// to Altintas's slotting closed form (Manufacturing Automation eq. 2.44-2.45 for φ 0..π) in the
// base frame, as the force ON THE TOOL, with its moments about the tool tip (load at mid-depth):
//   F̄x = −N a K_rc c/4 − N a K_re/π = −10.33 N (against the feed), F̄y = +N a K_tc c/4 + N a K_te/π
//   = +11.30 N, F̄z = 0 (no axial coefficients), M̄x = −(a/2) F̄y, M̄y = (a/2) F̄x,
//   M̄z = N a R (K_tc c/π + K_te/2) = 0.0511 N·m (the spindle torque).
// Measured: −10.41 N, 11.71 N, 0, −0.00293, −0.00260, 0.0513 N·m (within 4 %: the schedule's
// piecewise-constant segments, the stock grid and the plant's actual speed). And the tool is
// pushed along the force: against the same run without milling, the mean error des − act grows
// along −F (x +22 nm, y −9 nm measured). Only the direction is asserted: RISE's integral of the
// error's sign rejects a steady load, so what is left is the transient's small mean.
TEST(HilRun, MillingAppliesAltintasSlotForceOnTheToolAndPushesItAlongTheForce) {
  const RunResult cut = hil_run("spider4-slot.yaml", kAnyDomain, "slot");
  const RunResult air = hil_run("spider4-slot-no-milling.yaml", kAnyDomain, "slot-air");
  ASSERT_EQ(cut.status, 0) << cut.output;
  ASSERT_EQ(air.status, 0) << air.output;
  const auto a = record_columns(cut.out);
  const auto b = record_columns(air.out);
  ASSERT_EQ(a.at("t").size(), b.at("t").size());
  // The steady cut: 3-17 mm into the 20 mm slot, where the tool is in the stock.
  const double x_start = a.at("x0_des").front();
  std::vector<std::size_t> window;
  for (std::size_t i = 0; i < a.at("t").size(); ++i) {
    const double along = a.at("x0_des")[i] - x_start;
    if (along > 3e-3 && along < 17e-3) window.push_back(i);
  }
  ASSERT_GT(window.size(), 5000U);  // 2.8 s at 2.5 kHz
  const auto mean = [&](const std::map<std::string, std::vector<double>>& r, const std::string& column) {
    double sum = 0;
    for (const std::size_t i : window) sum += r.at(column)[i];
    return sum / static_cast<double>(window.size());
  };
  const auto mean_error = [&](const std::map<std::string, std::vector<double>>& r, int axis) {
    const std::string stem = std::string("x").append(std::to_string(axis));
    return mean(r, std::string(stem).append("_des")) - mean(r, std::string(stem).append("_act"));
  };
  const double n = 2, depth = 0.5, c = 5.0 / (2 * 200.0), radius = 3e-3, half_depth = 0.25e-3;
  const double ktc = 796.0, krc = 168.8, kte = 27.7, kre = 30.8;  // Altintas sec. 2.4, Al 7075-T6
  const double fx = -n * depth * krc * c / 4 - n * depth * kre / kPi;
  const double fy = n * depth * ktc * c / 4 + n * depth * kte / kPi;
  const double torque = n * depth * radius * (ktc * c / kPi + kte / 2);
  EXPECT_NEAR(mean(a, "fx"), fx, 0.06 * std::abs(fx));
  EXPECT_NEAR(mean(a, "fy"), fy, 0.06 * std::abs(fy));
  EXPECT_EQ(mean(a, "fz"), 0.0);
  EXPECT_NEAR(mean(a, "mx"), -half_depth * fy, 0.06 * half_depth * std::abs(fy));
  EXPECT_NEAR(mean(a, "my"), half_depth * fx, 0.06 * half_depth * std::abs(fx));
  EXPECT_NEAR(mean(a, "mz"), torque, 0.06 * torque);
  EXPECT_EQ(mean(b, "fx"), 0.0);
  // Pushed along the force: des − act moves against it.
  const double shift_x = mean_error(a, 0) - mean_error(b, 0), shift_y = mean_error(a, 1) - mean_error(b, 1);
  std::printf("slot in Al 7075: mean force (%.3f, %.3f) N (closed form (%.3f, %.3f)); error shift (%.2f, %.2f) nm\n",
              mean(a, "fx"), mean(a, "fy"), fx, fy, shift_x * 1e9, shift_y * 1e9);
  EXPECT_GT(shift_x, 1e-9);
  EXPECT_LT(shift_y, 0.0);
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

// The kernel's list of the CPUs a process may use ("0-1"), from /proc/PID/status.
std::string cpus_allowed_list(const std::string& pid) {
  std::ifstream in("/proc/" + pid + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("Cpus_allowed_list:", 0) == 0) return line.substr(line.find_first_not_of(" \t", 18));
  }
  return {};
}
// The test's own reading of its affinity, not the launcher's (dds/cpu_affinity.hpp).
std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

// While the run goes on: the CPUs each of the launcher's children may use, by --name, as the
// kernel reports them.
std::map<std::string, std::string> cpus_of_the_runs_processes(supervisor::Subprocess& launcher, std::size_t expected) {
  std::map<std::string, std::string> found;
  const auto end = std::chrono::steady_clock::now() + 60s;
  while (found.size() < expected && std::chrono::steady_clock::now() < end && launcher.running()) {
    for (const auto& entry : fs::directory_iterator("/proc")) {
      const std::string pid = entry.path().filename().string();
      if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
      std::ifstream stat(entry.path() / "stat");
      std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
      const auto close = text.rfind(')');
      if (close == std::string::npos) continue;
      std::istringstream rest(text.substr(close + 2));
      std::string state, parent;
      rest >> state >> parent;
      if (parent != std::to_string(launcher.pid())) continue;
      std::ifstream cmd(entry.path() / "cmdline");
      std::vector<std::string> words;
      for (std::string w; std::getline(cmd, w, '\0');) words.push_back(w);
      const auto name = std::find(words.begin(), words.end(), "--name");
      if (name != words.end() && name + 1 != words.end()) found[*(name + 1)] = cpus_allowed_list(pid);
      if (!words.empty() && words.front().ends_with("hil-supervisor")) found["supervisor"] = cpus_allowed_list(pid);
    }
    std::this_thread::sleep_for(50ms);
  }
  return found;
}

// lockstep_placement: paired (spider4-swap.yaml asks for it) puts the plant and the first owner on one CPU the
// launcher may use and leaves the standby, the planner and the supervisor to the kernel.
void expect_paired_placement(const RunResult& r, const std::map<std::string, std::string>& cpus,
                             const std::string& owner, const std::vector<std::string>& others) {
  const json& sched = r.summary["scheduling"];
  EXPECT_EQ(sched["lockstep_placement"], "paired") << sched.dump();
  const std::vector<int> allowed = allowed_cpus();
  const std::string all = cpus_allowed_list("self");
  if (allowed.size() < 2) {
    EXPECT_EQ(sched["loop_cpus"], json::array()) << sched.dump();
    return;
  }
  const auto of = [&](const std::string& name) { return cpus.count(name) ? cpus.at(name) : "(not seen)"; };
  // One of the allowed CPUs, the last that no other run's loop held (a test beside this one may
  // hold some); none when every CPU was held, and then the kernel places everything.
  ASSERT_LE(sched["loop_cpus"].size(), 1U) << sched.dump();
  std::string loop = all;
  if (sched["loop_cpus"].size() == 1) {
    const int cpu = sched["loop_cpus"][0].get<int>();
    EXPECT_NE(std::find(allowed.begin(), allowed.end(), cpu), allowed.end()) << sched.dump();
    loop = std::to_string(cpu);
  }
  for (const std::string& name : {std::string("plant"), owner}) EXPECT_EQ(of(name), loop) << name;
  for (const std::string& name : others) EXPECT_EQ(of(name), all) << name;
}

TEST(HilRun, ScheduledSwapHandsOverWithABoundedTransient) {
  std::map<std::string, std::string> cpus;
  const RunResult r = hil_run("spider4-swap.yaml", 54, "swap",
                              [&](supervisor::Subprocess& launcher) { cpus = cpus_of_the_runs_processes(launcher, 5); });
  EXPECT_EQ(r.status, 0) << r.output;
  expect_paired_placement(r, cpus, "ctl-pid", {"ctl-rise", "planner", "supervisor"});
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
  // The only controller's death ends the run: a process fault (exit 4), not a degraded run.
  EXPECT_EQ(r.status, 4) << r.output;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_FALSE(r.summary["ok"].get<bool>());
  EXPECT_GE(r.summary["safe_stops"].get<int>(), 1) << r.output;
}

// A fault-matrix cell (issue 13): the planner SIGKILLed mid-run. The run ends (nothing can plan
// the rest), the supervisor's record names the planner and when it fell silent, the records up to
// then are kept, and no process of the run is left behind.
TEST(HilRun, AKilledPlannerEndsTheRunAndTheRecordNamesIt) {
  const std::string name = "hil-e2e-planner-kill-" + std::to_string(::getpid());
  // The paper-length part: its planner is still streaming when it is killed.
  const fs::path scenario = fs::temp_directory_path() / (name + ".yaml");
  {
    std::ofstream f(scenario);
    f << "name: planner-kill\nrobot: spider4\nprogram: "
      << (kScenarios.parent_path().parent_path().parent_path() / "planner" / "programs" / "spider4-milling-paper.gcode").string()
      << "\nfeed_mm_min: 2400\ntiming: lockstep\nseed: 7\nduration_s: 30\ncontrollers:\n"
      << "  - {name: ctl-main, law: rise_ff_ag, strength: 20, dds: fastdds}\nplant: {dds: fastdds}\n";
  }
  const RunResult r = hil_run(scenario.string(), kAnyDomain, "planner-kill", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    // "[h]il" keeps the pattern from matching the shell that runs pkill; the run id names this run.
    const std::string cmd = "pkill -KILL -f '[h]il-planner.*--run-id " + name + "[.]'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  });
  fs::remove(scenario);
  EXPECT_EQ(r.status, 4) << r.output;  // a process fault (run_outcome.hpp)
  EXPECT_EQ(r.summary["outcome"], "process_fault");
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_FALSE(r.summary["ok"].get<bool>());
  // The controller, waiting for samples the dead planner never sends, may fall silent as well.
  const std::string failure = r.summary["failure"];
  EXPECT_EQ(failure.rfind("interrupted after ", 0), 0U) << failure;
  EXPECT_NE(failure.find("planner"), std::string::npos) << failure;
  EXPECT_TRUE(failure.ends_with(" fell silent")) << failure;
  bool noted = false;
  for (const auto& e : r.summary["observed_events"]) {
    if (e["event"] == "planner fell silent (no status for 3 s)") noted = e["time_s"].get<double>() > 0.0;
  }
  EXPECT_TRUE(noted) << r.summary["observed_events"].dump(1);
  EXPECT_GT(r.summary["samples"].get<int>(), 0);
  EXPECT_GT(record_columns(r.out)["t"].size(), 0U);
  EXPECT_FALSE(any_process_of_run(name)) << "a process of the run is still there";
}

// Lockstep failover: the owner is SIGKILLed with a hot standby running. The standby's commands
// are applied, the plant never brakes, the run completes, and the verdict says that ownership
// changed without anybody asking.
TEST(HilRun, AKilledOwnerIsReplacedByItsStandbyAndTheVerdictSaysSo) {
  const std::string name = "hil-e2e-failover-" + std::to_string(::getpid());
  const RunResult r = hil_run("spider4-tools.yaml", kAnyDomain, "failover", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    // "[h]il" keeps the pattern from matching the shell that runs pkill; the run id names this run.
    const std::string cmd = "pkill -KILL -f '[h]il-controller.*--name ctl-pid .*--run-id " + name + "[.]'";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  });
  EXPECT_EQ(r.status, 1) << r.output;  // completed, degraded: a failover is not a process fault
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_EQ(r.summary["outcome"], "degraded");
  EXPECT_EQ(r.summary["samples"], r.summary["expected_samples"]);
  EXPECT_EQ(r.summary["safe_stops"], 0);
  EXPECT_FALSE(r.summary["ok"].get<bool>());
  EXPECT_EQ(r.summary["unrequested_owner_changes"], 1);
  const auto reasons = r.summary["verdict"]["reasons"];
  ASSERT_EQ(reasons.size(), 1U) << reasons.dump(1);
  EXPECT_NE(reasons[0].get<std::string>().find("1 ownership change(s) no swap or retirement asked for (ctl-pid -> ctl-rise"),
            std::string::npos)
      << reasons.dump(1);
  // The step whose answer the dead owner never sent waits the owner's lease, then the standby owns
  // it: measured 0 late; at most that step may time out on a loaded machine.
  EXPECT_LE(r.summary["late_commands"].get<int>(), 1);
}

// Real time, a hot standby, Fast DDS everywhere: late answers are held and counted, never a reason
// to hand the plant over; the owner changes at the scheduled swap. The bound is generous (a real
// stall of the owner longer than the 50 ms lease is a legitimate change, and this machine is
// shared): the flapping it guards against was about 430 changes a second.
// Whether the machine lets the run track depends on the scheduling it got: on normal scheduling
// a loaded 2-core machine stalls the plant's loop for 8-12 ms at a time (measured here with two
// busy loops beside the run), long enough for RISE at 2.5 kHz to leave the workspace. With
// SCHED_FIFO granted (the launcher's default where it may) the same load did no harm, so the
// tracking is checked only then.
TEST(HilRun, RealTimeOwnershipChangesOnlyAtTheSwap) {
  const RunResult r = hil_run("spider4-realtime-standby.yaml", kAnyDomain, "rt-standby");
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_LE(r.summary["unrequested_owner_changes"].get<int>(), 2) << r.summary["verdict"].dump(1);
  ASSERT_EQ(r.summary["swaps"].size(), 1U) << r.summary.dump(1);
  const json& sched = r.summary["scheduling"];
  ASSERT_TRUE(sched.is_object()) << r.summary.dump(1);
  // What the launcher reports must be what this machine grants (asked independently).
  const bool fifo_here = std::system("chrt -f 20 true > /dev/null 2>&1") == 0;
  EXPECT_EQ(sched["fifo_priority"].get<int>() > 0, fifo_here) << sched.dump(1);
  if (sched["fifo_priority"].get<int>() > 0) {
    EXPECT_NE(r.output.find("real-time scheduling of the run's processes: SCHED_FIFO priority 20"), std::string::npos)
        << r.output;
    // On a day this VM delivers a third or more of the answers late (2026-12-17: 41 % in a CI
    // run), PID FF may leave the workspace whoever owns the plant: the tracking is judged when
    // most answers came in time.
    // A safe stop early in the run stops the late count with it (a braking plant waits for no
    // answer): a CI run braked at 6 % late. Ownership is this test's subject; the tracking is
    // judged only in a run that did not brake.
    if (r.summary["late_share"].get<double>() < 0.2 && r.summary["safe_stops"].get<int>() == 0) {
      EXPECT_FALSE(r.summary["swaps"][0]["effective_time_s"].is_null()) << r.summary["swaps"].dump(1);
    } else {
      std::printf("%.0f %% of the steps late on this machine: tracking not judged\n",
                  100 * r.summary["late_share"].get<double>());
    }
  } else {
    std::printf("SCHED_FIFO refused here (%s): tracking not checked\n", sched["refused"].dump().c_str());
  }
  std::printf("real time, Fast DDS hot standby: %d unrequested owner change(s), %d late of %d steps\n",
              r.summary["unrequested_owner_changes"].get<int>(), r.summary["late_commands"].get<int>(),
              r.summary["expected_samples"].get<int>());
}

// Real-time failover, the case: SPIDER4 at 2.5 kHz, PID FF owning the plant with PID as
// hot standby, each in its own process; the owner is SIGKILLed, or SIGSTOPped and SIGCONTinued,
// mid-run. The standby's answers stand in once the owner has been silent for two periods (failover steps,
// counted by the supervisor), it becomes the owner when the owner's 50 ms lease runs out, and the
// run completes without a safe stop. A stopped owner takes the plant back when it resumes.
// Each vendor and mixed (owner on Cyclone DDS, standby and plant on Fast DDS).
struct FailoverCase {
  std::string tag, plant, owner, standby;
  bool stop;  // SIGSTOP then SIGCONT, else SIGKILL
};

void owner_fails_in_real_time(const FailoverCase& c) {
  const fs::path scenario = fs::temp_directory_path() / ("hil-e2e-" + c.tag + "-" + std::to_string(::getpid()) + ".yaml");
  {
    std::ofstream f(scenario);
    f << "name: " << c.tag << "\nrobot: spider4\nprogram: " << (kScenarios.parent_path() / "programs" / "spider4-short.gcode").string()
      << "\nfeed_mm_min: 1200\ntiming: realtime\nseed: 1\nduration_s: 3.0\ncontrollers:\n"
      << "  - {name: ctl-ff, law: pid_ff, strength: 20, dds: " << c.owner << "}\n"
      << "  - {name: ctl-pid, law: pid, strength: 10, dds: " << c.standby << "}\n"
      << "vendors: {planner: " << c.plant << ", supervisor: " << c.plant << "}\n"
      << "plant: {dds: " << c.plant << ", watchdog_periods: 250}\n"
      << "verdict: {max_late_share: 1.0}\n";
  }
  const std::string run = "hil-e2e-" + c.tag + "-" + std::to_string(::getpid());
  const RunResult r = hil_run(scenario.string(), kAnyDomain, c.tag, [&](supervisor::Subprocess& launcher) {
    // The first progress line comes about 1 s into the run. The signal lands up to a second
    // later: pkill runs on normal scheduling beside the run's SCHED_FIFO processes.
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    // "[h]il" keeps the pattern from matching the shell that runs pkill; the run id names this run.
    const std::string pattern = "'[h]il-controller.*--name ctl-ff .*--run-id " + run + "[.]'";
    ASSERT_EQ(std::system(("pkill -" + std::string(c.stop ? "STOP" : "KILL") + " -f " + pattern).c_str()), 0);
    if (c.stop) {
      std::this_thread::sleep_for(300ms);
      ASSERT_EQ(std::system(("pkill -CONT -f " + pattern).c_str()), 0);
    }
  });
  fs::remove(scenario);
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_EQ(r.summary["samples"], r.summary["expected_samples"]) << r.output;
  const json& fo = r.summary["failover"];
  ASSERT_TRUE(fo.is_object()) << r.summary.dump(1);
  // The episode in which the standby became the owner: the owner's death or stop.
  const json* takeover = nullptr;
  for (const json& e : fo["takeovers"]) {
    if (e["owner"] == "ctl-ff" && e["ended"] == "ctl-pid became the owner") takeover = &e;
  }
  // Whether the machine lets PID FF track at 2.5 kHz at all depends on the day: on this shared VM
  // a third to four fifths of all answers came late on some days, with one controller as with
  // two, and the pose then left the workspace (a safe stop) with or without any signal (measured
  // 2026-12-17 with this build and the one before it, in the run's first 0.2-0.4 s too). The
  // program's motion ends after 0.95 s, so the signal (at 1-2 s) meets a machine holding still.
  // A safe stop before the owner's failure leaves nothing to observe (a braking plant applies no
  // answer): reported, not judged. One after it is a failure when most answers came in time.
  double safe_stop_at = -1;
  for (const json& e : r.summary["events"]) {
    if (e["event"] == "plant safe stop" && safe_stop_at < 0) safe_stop_at = e["time_s"].get<double>();
  }
  const double late_share = r.summary["late_share"].get<double>();
  if (safe_stop_at >= 0 && (takeover == nullptr || safe_stop_at < (*takeover)["owner_silent_from_s"].get<double>())) {
    std::printf("%s: the plant braked at t = %.3f s, before the owner failed, with %.0f %% of the steps late on "
                "this machine: failover not observable\n",
                c.tag.c_str(), safe_stop_at, 100 * late_share);
    return;
  }
  ASSERT_NE(takeover, nullptr) << fo.dump(1);
  if (late_share < 0.2) {
    EXPECT_EQ(r.summary["safe_stops"], 0) << r.output;
  } else if (safe_stop_at >= 0) {
    std::printf("%s: a safe stop at t = %.3f s with %.0f %% of the steps late: the tracking not judged\n",
                c.tag.c_str(), safe_stop_at, 100 * late_share);
  }
  const int periods = (*takeover)["periods_to_standby"].get<int>();
  const double to_owner_ms =
      ((*takeover)["until_s"].get<double>() - (*takeover)["owner_silent_from_s"].get<double>()) * 1e3;
  std::printf("%s: standby applied %d period(s) after the owner's last command, owner %.1f ms after its silence began, peak error "
              "%.1f um, %d late of %d steps, %d failover steps in %d episodes\n",
              c.tag.c_str(), periods, to_owner_ms, (*takeover)["peak_cartesian_error_m"].get<double>() * 1e6,
              r.summary["late_commands"].get<int>(), r.summary["expected_samples"].get<int>(), fo["steps"].get<int>(),
              fo["episodes"].get<int>());
  // Two periods when the standby's own answer is on time (the benchmark, ./hil bench failover,
  // gives the figures). The bound is generous, as a real-time test's must be: the standby stood in
  // before the owner's lease ran out (125 periods), which exclusive ownership never did. On a bad
  // day of this shared VM (a third of all answers late) it took 72.
  EXPECT_LT(periods, 125) << takeover->dump(1);
  // The owner changes only when its lease has run out: 50 ms of wall time, counted from its last
  // sample. Simulated time is what the record has, and it falls behind the wall clock whenever the
  // loop gives up catching up (it re-anchors its ticks after 5 ms behind): 32 ms were seen with
  // 44 % of the steps late. A hand-over at lateness would show a step or two.
  EXPECT_GE(to_owner_ms, 20.0) << takeover->dump(1);
  std::vector<std::string> owner_events;
  for (const json& e : r.summary["events"]) {
    const std::string what = e["event"].get<std::string>();
    if (what.rfind("owner ", 0) == 0) owner_events.push_back(what);
  }
  ASSERT_FALSE(owner_events.empty()) << r.summary["events"].dump(1);
  if (c.stop) {
    EXPECT_EQ(owner_events.back(), "owner ctl-pid -> ctl-ff") << "the resumed owner did not take the plant back";
  } else {
    EXPECT_EQ(owner_events.back(), "owner ctl-ff -> ctl-pid");
  }
}

TEST(HilRun, RealTimeKilledFastDdsOwnerIsReplacedByItsStandby) {
  owner_fails_in_real_time({"rt-kill-fast", "fastdds", "fastdds", "fastdds", false});
}
TEST(HilRun, RealTimeKilledCycloneOwnerIsReplacedByItsStandby) {
  owner_fails_in_real_time({"rt-kill-cyclone", "cyclonedds", "cyclonedds", "cyclonedds", false});
}
TEST(HilRun, RealTimeKilledOwnerIsReplacedByItsStandbyAcrossVendors) {
  owner_fails_in_real_time({"rt-kill-mixed", "fastdds", "cyclonedds", "fastdds", false});
}
TEST(HilRun, RealTimeStoppedFastDdsOwnerIsStoodInForAndTakesThePlantBack) {
  owner_fails_in_real_time({"rt-stop-fast", "fastdds", "fastdds", "fastdds", true});
}
TEST(HilRun, RealTimeStoppedCycloneOwnerIsStoodInForAndTakesThePlantBack) {
  owner_fails_in_real_time({"rt-stop-cyclone", "cyclonedds", "cyclonedds", "cyclonedds", true});
}
TEST(HilRun, RealTimeStoppedOwnerIsStoodInForAcrossVendors) {
  owner_fails_in_real_time({"rt-stop-mixed", "fastdds", "cyclonedds", "fastdds", true});
}

// A launcher that may not grant real-time scheduling says so, asks nothing of its processes and
// runs on normal scheduling; the record says what was refused. Unprivileged: the capabilities and
// limits that grant SCHED_FIFO and mlockall dropped, as an ordinary user has them.
TEST(HilRun, RefusedRealTimeSchedulingIsReportedAndTheRunGoesOn) {
  const std::vector<std::string> unprivileged{"setpriv", "--bounding-set=-sys_nice,-ipc_lock",
                                              "--inh-caps=-sys_nice,-ipc_lock", "prlimit", "--rtprio=0:0",
                                              "--memlock=65536:65536"};
  const RunResult r = hil_run("spider4-realtime-standby.yaml", kAnyDomain, "rt-refused", {}, unprivileged);
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  const json& sched = r.summary["scheduling"];
  EXPECT_EQ(sched["fifo_priority"], 0) << sched.dump(1);
  EXPECT_EQ(sched["memory_locked"], false) << sched.dump(1);
  ASSERT_EQ(sched["refused"].size(), 2U) << sched.dump(1);
  EXPECT_EQ(sched["refused"][0].get<std::string>().rfind("SCHED_FIFO priority 20: Operation not permitted", 0), 0U)
      << sched.dump(1);
  EXPECT_EQ(sched["refused"][1].get<std::string>().rfind("memory lock: ", 0), 0U) << sched.dump(1);
  EXPECT_NE(r.output.find("real-time scheduling of the run's processes: normal scheduling; refused: SCHED_FIFO"),
            std::string::npos)
      << r.output;
  // Nothing real-time was asked of the processes (their logs would report a refusal otherwise).
  std::ifstream plant_log(r.out / "logs" / "plant.log");
  const std::string plant_text((std::istreambuf_iterator<char>(plant_log)), std::istreambuf_iterator<char>());
  EXPECT_EQ(plant_text.find("SCHED_FIFO"), std::string::npos) << plant_text;
  EXPECT_EQ(r.summary["samples"], r.summary["expected_samples"]) << r.output;
}

// Ctrl-C in the launcher's terminal: every process of the run ends, and what was recorded so far
// is kept (summary.json says the run was interrupted, signals.csv holds the steps made).
TEST(HilRun, CtrlCStopsEveryProcessAndKeepsTheResultsSoFar) {
  const std::string name = "hil-e2e-ctrl-c-" + std::to_string(::getpid());
  const std::string mine = "pgrep -f '[-]-run-id " + name + "[.]' > /dev/null";
  const RunResult r = hil_run("spider4-long.yaml", kAnyDomain, "ctrl-c", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    ASSERT_EQ(std::system(mine.c_str()), 0) << "no process of the run found";
    launcher.signal(SIGINT);
  });
  EXPECT_EQ(r.status, 5) << r.output;  // interrupted (run_outcome.hpp)
  EXPECT_EQ(r.summary["outcome"], "interrupted");
  EXPECT_EQ(std::system(mine.c_str()), 256) << "a process of the run outlived its launcher";
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_FALSE(r.summary["ok"].get<bool>());
  EXPECT_EQ(r.summary["failure"], "interrupted");
  const auto samples = r.summary["samples"].get<std::uint64_t>();
  EXPECT_GT(samples, 0U);
  EXPECT_LT(samples, r.summary["expected_samples"].get<std::uint64_t>());
  // The record holds the steps made, at most 1 kHz: every third of SPIDER4's 2.5 kHz steps.
  std::ifstream csv(r.out / "signals.csv");
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_GE(rows, samples / 3);
  EXPECT_LE(rows, samples / 3 + 2);
  EXPECT_TRUE(fs::exists(r.out / "report.md"));
}

// `hil swap` and `hil inject` act on a running run from another terminal, through DDS, finding it
// by its name and by its results folder; while it runs, its pinned domain is refused to a second
// run (naming the first), `hil ps` lists it, and a node of another run on its domain is named in
// its summary and left out of its record.
TEST(HilRun, SwapAndInjectFromAnotherTerminal) {
  const int domain = 58;
  const std::string name = "hil-e2e-tools-" + std::to_string(::getpid());
  const std::string run_id_prefix = name + ".";
  std::unique_ptr<supervisor::Subprocess> stranger;
  const RunResult r = hil_run("spider4-tools.yaml", domain, "tools", [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    const fs::path second_out = fs::temp_directory_path() / ("hil-e2e-second-" + std::to_string(::getpid()));
    fs::remove_all(second_out);
    supervisor::Subprocess second({"/bin/sh", "-c",
                                   std::string(HIL_LAUNCH) + " --domain " + std::to_string(domain) + " run " +
                                       (kScenarios / "spider4-short.yaml").string() + " --out " + second_out.string() +
                                       " 2>&1"});
    EXPECT_EQ(second.wait(30s).value_or(-1), 2) << second.transcript();
    EXPECT_NE(second.transcript().find("DDS domain 58 is in use by run '" + name + "'"), std::string::npos)
        << second.transcript();
    EXPECT_FALSE(fs::exists(second_out)) << "a refused run left a results folder";

    supervisor::Subprocess ps({HIL_LAUNCH, "ps"});
    ps.wait(30s);
    EXPECT_NE(ps.transcript().find("58     " + name), std::string::npos) << ps.transcript();

    stranger = std::make_unique<supervisor::Subprocess>(std::vector<std::string>{
        HIL_CONTROLLER, "--robot", "spider4", "--law", "pid", "--name", "ctl-stranger", "--strength", "1", "--domain",
        std::to_string(domain), "--run-id", "another-run.1", "--log-level", "warn"});

    supervisor::Subprocess swap({HIL_LAUNCH, "swap", "--run", name, "--to", "rise_ff_ag"});
    EXPECT_EQ(swap.wait(30s).value_or(-1), 0) << swap.transcript();
    supervisor::Subprocess inject({HIL_LAUNCH, "inject", "--run", (fs::temp_directory_path() / name).string(),
                                   "--force", "0", "0", "300", "--duration", "0.2", "--dds", "cyclonedds"});
    EXPECT_EQ(inject.wait(30s).value_or(-1), 0) << inject.transcript();
    EXPECT_NE(inject.transcript().find("(domain 58)"), std::string::npos) << inject.transcript();
  });
  if (stranger) stranger->signal(SIGKILL);
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_EQ(r.summary["domain"], domain);
  EXPECT_EQ(r.summary["run_id"].get<std::string>().rfind(run_id_prefix, 0), 0U) << r.summary["run_id"];
  ASSERT_EQ(r.summary["foreign_participants"].size(), 1U) << r.summary.dump(1);
  EXPECT_EQ(r.summary["foreign_participants"][0]["node"], "ctl-stranger");
  EXPECT_EQ(r.summary["foreign_participants"][0]["run_id"], "another-run.1");
  EXPECT_FALSE(r.summary["nodes"].contains("ctl-stranger"));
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

// Runs started side by side each get a domain of their own and give exactly the numbers of a
// run alone: the same summary and the same record (apart from what the wall clock decides), with
// a scheduled swap between two laws on two vendors and the diagnostics of the law that was applied.
TEST(HilRun, ThreeRunsAtOnceGiveTheNumbersOfALoneRun) {
  StartedRun lone_start = start_run("spider4-swap.yaml", kAnyDomain, "lone");
  const RunResult lone = finish_run(lone_start);
  ASSERT_EQ(lone.status, 0) << lone.output;
  std::vector<StartedRun> started;
  for (const char* tag : {"side-a", "side-b", "side-c"}) started.push_back(start_run("spider4-swap.yaml", kAnyDomain, tag));
  // While they run, `hil ps` lists all three (each holds its domain from before its processes start).
  for (auto& s : started) ASSERT_TRUE(s.launcher->wait_for_line("on DDS domain", 60s)) << s.launcher->transcript();
  supervisor::Subprocess ps({HIL_LAUNCH, "ps"});
  ps.wait(30s);
  for (auto& s : started) EXPECT_NE(ps.transcript().find(s.out.filename().string()), std::string::npos) << ps.transcript();
  std::vector<RunResult> side;
  for (auto& s : started) side.push_back(finish_run(s));
  std::set<int> domains;
  const json expected = deterministic_part(lone.summary);
  const auto expected_record = deterministic_record(lone);
  for (const auto& r : side) {
    ASSERT_EQ(r.status, 0) << r.output;
    domains.insert(r.summary["domain"].get<int>());
    EXPECT_EQ(deterministic_part(r.summary), expected) << r.summary.dump(1);
    EXPECT_EQ(record_difference(expected_record, deterministic_record(r)), "") << r.out;
    EXPECT_TRUE(r.summary["foreign_participants"].empty()) << r.summary.dump(1);
  }
  EXPECT_EQ(domains.size(), 3U);
  // Each took a CPU for its plant and first owner that no other run's loop held, or none when
  // every CPU was taken (by each other, or by runs of other tests beside them).
  std::set<int> loop_cpus;
  std::size_t placed = 0;
  for (const auto& r : side) {
    for (const int cpu : r.summary["scheduling"]["loop_cpus"]) {
      loop_cpus.insert(cpu);
      ++placed;
    }
  }
  EXPECT_EQ(loop_cpus.size(), placed) << "two runs' loops on one CPU";
  ASSERT_EQ(lone.summary["swaps"].size(), 1U);
  // Both laws' rows carry diagnostics: all but the first row (before any command was applied).
  EXPECT_EQ(rows_with_diagnostics(lone.out) + 1, expected_record.size() - 1);
}

TEST(HilRun, TwoArrowRecordsWithASwapAreEqual) {
  std::vector<StartedRun> started;
  for (const char* tag : {"arrow-a", "arrow-b"}) started.push_back(start_run("arrow-swap.yaml", kAnyDomain, tag));
  const RunResult a = finish_run(started[0]);
  const RunResult b = finish_run(started[1]);
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_NE(a.summary["domain"], b.summary["domain"]);
  EXPECT_EQ(deterministic_part(a.summary), deterministic_part(b.summary));
  const auto record = deterministic_record(a);
  EXPECT_EQ(record_difference(record, deterministic_record(b)), "");
  ASSERT_EQ(a.summary["swaps"].size(), 1U);
  EXPECT_EQ(rows_with_diagnostics(a.out) + 1, record.size() - 1);
  // `hil compare` puts both runs in one table, with the figures of their summaries.
  supervisor::Subprocess compare({HIL_LAUNCH, "compare", a.out.string(), b.out.string()});
  ASSERT_EQ(compare.wait(30s).value_or(-1), 0) << compare.transcript();
  for (const RunResult* r : {&a, &b}) {
    char figures[128];
    std::snprintf(figures, sizeof figures, "%12.3f %12.3f %12.6g %12.6g",
                  r->summary["rmse_cartesian_m"].get<double>() * 1e6, r->summary["mse_cartesian_m"].get<double>() * 1e6,
                  r->summary["rmse_joint"].get<double>(), r->summary["mse_joint"].get<double>());
    const std::string line = r->out.filename().string();
    const auto at = compare.transcript().find(line);
    ASSERT_NE(at, std::string::npos) << compare.transcript();
    const std::string row = compare.transcript().substr(at, compare.transcript().find('\n', at) - at);
    EXPECT_NE(row.find(figures), std::string::npos) << row << "\nexpected " << figures;
    EXPECT_NE(row.find("arrow"), std::string::npos) << row;
  }
}

// Runs a tool until the supervisor confirms it (a controller that just joined needs a moment
// before it tracks as a standby and may be swapped to); returns the last transcript.
std::string until_done(const std::vector<std::string>& argv, std::chrono::seconds within) {
  const auto end = std::chrono::steady_clock::now() + within;
  std::string last;
  while (std::chrono::steady_clock::now() < end) {
    supervisor::Subprocess tool({"/bin/sh", "-c", [&] {
                                   std::string line;
                                   for (const auto& a : argv) line += "'" + a + "' ";
                                   return line + "2>&1";
                                 }()});
    const int status = tool.wait(30s).value_or(-1);
    last = tool.transcript();
    if (status == 0) return last;
    std::this_thread::sleep_for(300ms);
  }
  ADD_FAILURE() << "not confirmed within " << within.count() << " s: " << last;
  return last;
}

// A controller binary the scenario does not name joins the running run (`hil node --run`), tracks
// as a hot standby, takes the plant over bumplessly on `hil swap`, and the one it replaced is
// retired; retiring the owner is refused unless forced, saying who would take over, and forced,
// the strongest one left takes over without a late step or a safe stop.
// `sets`: edits of spider4-tools (its processes on Fast DDS, ctl-rise on Cyclone DDS).
void late_joiner_takes_over(const std::string& vendor, const std::string& tag, const std::vector<std::string>& sets = {}) {
  const std::string name = "hil-e2e-" + tag + "-" + std::to_string(::getpid());
  std::unique_ptr<supervisor::Subprocess> joiner;
  const RunResult r = hil_run("spider4-tools.yaml", kAnyDomain, tag, [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    joiner = std::make_unique<supervisor::Subprocess>(std::vector<std::string>{
        HIL_LAUNCH, "node", "--run", name, "controller", "--law", "rise_ff", "--name", "ctl-new", "--strength", "5",
        "--dds", vendor, "--log-level", "warn"});
    const std::string swapped = until_done({HIL_LAUNCH, "swap", "--run", name, "--to", "ctl-new"}, 60s);
    EXPECT_NE(swapped.find("done: swap to ctl-new"), std::string::npos) << swapped;
    // The old owner is a standby now: it may go. The new owner may not, unless forced.
    const std::string retired = until_done({HIL_LAUNCH, "retire", "--run", name, "ctl-pid"}, 30s);
    EXPECT_NE(retired.find("done: retire ctl-pid"), std::string::npos) << retired;
    supervisor::Subprocess refused({"/bin/sh", "-c", std::string(HIL_LAUNCH) + " retire --run " + name + " ctl-new 2>&1"});
    EXPECT_EQ(refused.wait(30s).value_or(-1), 1) << refused.transcript();
    EXPECT_NE(refused.transcript().find("refused: ctl-new owns the plant; retire it with --force (then ctl-rise takes over)"),
              std::string::npos)
        << refused.transcript();
    // Forced: the strongest one left (ctl-rise) takes over, in the same lockstep run.
    std::this_thread::sleep_for(1s);  // the transient of the swap is measured over 0.5 s simulated
    const std::string forced = until_done({HIL_LAUNCH, "retire", "--run", name, "ctl-new", "--force"}, 30s);
    EXPECT_NE(forced.find("done: retire ctl-new; ctl-rise takes over"), std::string::npos) << forced;
  }, {}, sets);
  ASSERT_TRUE(joiner);
  // The joiner left when it was retired, cleanly.
  EXPECT_EQ(joiner->wait(30s).value_or(-1), 0) << joiner->transcript();
  EXPECT_EQ(r.status, 0) << r.output;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  ASSERT_EQ(r.summary["joined_controllers"].size(), 1U) << r.summary.dump(1);
  EXPECT_EQ(r.summary["joined_controllers"][0]["name"], "ctl-new");
  EXPECT_EQ(r.summary["joined_controllers"][0]["law"], "rise_ff");
  EXPECT_EQ(r.summary["joined_controllers"][0]["vendor"], vendor);
  EXPECT_TRUE(r.summary["foreign_participants"].empty()) << r.summary.dump(1);
  // The swap to the joiner, then the forced retirement's hand-over to the strongest one left.
  ASSERT_EQ(r.summary["swaps"].size(), 2U) << r.summary.dump(1);
  EXPECT_EQ(r.summary["swaps"][0]["to"], "ctl-new");
  EXPECT_EQ(r.summary["swaps"][1]["from"], "ctl-new");
  EXPECT_EQ(r.summary["swaps"][1]["to"], "ctl-rise");
  for (const json& sw : r.summary["swaps"]) {
    EXPECT_TRUE(sw["requested"].get<bool>());
    ASSERT_FALSE(sw["effective_time_s"].is_null()) << sw.dump();
    // Bumpless: the hot standby was tracking; the error after the hand-over stays within the error
    // before it plus 10 µm (as for the scenario's own controllers), and no step was late.
    EXPECT_LT(sw["peak_cartesian_error_m"].get<double>(), sw["peak_cartesian_error_before_m"].get<double>() + 1e-5)
        << sw.dump();
  }
  EXPECT_EQ(r.summary["late_commands"], 0);
  EXPECT_EQ(r.summary["safe_stops"], 0);
  bool retired = false;
  for (const auto& e : r.summary["observed_events"]) {
    if (e["event"] == "retire ctl-pid") retired = true;
  }
  EXPECT_TRUE(retired) << r.summary["observed_events"].dump(1);
  bool owner_changed = false;
  for (const auto& e : r.summary["events"]) {
    if (e["event"].get<std::string>().find("-> ctl-new") != std::string::npos) owner_changed = true;
  }
  EXPECT_TRUE(owner_changed) << r.summary["events"].dump(1);
  bool successor = false;
  for (const auto& e : r.summary["events"]) {
    if (e["event"] == "owner ctl-new -> ctl-rise") successor = true;
  }
  EXPECT_TRUE(successor) << r.summary["events"].dump(1);
}

TEST(HilRun, ALateCycloneControllerJoinsTakesOverAndTheOldOneRetires) { late_joiner_takes_over("cyclonedds", "join-cyclone"); }
TEST(HilRun, ALateFastDdsControllerJoinsTakesOverAndTheOldOneRetires) { late_joiner_takes_over("fastdds", "join-fast"); }
TEST(HilRun, ALateControllerJoinsARunAllOnCycloneDdsTakesOverAndTheOldOneRetires) {
  late_joiner_takes_over("cyclonedds", "join-all-cyclone",
                         {"plant.dds=cyclonedds", "vendors.planner=cyclonedds", "vendors.supervisor=cyclonedds",
                          "controllers.0.dds=cyclonedds"});
}

// A file's whole text ("" while it does not exist).
std::string file_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A PID FF controller the scenario does not name, joining run `run` as ctl-new (`hil node --run`),
// its log in `log`.
std::unique_ptr<supervisor::Subprocess> start_joiner(const std::string& run, const std::string& vendor,
                                                     const fs::path& log) {
  supervisor::Subprocess::Options o;
  o.stderr_file = log.string();
  return std::make_unique<supervisor::Subprocess>(
      std::vector<std::string>{HIL_LAUNCH, "node", "--run", run, "controller", "--law", "pid_ff", "--name", "ctl-new",
                               "--strength", "5", "--dds", vendor, "--log-level", "info"},
      o);
}

// The same in real time, a user's flow from another terminal: SPIDER4 at 2.5 kHz, PID FF owning
// the plant and PID its hot standby; a PID FF binary the scenario does not name joins
// (`hil node --run`), is swapped in, swapped out again, retired, and the run is stopped
// (`hil stop`). The plant's owner changes at the two swaps and nowhere else; the joiner got the
// run's real-time scheduling once it tracked, and left cleanly when retired.
// Each vendor, and mixed (the joiner on Cyclone DDS in a Fast DDS run).
void late_joiner_swapped_in_and_out_in_real_time(const std::string& run_vendor, const std::string& joiner_vendor,
                                                 const std::string& tag) {
  const std::string name = "hil-e2e-" + tag + "-" + std::to_string(::getpid());
  const fs::path scenario = fs::temp_directory_path() / (name + ".yaml");
  {
    std::ofstream f(scenario);
    f << "name: " << tag << "\nrobot: spider4\nprogram: " << (kScenarios.parent_path() / "programs" / "spider4-short.gcode").string()
      << "\nfeed_mm_min: 1200\ntiming: realtime\nseed: 1\nduration_s: 60\ncontrollers:\n"
      << "  - {name: ctl-ff, law: pid_ff, strength: 20, dds: " << run_vendor << "}\n"
      << "  - {name: ctl-pid, law: pid, strength: 10, dds: " << run_vendor << "}\n"
      << "vendors: {planner: " << run_vendor << ", supervisor: " << run_vendor << "}\n"
      << "plant: {dds: " << run_vendor << ", watchdog_periods: 250}\n"
      // Measured, not judged: the subject is ownership, on a shared 2-core machine.
      << "verdict: {max_late_share: 1.0, max_plant_stall_ms: 1000}\n";
  }
  std::unique_ptr<supervisor::Subprocess> joiner;
  const fs::path joiner_log = fs::temp_directory_path() / (name + "-ctl-new.log");
  const auto joiner_said = [&] { return file_text(joiner_log); };
  const RunResult r = hil_run(scenario.string(), kAnyDomain, tag, [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    joiner = start_joiner(name, joiner_vendor, joiner_log);
    // On this machine the joiner tracked 1-3.5 s after its start, and a tool took 0.4-2.6 s.
    const std::string in = until_done({HIL_LAUNCH, "swap", "--run", name, "--to", "ctl-new"}, 60s);
    EXPECT_NE(in.find("done: swap to ctl-new"), std::string::npos) << in;
    std::this_thread::sleep_for(1s);  // the swap's transient is measured over 0.5 s simulated
    const std::string out = until_done({HIL_LAUNCH, "swap", "--run", name, "--to", "ctl-ff"}, 30s);
    EXPECT_NE(out.find("done: swap to ctl-ff"), std::string::npos) << out;
    std::this_thread::sleep_for(1s);
    const std::string retired = until_done({HIL_LAUNCH, "retire", "--run", name, "ctl-new"}, 30s);
    EXPECT_NE(retired.find("done: retire ctl-new"), std::string::npos) << retired;
    EXPECT_EQ(joiner->wait(30s).value_or(-1), 0) << joiner_said();
    (void)until_done({HIL_LAUNCH, "stop", "--run", name}, 30s);
  });
  fs::remove(scenario);
  ASSERT_TRUE(joiner);
  if (joiner->running()) joiner->signal(SIGKILL);
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  EXPECT_EQ(r.status, 5) << "stopped by hil stop: interrupted\n" << r.output;
  ASSERT_EQ(r.summary["joined_controllers"].size(), 1U) << r.summary.dump(1);
  EXPECT_EQ(r.summary["joined_controllers"][0]["name"], "ctl-new");
  EXPECT_EQ(r.summary["joined_controllers"][0]["vendor"], joiner_vendor);
  EXPECT_TRUE(r.summary["foreign_participants"].empty()) << r.summary.dump(1);
  // The run's scheduling, taken by the joiner once it tracked (for every thread: its middleware's
  // receive threads deliver its joint states).
  const json& sched = r.summary["scheduling"];
  const std::string said = joiner_said();
  fs::remove(joiner_log);
  if (sched["fifo_priority"].get<int>() > 0) {
    const std::string prio = std::to_string(sched["fifo_priority"].get<int>());
    EXPECT_NE(said.find("hil node: SCHED_FIFO priority " + prio), std::string::npos) << said;
    const auto taken = said.find("real-time scheduling: SCHED_FIFO priority " + prio + " granted for the process's");
    EXPECT_NE(taken, std::string::npos) << said;
    EXPECT_LT(said.find("hot standby: the plant applies 'ctl-ff'"), taken) << "taken once it tracked\n" << said;
  }
  ASSERT_EQ(r.summary["swaps"].size(), 2U) << r.summary.dump(1);
  EXPECT_EQ(r.summary["swaps"][0]["from"], "ctl-ff");
  EXPECT_EQ(r.summary["swaps"][0]["to"], "ctl-new");
  EXPECT_EQ(r.summary["swaps"][1]["from"], "ctl-new");
  EXPECT_EQ(r.summary["swaps"][1]["to"], "ctl-ff");
  // The owner changes at the swaps. As in RealTimeOwnershipChangesOnlyAtTheSwap, a stall of the
  // owner longer than its 50 ms lease is a legitimate change on this shared machine: 2 allowed.
  std::vector<std::pair<std::string, double>> owner_events;
  for (const json& e : r.summary["events"]) {
    const std::string what = e["event"].get<std::string>();
    if (what.rfind("owner ", 0) == 0) owner_events.emplace_back(what, e["time_s"].get<double>());
  }
  EXPECT_LE(r.summary["unrequested_owner_changes"].get<int>(), 2) << r.summary["events"].dump(1);
  const auto changed_at = [&](const std::string& event, const json& swap) {
    for (const auto& [what, t] : owner_events) {
      if (what == event && !swap["effective_time_s"].is_null() && t == swap["effective_time_s"].get<double>()) return true;
    }
    return false;
  };
  for (const json& sw : r.summary["swaps"]) {
    EXPECT_TRUE(sw["requested"].get<bool>()) << sw.dump();
    ASSERT_FALSE(sw["effective_time_s"].is_null()) << sw.dump();
    EXPECT_TRUE(changed_at("owner " + sw["from"].get<std::string>() + " -> " + sw["to"].get<std::string>(), sw))
        << sw.dump() << "\n" << r.summary["events"].dump(1);
  }
  const double late_share = r.summary["late_share"].get<double>();
  std::printf("%s: joined at t = %.2f s, swaps at t = %.3f and %.3f s; peak error %.1f um after the swap in (%.1f before), "
              "%.1f um after the swap out (%.1f before); %d unrequested owner change(s), %.0f %% of the steps late\n",
              tag.c_str(), r.summary["joined_controllers"][0]["joined_at_sim_time_s"].get<double>(),
              r.summary["swaps"][0]["effective_time_s"].get<double>(), r.summary["swaps"][1]["effective_time_s"].get<double>(),
              r.summary["swaps"][0]["peak_cartesian_error_m"].get<double>() * 1e6,
              r.summary["swaps"][0]["peak_cartesian_error_before_m"].get<double>() * 1e6,
              r.summary["swaps"][1]["peak_cartesian_error_m"].get<double>() * 1e6,
              r.summary["swaps"][1]["peak_cartesian_error_before_m"].get<double>() * 1e6,
              r.summary["unrequested_owner_changes"].get<int>(), 100 * late_share);
  // Tracking is judged when most answers came in time (RealTimeOwnershipChangesOnlyAtTheSwap).
  if (late_share < 0.2) {
    EXPECT_EQ(r.summary["safe_stops"], 0) << r.output;
    // Bumpless is the lockstep tests' to judge (ALate*: within 10 um, deterministic). In real
    // time on this VM PID FF's error while holding still wanders between about 10 and 200 um with
    // no swap at all (0.5 s peaks of a run without one grew up to 1.5x + 14 um window to window),
    // and in 14 hand-overs of these tests the peak after was 16-220 um against 27-204 um before
    // (at worst 2.9x: 123 against 42 um). The bound only catches a hand-over gone wrong (a cold
    // joiner, the wrong plan): the start-up transient alone peaks at about 450 um.
    for (const json& sw : r.summary["swaps"]) {
      EXPECT_LT(sw["peak_cartesian_error_m"].get<double>(), 3 * sw["peak_cartesian_error_before_m"].get<double>() + 100e-6)
          << sw.dump();
    }
  }
}

// A joiner has no launcher to stop it: the end of the run (here `hil stop`) must reach it over
// the wire. A Cyclone DDS joiner in a Fast DDS run missed the supervisor's one shutdown 2 of 2
// times (2026-12-22) and went on to answer the next run on the same domain; the supervisor now
// says it again until every node that is alive has said it is done.
TEST(HilRun, AJoinerThatIsNotRetiredLeavesWithTheRun) {
  const std::string tag = "join-leaves";
  const std::string name = "hil-e2e-" + tag + "-" + std::to_string(::getpid());
  const fs::path joiner_log = fs::temp_directory_path() / (name + "-ctl-new.log");
  std::unique_ptr<supervisor::Subprocess> joiner;
  const RunResult r = hil_run("spider4-tools.yaml", kAnyDomain, tag, [&](supervisor::Subprocess& launcher) {
    ASSERT_TRUE(launcher.wait_for_line("progress", 120s)) << launcher.transcript();
    joiner = start_joiner(name, "cyclonedds", joiner_log);
    // Stopped once it tracks as a standby.
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (file_text(joiner_log).find("hot standby:") == std::string::npos && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(100ms);
    }
    ASSERT_NE(file_text(joiner_log).find("hot standby:"), std::string::npos) << file_text(joiner_log);
    (void)until_done({HIL_LAUNCH, "stop", "--run", name}, 30s);
  });
  ASSERT_TRUE(joiner);
  const auto left = joiner->wait(15s);
  if (!left) joiner->signal(SIGKILL);
  const std::string said = file_text(joiner_log);
  fs::remove(joiner_log);
  EXPECT_EQ(left.value_or(-1), 0) << "the joiner outlived its run\n" << said;
  EXPECT_NE(said.find("shutdown requested"), std::string::npos) << said;
  ASSERT_FALSE(r.summary.is_null()) << r.output;
  ASSERT_EQ(r.summary["joined_controllers"].size(), 1U) << r.summary.dump(1);
  bool done = false;
  for (const auto& e : r.summary["observed_events"]) {
    if (e["event"] == "ctl-new standby -> done") done = true;
  }
  EXPECT_TRUE(done) << "its record ends DONE\n" << r.summary["observed_events"].dump(1);
}

TEST(HilRun, RealTimeLateFastDdsControllerIsSwappedInAndOut) {
  late_joiner_swapped_in_and_out_in_real_time("fastdds", "fastdds", "rt-join-fast");
}
TEST(HilRun, RealTimeLateCycloneControllerIsSwappedInAndOut) {
  late_joiner_swapped_in_and_out_in_real_time("cyclonedds", "cyclonedds", "rt-join-cyclone");
}
TEST(HilRun, RealTimeLateControllerIsSwappedInAndOutAcrossVendors) {
  late_joiner_swapped_in_and_out_in_real_time("fastdds", "cyclonedds", "rt-join-mixed");
}

// `hil run --set KEY=VALUE` changes the scenario for every process of the run: the supervisor
// (which ends the run at the duration) as the launcher (which configures the plant), and
// summary.json keeps the edits. A key the scenario does not have, or a machine the plant would
// refuse, is refused before anything runs.
TEST(HilRun, SetChangesTheScenarioForEveryProcessAndABadKeyIsRefused) {
  const fs::path out = fs::temp_directory_path() / ("hil-e2e-set-" + std::to_string(::getpid()));
  fs::remove_all(out);
  supervisor::Subprocess bad({"/bin/sh", "-c", std::string(HIL_LAUNCH) + " run " + (kScenarios / "spider4-short.yaml").string() +
                                                   " --set plant.stiffness=3 --out " + out.string() + " 2>&1"});
  EXPECT_EQ(bad.wait(60s).value_or(-1), 2) << bad.transcript();
  EXPECT_NE(bad.transcript().find("stiffness"), std::string::npos) << bad.transcript();
  EXPECT_FALSE(fs::exists(out)) << "a refused run left a results folder";
  // A machine the plant would refuse (an RK4 step its gearheads make unstable), too, naming the key.
  supervisor::Subprocess unstable(
      {"/bin/sh", "-c", std::string(HIL_LAUNCH) + " run " + (kScenarios / "spider4-short.yaml").string() +
                            " --set plant.gearhead_stiffness_nm_per_arcmin=220 --set plant.integrator_substeps=1 --out " +
                            out.string() + " 2>&1"});
  EXPECT_EQ(unstable.wait(60s).value_or(-1), 2) << unstable.transcript();
  EXPECT_NE(unstable.transcript().find("'plant': plant.integrator_substeps (--substeps)"), std::string::npos)
      << unstable.transcript();
  EXPECT_NE(unstable.transcript().find("RK4 is unstable beyond 2.78: give at least"), std::string::npos)
      << unstable.transcript();
  EXPECT_FALSE(fs::exists(out)) << "a refused run left a results folder";

  supervisor::Subprocess run({HIL_LAUNCH, "run", (kScenarios / "spider4-short.yaml").string(), "--set", "duration_s=0.4",
                              "--set", "plant.geometry_offset_m=0.0001", "--out", out.string(), "--log-level", "info"});
  ASSERT_EQ(run.wait(300s).value_or(-1), 0) << run.transcript();
  json summary;
  std::ifstream(out / "summary.json") >> summary;
  ASSERT_FALSE(summary.is_null()) << run.transcript();
  EXPECT_TRUE(summary["ok"].get<bool>()) << summary["verdict"].dump(1);
  EXPECT_EQ(summary["samples"], 1000);  // 0.4 s at 0.4 ms: the supervisor read the edit
  EXPECT_EQ(summary["expected_samples"], 1000);
  EXPECT_EQ(summary["scenario_set"], json({{"duration_s", "0.4"}, {"plant.geometry_offset_m", "0.0001"}}));
  // The plant was started with the edited machine (its log states it).
  std::ifstream plant_log(out / "logs" / "plant.log");
  std::stringstream text;
  text << plant_log.rdbuf();
  EXPECT_NE(text.str().find("geometry σ 0.0001 m"), std::string::npos) << text.str();
  fs::remove_all(out);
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

// A program the planner would refuse (it leaves the workspace) is refused before any process
// starts: status 2, the scenario and the program's line named, no run (no domain taken, no
// results folder, no table of figures).
TEST(HilRun, AProgramOutsideTheWorkspaceIsRefusedBeforeAnythingStarts) {
  const fs::path scenario = fs::temp_directory_path() / ("hil-outside-" + std::to_string(::getpid()) + ".yaml");
  const fs::path out = fs::temp_directory_path() / ("hil-outside-run-" + std::to_string(::getpid()));
  fs::remove_all(out);
  std::ofstream(scenario) << "name: outside\nrobot: spider4\nprogram: "
                          << (kScenarios.parent_path() / "programs/spider4-outside.gcode").string()
                          << "\ncontrollers: [{law: rise_ff_ag}]\n";
  supervisor::Subprocess sh({"/bin/sh", "-c", std::string(HIL_LAUNCH) + " run " + scenario.string() + " --out " +
                                                  out.string() + " 2>&1"});
  std::string text;
  while (auto line = sh.read_line(30s)) text += *line + "\n";
  EXPECT_EQ(sh.wait(30s).value_or(-1), 2) << text;
  EXPECT_NE(text.find(scenario.string() + ": 'program': "), std::string::npos) << text;
  EXPECT_NE(text.find("spider4-outside.gcode:5"), std::string::npos) << text;
  EXPECT_EQ(text.find("DDS domain"), std::string::npos) << "a run was started:\n" << text;
  EXPECT_EQ(text.find("RMSE"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out)) << "a results folder was made";
  fs::remove(scenario);
}

}  // namespace
}  // namespace hil::test
