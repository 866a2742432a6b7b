// The user-facing tools around runs, with real processes: `hil reproduce` (a sets file's runs,
// their figures beside the paper's, and its refusals), supervisor/report.py (report.md and the
// plots of a run folder) and `./hil bench realtime` (deploy/bench_realtime.py).

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "hil/supervisor/subprocess.hpp"

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
const fs::path kScenarios = fs::path(HIL_TEST_SOURCE_DIR) / "scenarios";
const fs::path kSource = HIL_SOURCE_DIR;

struct Launched {
  int status = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A fresh temporary folder for one test.
fs::path scratch(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("hil-tools-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Runs a command to its end, stdout and stderr apart (stderr through a file).
Launched launch(const std::vector<std::string>& argv, const fs::path& stderr_file,
                const std::vector<std::string>& env = {}, std::chrono::seconds timeout = 300s) {
  fs::remove(stderr_file);  // the child appends to it
  supervisor::Subprocess::Options o;
  o.stderr_file = stderr_file.string();
  o.env = env;
  supervisor::Subprocess p(argv, o);
  Launched r;
  r.status = p.wait(timeout).value_or(-1);
  r.out = p.transcript();
  r.err = slurp(stderr_file);
  return r;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(' ');
  const auto b = s.find_last_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& s, const std::string& sep) {
  std::vector<std::string> out;
  for (std::size_t a = 0;;) {
    const std::size_t b = s.find(sep, a);
    out.push_back(s.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) return out;
    a = b + sep.size();
  }
}

// ---------------------------------------------------------------------------------------------
// hil reproduce

// SPIDER4's columns as `hil reproduce` prints them (paper_sets.cpp, reproduce()).
std::string spider4_ours(const json& summary) {
  char b[128];
  std::snprintf(b, sizeof b, "J %.4f deg, C %.4f cm", summary.at("rmse_joint").get<double>() * 180.0 / kPi,
                summary.at("rmse_cartesian_m").get<double>() * 100);
  return b;
}
std::string spider4_paper(const YAML::Node& paper) {
  char b[128];
  if (paper["rmse_cartesian_cm"]) {
    std::snprintf(b, sizeof b, "J %.4f deg, C %.4f cm", paper["rmse_joint_deg"].as<double>(),
                  paper["rmse_cartesian_cm"].as<double>());
  } else {
    std::snprintf(b, sizeof b, "J %.4f deg", paper["rmse_joint_deg"].as<double>());
  }
  return b;
}

struct TableRow {
  std::string run, from_encoders, true_pose, paper;
};

// The rows of the table `hil reproduce` prints after its runs: from the header line to the
// first empty line.
std::vector<TableRow> reproduce_table(const std::string& out) {
  std::vector<TableRow> rows;
  std::istringstream in(out);
  bool in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("run ", 0) == 0 && line.find("| simulated, from the encoders ") != std::string::npos &&
        line.find("| simulated, true pose ") != std::string::npos) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.empty()) break;
    const auto f = split(line, " | ");
    if (f.size() != 4) {
      ADD_FAILURE() << "not a row of 4 columns: '" << line << "'";
      continue;
    }
    rows.push_back({trim(f[0]), trim(f[1]), trim(f[2]), trim(f[3])});
  }
  EXPECT_TRUE(in_table) << "no table header in:\n" << out;
  return rows;
}

// The rows of the criterion-by-criterion table that follows: run, criterion, ours, paper, ratio.
std::vector<std::vector<std::string>> beside_paper_table(const std::string& out) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(out);
  bool in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("run ", 0) == 0 && line.find("| criterion ") != std::string::npos) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.empty()) break;
    auto f = split(line, " | ");
    for (auto& x : f) x = trim(x);
    EXPECT_EQ(f.size(), 5U) << line;
    rows.push_back(std::move(f));
  }
  EXPECT_TRUE(in_table) << "no criterion table in:\n" << out;
  return rows;
}

std::string four_digits(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

TEST(Reproduce, ASetsFileRunsEachRunAndPrintsItsFiguresBesideThePapers) {
  const fs::path tmp = scratch("reproduce");
  const fs::path sets = kScenarios / "tools-sets.yaml";
  const fs::path out = tmp / "results";
  // No --domain: the launcher gives each run a free one.
  const Launched r = launch(
      {HIL_LAUNCH, "reproduce", "tools-pair", "--sets", sets.string(), "--out", out.string(), "--log-level", "warn"},
      tmp / "stderr.txt");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("\nTwo short SPIDER4 runs (test of hil reproduce)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("results in " + out.string()), std::string::npos) << r.out;

  const YAML::Node runs = YAML::LoadFile(sets.string())["tools-pair"]["runs"];
  const std::vector<TableRow> rows = reproduce_table(r.out);
  ASSERT_EQ(rows.size(), runs.size()) << r.out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string stem = fs::path(runs[i]["scenario"].as<std::string>()).stem().string();
    SCOPED_TRACE(stem);
    EXPECT_EQ(rows[i].run, stem);
    const fs::path summary_file = out / stem / "summary.json";
    ASSERT_TRUE(fs::exists(summary_file)) << summary_file;
    const json summary = json::parse(slurp(summary_file));
    EXPECT_TRUE(summary.at("ok").get<bool>()) << summary.dump(2);
    EXPECT_EQ(rows[i].from_encoders, spider4_ours(summary.at("measured_from_encoders")));
    EXPECT_EQ(rows[i].true_pose, spider4_ours(summary));
    EXPECT_EQ(rows[i].paper, spider4_paper(runs[i]["paper"]));  // also: no "(run FAILED)"
  }

  // Criterion by criterion: one row per figure the sets file gives, ours from summary.json
  // (errors from the encoders; RISE's fixed K_s = K_2 = 16455 is Table II's 33; the torques of
  // motors 3-4 are actuators 2 and 3), the paper's as written, the ratio.
  const auto table = beside_paper_table(r.out);
  std::size_t expected_rows = 0;
  for (const auto& run : runs) expected_rows += run["paper"].size();
  ASSERT_EQ(table.size(), expected_rows) << r.out;
  const json rise = json::parse(slurp(out / "tools-spider4-rise" / "summary.json"));
  std::map<std::string, std::vector<std::string>> by_criterion;
  for (const auto& row : table) {
    if (row[0] == "tools-spider4-rise") by_criterion[row[1]] = row;
  }
  ASSERT_EQ(by_criterion.size(), 6U) << r.out;
  const auto& rise_enc = rise.at("measured_from_encoders");
  EXPECT_EQ(by_criterion.at("joint RMSE, eq. 58 (deg)")[2], four_digits(rise_enc.at("rmse_joint").get<double>() * 180.0 / kPi));
  EXPECT_EQ(by_criterion.at("joint MSE, eq. 60 (deg)")[2], four_digits(rise_enc.at("mse_joint").get<double>() * 180.0 / kPi));
  EXPECT_EQ(by_criterion.at("task time (s)")[2], four_digits(rise.at("duration_s").get<double>()));
  EXPECT_EQ(by_criterion.at("task time (s)")[3], "3.5");
  EXPECT_EQ(by_criterion.at("K_s floor, Table II scale")[2], "33");
  EXPECT_EQ(by_criterion.at("K_s floor, Table II scale")[4], "1.00");
  const json& u = rise.at("diagnostics").at("ctl-main").at("command_range");
  const double lo = std::min(u[2]["min"].get<double>(), u[3]["min"].get<double>());
  const double hi = std::max(u[2]["max"].get<double>(), u[3]["max"].get<double>());
  EXPECT_EQ(by_criterion.at("torque, motors 3-4 (N.m)")[2], four_digits(lo) + ".." + four_digits(hi));
  EXPECT_EQ(by_criterion.at("torque, motors 3-4 (N.m)")[3], "-350..-100");
  char ratio[64];
  std::snprintf(ratio, sizeof ratio, "%.2f..%.2f", lo / -350.0, hi / -100.0);
  EXPECT_EQ(by_criterion.at("torque, motors 3-4 (N.m)")[4], ratio);
  // Kept in the set's folder, and drawn in the paper's layout.
  const json kept = json::parse(slurp(out / "beside_paper.json"));
  EXPECT_EQ(kept.at("runs").size(), runs.size());
  EXPECT_EQ(kept.at("gear_ratio"), 22.0);
  const std::string md = slurp(out / "beside_paper.md");
  EXPECT_NE(md.find("| tools-spider4-rise | task time (s) | "), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(out / "paper-joint-errors-free-motion.png")) << md;
  fs::remove_all(tmp);
}

// A study sweeps a scenario key in one process and draws its figures against it, saying where
// the commands reach the motors' peak torque: on the catalogue's gearhead (220 N·m/arcmin, 1 arcmin)
// the paper's RISE gains drive the motors into their limit; a hundred times stiffer they do not.
TEST(Reproduce, AStudyOnTheGearheadsDrawsItsFigureAndSaysWhereTheMotorsSaturate) {
  const fs::path tmp = scratch("reproduce-study");
  const fs::path out = tmp / "results";
  const Launched r = launch({HIL_LAUNCH, "reproduce", "tools-gearhead-study", "--sets",
                             (kScenarios / "tools-sets.yaml").string(), "--out", out.string(), "--log-level", "warn"},
                            tmp / "stderr.txt");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const std::string key = "plant.gearhead_stiffness_nm_per_arcmin";
  std::map<std::string, double> peak;  // swept value -> largest |torque| of motors 1-4
  for (const auto& e : fs::directory_iterator(out)) {
    if (!fs::exists(e.path() / "summary.json")) continue;
    const json s = json::parse(slurp(e.path() / "summary.json"));
    EXPECT_EQ(s.at("scenario_set").at("plant.gearhead_backlash_arcmin"), "1");
    double largest = 0.0;
    for (int i = 0; i < 4; ++i) {
      const json& range = s.at("diagnostics").at("ctl-main").at("command_range")[i];
      largest = std::max({largest, std::abs(range.at("min").get<double>()), range.at("max").get<double>()});
    }
    peak[s.at("scenario_set").at(key).get<std::string>()] = largest;
  }
  ASSERT_EQ(peak.size(), 2U) << r.out;
  EXPECT_EQ(peak.at("220"), 3100.0) << "the soft gearhead did not saturate the motors";
  EXPECT_LT(peak.at("100000"), 1000.0);
  EXPECT_EQ(json::parse(slurp(out / "beside_paper.json")).at("torque_limit_nm"), 3100.0);
  EXPECT_TRUE(fs::exists(out / "against-gearhead_stiffness_nm_per_arcmin.png"));
  const std::string md = slurp(out / "beside_paper.md");
  EXPECT_NE(md.find("RISE at - mm/min commands the motors' peak torque (3100 N·m) at 220\n"), std::string::npos) << md;
  EXPECT_NE(r.out.find("commands the motors' peak torque (3100 N·m) at 220\n"), std::string::npos) << r.out;
  fs::remove_all(tmp);
}

// A set's `set:` changes those keys of every run, in one process (--batch) as over DDS, and
// summary.json says so.
TEST(Reproduce, ASetsSetChangesEveryRunsScenario) {
  const fs::path tmp = scratch("reproduce-set");
  const fs::path out = tmp / "results";
  const Launched r = launch({HIL_LAUNCH, "reproduce", "tools-pair-edited", "--sets", (kScenarios / "tools-sets.yaml").string(),
                             "--out", out.string(), "--batch"},
                            tmp / "stderr.txt");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  std::size_t runs = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    if (!fs::exists(e.path() / "summary.json")) continue;
    ++runs;
    SCOPED_TRACE(e.path().string());
    const json summary = json::parse(slurp(e.path() / "summary.json"));
    EXPECT_EQ(summary.at("samples"), 1000);  // 0.4 s at SPIDER4's 0.4 ms, not the plan's length
    EXPECT_EQ(summary.at("scenario_set"), json({{"duration_s", "0.4"}, {"plant.geometry_offset_m", "0.0001"}}));
  }
  EXPECT_EQ(runs, 2U) << r.out;
  fs::remove_all(tmp);
}

// A sets file the test writes; @SCEN@ stands for the test scenarios' folder (absolute, so the
// file may live anywhere: scenario paths are relative to the sets file).
struct BadSets {
  const char* name;
  const char* text;  // nullptr: no file at all
  const char* set;
  std::vector<std::string> expected;  // in the message, besides the file's path
};

std::string with_scenarios(std::string text) {
  for (std::size_t at; (at = text.find("@SCEN@")) != std::string::npos;) text.replace(at, 6, kScenarios.string());
  return text;
}

TEST(Reproduce, RefusesABadSetsFileBeforeAnyRunNamingFileSetRunAndKey) {
  const std::vector<BadSets> cases{
      {"missing file", nullptr, "s", {"cannot open the sets file"}},
      {"not YAML", "s: {title: [\n", "s", {"not valid YAML"}},
      {"no such set", "other: {title: t, runs: []}\n", "s", {"no set 's'", "sets: other"}},
      {"no title",
       "s:\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.1}}\n",
       "s",
       {"field 's.title'", "missing"}},
      {"no runs", "s: {title: t}\n", "s", {"field 's.runs'", "a list of runs"}},
      {"runs empty", "s: {title: t, runs: []}\n", "s", {"field 's.runs'", "a list of runs"}},
      {"unknown set key", "s: {title: t, run: []}\n", "s", {"field 's.run'", "unknown key"}},
      {"set not a mapping",
       "s:\n  title: t\n  set: 3\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.1}}\n",
       "s",
       {"field 's.set'", "a mapping of scenario keys"}},
      {"set names no scenario key",
       "s:\n  title: t\n  set: {plant.stiffness: 3}\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.1}}\n",
       "s",
       {"field 's.runs[0].scenario'", "stiffness"}},
      {"no scenario",
       "s:\n  title: t\n  runs:\n    - {paper: {rmse_joint_deg: 0.1}}\n",
       "s",
       {"field 's.runs[0].scenario'", "missing"}},
      {"missing scenario file",
       "s:\n  title: t\n  runs:\n    - {scenario: nowhere.yaml, paper: {rmse_joint_deg: 0.1}}\n",
       "s",
       {"field 's.runs[0].scenario'", "nowhere.yaml"}},
      {"no paper",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.1}}\n"
       "    - {scenario: @SCEN@/tools-spider4-rise.yaml}\n",
       "s",
       {":5: field 's.runs[1].paper'", "missing", "rmse_joint_deg"}},
      {"spider4 figure missing",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_cartesian_cm: 0.1}}\n",
       "s",
       {"field 's.runs[0].paper.rmse_joint_deg'", "missing", "tools-spider4-pid-ff, spider4"}},
      {"arrow figure missing",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/arrow-short.yaml, paper: {rmse_cartesian_m: 1e-6, "
       "rmse_joint_m: 1e-6}}\n",
       "s",
       {"field 's.runs[0].paper.rmse_rotational_deg'", "missing", "arrow-short, arrow"}},
      {"figure not a number",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: abc}}\n",
       "s",
       {":4: field 's.runs[0].paper.rmse_joint_deg'", "expected a number, got 'abc'"}},
      {"unknown figure",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-pid-ff.yaml, paper: {rmse_joint_deg: 0.1, "
       "rmse_cartesian_mm: 1}}\n",
       "s",
       {":4: field 's.runs[0].paper.rmse_cartesian_mm'", "unknown key"}},
      {"range figure not two numbers",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-rise.yaml, paper: {rmse_joint_deg: 0.1, "
       "torque_motors_1_2_nm: 270}}\n",
       "s",
       {":4: field 's.runs[0].paper.torque_motors_1_2_nm'", "a list of 2 numbers"}},
      {"range figure backwards",
       "s:\n  title: t\n  runs:\n    - {scenario: @SCEN@/tools-spider4-rise.yaml, paper: {rmse_joint_deg: 0.1, "
       "torque_motors_3_4_nm: [-100, -350]}}\n",
       "s",
       {":4: field 's.runs[0].paper.torque_motors_3_4_nm'", "low <= high"}},
      {"sweep not a list",
       "s:\n  title: t\n  sweep: {plant.geometry_offset_m: 3}\n  runs:\n    - {scenario: @SCEN@/tools-spider4-rise.yaml}\n",
       "s",
       {":3: field 's.sweep.plant.geometry_offset_m'", "a list of values"}},
      {"sweep names no scenario key",
       "s:\n  title: t\n  sweep: {plant.stiffness: [1, 2]}\n  runs:\n    - {scenario: @SCEN@/tools-spider4-rise.yaml}\n",
       "s",
       {"field 's.runs[0].scenario'", "stiffness"}},
  };
  const fs::path tmp = scratch("refusals");
  int i = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = tmp / ("tools-bad-" + std::to_string(++i) + ".yaml");
    if (c.text != nullptr) std::ofstream(file) << with_scenarios(c.text);
    const fs::path out = tmp / ("out-" + std::to_string(i));
    const Launched r = launch({HIL_LAUNCH, "reproduce", c.set, "--sets", file.string(), "--out", out.string()},
                              tmp / "stderr.txt", {}, 60s);
    EXPECT_EQ(r.status, 2) << r.out << r.err;
    EXPECT_EQ(r.err.rfind("hil reproduce: " + file.string(), 0), 0u) << r.err;
    for (const auto& e : c.expected) EXPECT_NE(r.err.find(e), std::string::npos) << "'" << e << "' not in: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
    EXPECT_EQ(r.out.find("hil run:"), std::string::npos) << "a run started:\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << "a results folder was made";
  }
  fs::remove_all(tmp);
}

// The shipped sets pass those checks: each starts its first run (which Ctrl-C then stops, and
// with it the set). A study (`sweep:`) runs in one process, its first runs side by side.
TEST(Reproduce, TheShippedSetsPassTheChecksAndCtrlCStopsTheWholeSet) {
  const fs::path tmp = scratch("shipped");
  const YAML::Node sets = YAML::LoadFile((kSource / "supervisor" / "scenarios" / "papers" / "sets.yaml").string());
  for (const auto& kv : sets) {
    const std::string name = kv.first.as<std::string>();
    SCOPED_TRACE(name);
    const fs::path out = tmp / name;
    const bool study = static_cast<bool>(kv.second["sweep"]);
    std::size_t runs = kv.second["runs"].size();
    if (study) {
      for (const auto& sweep : kv.second["sweep"]) runs *= sweep.second.size();
    }
    supervisor::Subprocess::Options o;
    o.stderr_file = (tmp / (name + ".err")).string();
    supervisor::Subprocess p({HIL_LAUNCH, "reproduce", name, "--out", out.string(), "--log-level", "warn"}, o);
    const auto first = fs::path(kv.second["runs"][0]["scenario"].as<std::string>()).stem().string();
    const auto started =
        p.wait_for_line(study ? "hil batch: " + std::to_string(runs) + " run(s)" : "hil run: " + first, 120s);
    EXPECT_TRUE(started) << p.transcript() << slurp(o.stderr_file);
    if (study) std::this_thread::sleep_for(1s);  // its first runs under way
    p.signal(SIGINT);
    const int status = p.wait(120s).value_or(-1);
    const std::string err = slurp(o.stderr_file);
    EXPECT_NE(status, -1) << "still running after Ctrl-C";
    EXPECT_NE(status, 2) << p.transcript() << err;
    if (runs > 1) {
      EXPECT_EQ(status, 1) << p.transcript() << err;
      EXPECT_NE(err.find("hil reproduce: interrupted after "), std::string::npos) << err;
      EXPECT_NE(err.find(" of " + std::to_string(runs) + " runs"), std::string::npos) << err;
    }
    // Only the first runs' folders: the others never started (beside them, the set's comparison
    // of what did run).
    std::set<std::string> folders;
    for (const auto& e : fs::directory_iterator(out)) {
      if (e.is_directory()) folders.insert(e.path().filename().string());
    }
    EXPECT_TRUE(fs::exists(out / "beside_paper.json"));
    if (study) {
      EXPECT_GE(folders.size(), 1U);
      EXPECT_LE(folders.size(), std::max(1U, std::thread::hardware_concurrency()));  // hil batch's jobs
      for (const auto& f : folders) EXPECT_EQ(f.rfind(first, 0), 0U) << f;
    } else {
      EXPECT_EQ(folders, std::set<std::string>{first});
    }
  }
  fs::remove_all(tmp);
}

// ---------------------------------------------------------------------------------------------
// supervisor/report.py

std::string fmt(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// Value column `column` (1: the first after the label) of report.md's table row whose first
// column is `label`.
std::string table_cell(const std::string& report, const std::string& label, int column = 1) {
  const std::string key = "| " + label + " | ";
  const auto at = report.find(key);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no row '" << label << "' in report.md";
    return "";
  }
  auto from = at + key.size();
  for (int c = 1; c < column; ++c) from = report.find(" | ", from) + 3;
  return report.substr(from, report.find(" |", from) - from);
}

std::string report_line(const std::string& report, const std::string& prefix) {
  std::istringstream in(report);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) return line;
  }
  ADD_FAILURE() << "no line starting '" << prefix << "' in report.md";
  return "";
}

// Signature, then IHDR first with a nonzero width and height (big-endian).
void expect_png(const fs::path& p) {
  const std::string b = slurp(p);
  ASSERT_GE(b.size(), 24u) << p;
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
  EXPECT_EQ(b.substr(12, 4), "IHDR") << p;
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(b[at + k]);
    return v;
  };
  EXPECT_GT(be32(16), 0u) << p << " width";
  EXPECT_GT(be32(20), 0u) << p << " height";
}

TEST(Report, ReportMdStatesTheSummarysFiguresAndItsPlotsAreImagesAndItIsReproducible) {
  const fs::path tmp = scratch("report");
  const fs::path out = tmp / "tools-report";
  const Launched r = launch({HIL_LAUNCH, "run", (kScenarios / "tools-spider4-pid-ff.yaml").string(), "--out",
                             out.string(), "--log-level", "warn"},
                            tmp / "stderr.txt");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  ASSERT_TRUE(fs::exists(out / "report.md")) << r.err;  // hil run made it
  const std::string report = slurp(out / "report.md");
  const json s = json::parse(slurp(out / "summary.json"));
  ASSERT_EQ(s.at("robot"), "spider4");

  EXPECT_EQ(report_line(report, "# HIL run: "), "# HIL run: tools-report");
  EXPECT_EQ(report_line(report, "- Result: "),
            std::string("- Result: **") + (s.at("ok").get<bool>() ? "ok" : "FAILED") + "** ");
  EXPECT_EQ(report_line(report, "- Samples: "), "- Samples: " + std::to_string(s.at("samples").get<long>()) + " of " +
                                                    std::to_string(s.at("expected_samples").get<long>()) +
                                                    "; simulated " + fmt("%.3f", s.at("duration_s").get<double>()) +
                                                    " s in " + fmt("%.1f", s.at("wall_time_s").get<double>()) +
                                                    " s wall");
  EXPECT_EQ(report_line(report, "- Timing: ")
                .rfind("- Timing: " + s.at("timing").get<std::string>() + "; seed " +
                           std::to_string(s.at("seed").get<long>()) + "; vendors: ",
                       0),
            0u);
  {
    const std::string line = report_line(report, "- Timing: ");
    EXPECT_EQ(json::parse(line.substr(line.find("vendors: ") + 9)), s.at("vendors")) << line;
  }
  EXPECT_EQ(report_line(report, "- Run id: "), "- Run id: `" + s.at("run_id").get<std::string>() + "` on DDS domain " +
                                                   std::to_string(s.at("domain").get<int>()));
  const json& c = s.at("controllers").at(0);
  EXPECT_EQ(report_line(report, "- Controllers: "), "- Controllers: " + c.at("name").get<std::string>() + " (" +
                                                        c.at("law").get<std::string>() + ", strength " +
                                                        std::to_string(c.at("strength").get<int>()) + ", " +
                                                        c.at("dds").get<std::string>() + ")");

  // The tracking table: the papers' way (from the encoders) in column 1, the true pose in 2.
  for (const auto& [column, source] : {std::pair<int, const json*>{1, &s.at("measured_from_encoders")}, {2, &s}}) {
    SCOPED_TRACE(column == 1 ? "from the encoders" : "true pose");
    const auto d = [&](const char* k) { return source->at(k).get<double>(); };
    EXPECT_EQ(table_cell(report, "RMSE Cartesian (ARROW eq. 55, SPIDER4 eq. 57)", column),
              fmt("%.3f", d("rmse_cartesian_m") * 1e6) + " µm");
    EXPECT_EQ(table_cell(report, "MSE Cartesian (SPIDER4 eq. 59)", column),
              fmt("%.3f", d("mse_cartesian_m") * 1e6) + " µm");
    EXPECT_EQ(table_cell(report, "RMSE joint (ARROW eq. 57, SPIDER4 eq. 58)", column),
              fmt("%.6g", d("rmse_joint")) + " rad");
    EXPECT_EQ(table_cell(report, "MSE joint (SPIDER4 eq. 60)", column), fmt("%.6g", d("mse_joint")) + " rad");
    EXPECT_EQ(table_cell(report, "max Cartesian error", column),
              fmt("%.3f", d("max_cartesian_error_m") * 1e6) + " µm");
  }
  const json& lat = s.at("latency_us");
  EXPECT_EQ(table_cell(report, "command round trip p50 / p99 / p99.9 / max"),
            fmt("%.1f", lat.at("p50").get<double>()) + " / " + fmt("%.1f", lat.at("p99").get<double>()) + " / " +
                fmt("%.1f", lat.at("p999").get<double>()) + " / " + fmt("%.1f", lat.at("max").get<double>()) + " µs");
  for (const auto& [label, key] :
       std::vector<std::pair<std::string, std::string>>{{"deadline misses (all nodes)", "deadline_misses"},
                                                        {"late commands", "late_commands"},
                                                        {"rejected commands", "rejected_commands"},
                                                        {"saturated steps", "saturation_count"},
                                                        {"safe stops", "safe_stops"},
                                                        {"milling wrench segments", "milling_segments"}}) {
    EXPECT_EQ(table_cell(report, label), s.at(key).dump()) << label;
  }

  // Every plot the report shows is a PNG the script wrote, and it wrote no other.
  std::set<std::string> shown, written;
  const std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
  for (std::sregex_iterator m(report.begin(), report.end(), image), end; m != end; ++m) shown.insert((*m)[1]);
  for (const auto& e : fs::directory_iterator(out)) {
    if (e.path().extension() == ".png") written.insert(e.path().filename().string());
  }
  EXPECT_EQ(shown, written);
  for (const char* must :
       {"tracking_errors.png", "commands.png", "contact_forces.png", "adaptive_gains.png", "latency_histogram.png"}) {
    EXPECT_TRUE(written.count(must)) << must;
  }
  for (const auto& png : written) expect_png(out / png);

  // Again on the same folder: the same report.md and plots, byte for byte (matplotlib's Agg PNGs
  // carry no time stamp).
  std::map<std::string, std::string> pngs;
  for (const auto& png : written) pngs[png] = slurp(out / png);
  const Launched again = launch({"/usr/bin/python3", (kSource / "supervisor" / "report.py").string(), out.string()},
                                tmp / "report-stderr.txt", {}, 120s);
  ASSERT_EQ(again.status, 0) << again.out << again.err;
  EXPECT_EQ(slurp(out / "report.md"), report);
  for (const auto& [png, bytes] : pngs) EXPECT_TRUE(slurp(out / png) == bytes) << png << " differs";
  fs::remove_all(tmp);
}

// ---------------------------------------------------------------------------------------------
// ./hil bench realtime (real time: runs alone, RUN_SERIAL through the `*RealTime*` filter)

TEST(BenchRealTime, OneSpider4CaseWritesItsRunsFiguresToBenchJsonAndBenchMd) {
  const fs::path tmp = scratch("bench");
  const fs::path out = tmp / "bench";
  const Launched r = launch({"/usr/bin/python3", (kSource / "deploy" / "bench_realtime.py").string(), "realtime",
                             "--duration", "1", "--robots", "spider4", "--pairings", "cyclonedds", "--placements",
                             "one-host", "--scheduling", "other", "--out", out.string(), "--domain", "59"},
                            tmp / "stderr.txt", {std::string("HIL_BUILD_DIR=") + HIL_BUILD_DIR}, 300s);
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  ASSERT_TRUE(fs::exists(out / "bench.json"));
  ASSERT_TRUE(fs::exists(out / "bench.md"));
  const json bench = json::parse(slurp(out / "bench.json"));
  ASSERT_EQ(bench.size(), 1u) << bench.dump(2);
  const json& b = bench[0];
  const json s = json::parse(slurp(out / "spider4-cyclonedds-one-host-other" / "run" / "summary.json"));

  EXPECT_EQ(b.at("robot"), "spider4");
  EXPECT_EQ(b.at("rate_hz"), 2500);
  EXPECT_EQ(b.at("plant_vendor"), "cyclonedds");
  EXPECT_EQ(b.at("controller_vendor"), "cyclonedds");
  EXPECT_EQ(b.at("placement"), "one-host");
  EXPECT_EQ(b.at("run_status"), 0);
  EXPECT_EQ(b.at("scheduling"), s.at("scheduling"));
  EXPECT_EQ(b.at("steps"), s.at("samples"));
  EXPECT_EQ(b.at("expected_steps"), s.at("expected_samples"));
  EXPECT_EQ(b.at("wall_s"), s.at("wall_time_s"));
  EXPECT_EQ(b.at("late_commands"), s.at("late_commands"));
  EXPECT_EQ(b.at("safe_stops"), s.at("safe_stops"));
  EXPECT_EQ(b.at("deadline_misses"), s.at("deadline_misses"));
  for (const char* k : {"p50", "p99", "p999", "max"})
    EXPECT_EQ(b.at("round_trip_us").at(k), s.at("latency_us").at(k)) << k;
  EXPECT_EQ(b.at("applied_in_time"), s.at("latency_us").at("samples"));
  // Tick lateness and overruns: from the plant's last status, as the plant said them.
  const std::string plant = s.at("nodes").at("plant").at("message");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      plant, m, std::regex(R"(overruns (\d+), jitter p50 ([0-9.]+) us p99 ([0-9.]+) us max ([0-9.]+) us)")))
      << plant;
  EXPECT_EQ(b.at("overruns").get<long>(), std::stol(m[1]));
  EXPECT_EQ(b.at("jitter_us").at("p50").get<double>(), std::stod(m[2]));
  EXPECT_EQ(b.at("jitter_us").at("p99").get<double>(), std::stod(m[3]));
  EXPECT_EQ(b.at("jitter_us").at("max").get<double>(), std::stod(m[4]));
  // A real-time run did run: steps on the wall clock, most of them answered (generous: a shared 2-core VM).
  EXPECT_GT(b.at("steps").get<long>(), 0);
  EXPECT_GT(b.at("applied_in_time").get<long>(), 0);
  EXPECT_EQ(b.at("ping_pong_lost"), 0);

  // bench.md's row says the same figures.
  const auto f0 = [&](const json& v) { return fmt("%.0f", v.get<double>()); };
  const json &j = b.at("jitter_us"), &rt = b.at("round_trip_us"), &pp = b.at("ping_pong_us"), &udp = b.at("udp_us");
  const double late_share = 100.0 * b.at("late_commands").get<double>() / std::max(b.at("steps").get<double>(), 1.0);
  const std::string row = "| spider4 | 2500 Hz | cyclonedds/cyclonedds | one-host | normal | " + f0(j.at("p50")) + "/" +
                          f0(j.at("p99")) + "/" + f0(j.at("max")) + " | " + b.at("overruns").dump() + " | " +
                          f0(rt.at("p50")) + "/" + f0(rt.at("p99")) + "/" + f0(rt.at("p999")) + "/" + f0(rt.at("max")) +
                          " | " + b.at("late_commands").dump() + " (" + fmt("%.1f", late_share) + " %) | " +
                          b.at("longest_silence_periods").dump() + " | " + b.at("deadline_misses").dump() + " | " +
                          b.at("safe_stops").dump() + " | " + f0(pp.at("p50")) + "/" + f0(pp.at("p99")) + "/" +
                          f0(pp.at("p999")) + "/" + f0(pp.at("max")) + " | " + f0(udp.at("p50")) + "/" +
                          f0(udp.at("p99")) + " |";
  const std::string md = slurp(out / "bench.md");
  const auto lines = split(md, "\n");
  ASSERT_GE(lines.size(), 3u) << md;
  EXPECT_EQ(lines[2], row) << md;
  EXPECT_NE(r.out.find(row), std::string::npos) << "printed too:\n" << r.out;
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace hil::test
