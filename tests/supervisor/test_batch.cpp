// `hil batch` and hil-batch: the run in one process, without DDS, gives the numbers of the same
// scenario run as separate processes over DDS in lockstep, bit for bit (summary.json without the
// wall-clock keys, signals.csv without its wall-clock column), and sweeps write every run's
// results, a table and a plot.

#include "../dds/samples.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "hil/supervisor/topic_record.hpp"
#include "run_harness.hpp"
#include "run_records.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const fs::path kScenarios = fs::path(HIL_TEST_SOURCE_DIR) / "scenarios";
const fs::path kDefaultScenario = fs::path(HIL_PROJECT_SOURCE_DIR) / "supervisor" / "scenarios" / "default.yaml";

fs::path fresh_dir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("hil-batch-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

json read_summary(const fs::path& out) { return read_json(out / "summary.json"); }

struct Finished {
  int status = -1;
  std::string output;
  json summary;
  fs::path out;
};

// Runs argv with its standard error in the transcript too (refusals are written there).
Finished run(const std::vector<std::string>& argv, const fs::path& out, std::chrono::seconds within = 300s) {
  std::string line = "exec";
  for (const auto& a : argv) line += " '" + a + "'";
  supervisor::Subprocess p({"/bin/sh", "-c", line + " 2>&1"});
  Finished f;
  f.status = p.wait(within).value_or(-1);
  f.output = p.transcript();
  f.out = out;
  f.summary = read_summary(out);
  return f;
}

Finished batch_run(const fs::path& scenario, const std::string& tag, const std::vector<std::string>& sets = {},
                   bool record = false) {
  const fs::path out = fresh_dir(tag);
  std::vector<std::string> argv{HIL_BATCH, "--scenario", scenario.string(), "--out", out.string()};
  if (record) argv.emplace_back("--record");
  for (const auto& s : sets) argv.insert(argv.end(), {"--set", s});
  return run(argv, out);
}

Finished dds_run(const fs::path& scenario, const std::string& tag) {
  const fs::path out = fresh_dir(tag);
  return run({HIL_LAUNCH, "run", scenario.string(), "--out", out.string(), "--log-level", "warn"}, out);
}

// The two runs' record.sqlite: every plant step the same to the last bit but for its wall-clock
// latency, and every controller's answer to every step the same (the DDS run's controllers also
// repeat their presence before the start; those are not answers). The DDS record's answers are
// all in the batch's.
void expect_same_topics(const fs::path& dds_out, const fs::path& batch_out) {
  const supervisor::RecordReader a((dds_out / "record.sqlite").string());
  const supervisor::RecordReader b((batch_out / "record.sqlite").string());
  std::vector<wire::PlantTruth> truths;
  a.each_truth([&](const wire::PlantTruth& t) { truths.push_back(t); });
  std::size_t i = 0;
  b.each_truth([&](const wire::PlantTruth& t) {
    ASSERT_LT(i, truths.size());
    wire::PlantTruth expected = truths[i++];
    expected.command_latency_us = t.command_latency_us;
    EXPECT_EQ(test::diff(expected, t), "") << "step " << t.sequence_number;
  });
  EXPECT_EQ(i, truths.size());
  using Key = std::pair<std::string, std::uint64_t>;
  std::map<Key, wire::TorqueCommand> answers;
  const auto collect = [](std::map<Key, wire::TorqueCommand>& into) {
    return [&into](const wire::TorqueCommand& c, double) {
      if (c.answers_sequence != wire::kAnswersNothing) into[{c.controller_id, c.answers_sequence}] = c;
    };
  };
  a.each_command(collect(answers));
  std::map<Key, wire::TorqueCommand> batch_answers;
  b.each_command(collect(batch_answers));
  for (const auto& [key, c] : answers) EXPECT_TRUE(batch_answers.count(key)) << key.first << " answering " << key.second;
  // The answers to the last step come after the plant's last record, when the supervisor is
  // closing: the DDS record may lack those.
  const std::uint64_t last_step = truths.empty() ? 0 : truths.back().sequence_number;
  for (auto& [key, c] : batch_answers) {
    const auto found = answers.find(key);
    if (found == answers.end()) {
      EXPECT_EQ(key.second, last_step) << key.first << "'s answer to step " << key.second << " is not in the DDS record";
      continue;
    }
    wire::TorqueCommand expected = found->second;
    expected.compute_time_us = c.compute_time_us;  // wall clock
    EXPECT_EQ(test::diff(expected, c), "") << key.first << " answering " << key.second;
  }
}

// Each scenario exercises a part of the run: ARROW with a scheduled swap and a scripted push;
// SPIDER4 with milling, a step and a sine wrench; SPIDER4 with a swap between laws on two vendors.
class SameNumbers : public testing::TestWithParam<const char*> {};

TEST_P(SameNumbers, AsTheDdsLockstepRun) {
  const fs::path scenario = kScenarios / (std::string(GetParam()) + ".yaml");
  const Finished dds = dds_run(scenario, std::string("dds-") + GetParam());
  ASSERT_EQ(dds.status, 0) << dds.output;
  const Finished one = batch_run(scenario, std::string("one-") + GetParam(), {}, true);
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_EQ(deterministic_part(one.summary), deterministic_part(dds.summary)) << one.summary.dump(1);
  expect_same_topics(dds.out, one.out);
  EXPECT_EQ(record_difference(deterministic_record(dds.out, dds.summary), deterministic_record(one.out, one.summary)),
            "");
  // The run exercised what it is here for.
  EXPECT_GT(one.summary["samples"].get<int>(), 1000);
  if (std::string(GetParam()).find("swap") != std::string::npos) {
    ASSERT_EQ(one.summary["swaps"].size(), 1U);
    EXPECT_FALSE(one.summary["swaps"][0]["effective_time_s"].is_null());
  } else {
    EXPECT_GT(one.summary["milling_segments"].get<int>(), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Batch, SameNumbers, testing::Values("arrow-swap", "spider4-wrench", "spider4-swap"));

TEST(Batch, TheDefaultRunGivesTheReadmeFigures) {
  const Finished r = batch_run(kDefaultScenario, "default");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_readme_figures(r.summary);
}

// batch.csv as rows of cells by header name.
std::vector<std::map<std::string, std::string>> read_table(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::map<std::string, std::string>> rows;
  const auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (const char c : line) {
      if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += c;
      }
    }
    cells.push_back(cell);
    return cells;
  };
  std::string line;
  std::getline(in, line);
  const auto header = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

TEST(Batch, ASweepWritesEveryRunATableAndAPlot) {
  const fs::path out = fresh_dir("sweep");
  const Finished b = run({HIL_LAUNCH, "batch", (kScenarios / "arrow-short.yaml").string(), "--set", "seed=1,2", "--set",
                          "controllers.0.law=pid,pidff", "--jobs", "2", "--out", out.string()},
                         out);
  ASSERT_EQ(b.status, 0) << b.output;
  const auto rows = read_table(out / "batch.csv");
  ASSERT_EQ(rows.size(), 4U) << b.output;
  std::set<std::pair<std::string, std::string>> combinations;
  for (const auto& row : rows) {
    const fs::path dir = out / row.at("run");
    for (const char* f : {"summary.json", "signals.csv", "report.md", "tracking_errors.png"}) {
      EXPECT_TRUE(fs::exists(dir / f)) << dir / f;
    }
    const json s = read_summary(dir);
    combinations.insert({row.at("seed"), row.at("controllers.0.law")});
    // The run did what its row says, and the row holds its figures.
    EXPECT_EQ(s["set"]["seed"], row.at("seed"));
    EXPECT_EQ(s["seed"].get<int>(), std::stoi(row.at("seed")));
    EXPECT_EQ(s["controllers"][0]["law"], row.at("controllers.0.law"));
    EXPECT_EQ(std::stod(row.at("rmse_cartesian_m")), s["rmse_cartesian_m"].get<double>());
    EXPECT_EQ(std::stod(row.at("rmse_joint")), s["rmse_joint"].get<double>());
    EXPECT_EQ(row.at("ok"), "yes");
    // A run of the sweep is the run of its values alone (parallel runs do not touch each other).
    const Finished alone = batch_run(kScenarios / "arrow-short.yaml", "alone",
                                     {"seed=" + row.at("seed"), "controllers.0.law=" + row.at("controllers.0.law")});
    ASSERT_EQ(alone.status, 0) << alone.output;
    EXPECT_EQ(deterministic_part(alone.summary), deterministic_part(s));
  }
  EXPECT_EQ(combinations.size(), 4U);
  // Different laws give different figures: the override reached the controller.
  EXPECT_NE(rows[0].at("rmse_cartesian_m"), rows[1].at("rmse_cartesian_m"));
  std::ifstream png(out / "batch.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_TRUE(fs::exists(out / "batch.md"));
  EXPECT_NE(b.output.find("4/4 runs done"), std::string::npos) << b.output;
}

TEST(Batch, ABadSweepIsRefusedBeforeAnyRunNamingTheFileAndKey) {
  const fs::path out = fresh_dir("refused");
  const std::string scenario = (kScenarios / "arrow-short.yaml").string();
  const Finished unknown = run({HIL_LAUNCH, "batch", scenario, "--set", "plant.no_such_key=1,2", "--out", out.string()}, out);
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_NE(unknown.output.find(scenario), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("no_such_key"), std::string::npos) << unknown.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing may run or be written";
  const Finished bad_value = run({HIL_LAUNCH, "batch", scenario, "--set", "plant.mass_scale=1,-1", "--out", out.string()}, out);
  EXPECT_EQ(bad_value.status, 2) << bad_value.output;
  EXPECT_NE(bad_value.output.find("mass_scale"), std::string::npos) << bad_value.output;
  EXPECT_FALSE(fs::exists(out));
  const Finished realtime = run({HIL_LAUNCH, "batch", (kScenarios / "spider4-realtime-standby.yaml").string(), "--out",
                                 out.string()},
                                out);
  EXPECT_EQ(realtime.status, 2) << realtime.output;
  EXPECT_NE(realtime.output.find("'timing'"), std::string::npos) << realtime.output;
  EXPECT_FALSE(fs::exists(out));
}

// Ctrl-C at the terminal reaches `hil batch`: the run going ends "interrupted" with what it
// recorded, the runs not started are not started, and no hil-batch is left behind.
TEST(Batch, CtrlCStopsTheBatchAndKeepsWhatTheRunGoingRecorded) {
  const fs::path out = fresh_dir("ctrl-c");
  supervisor::Subprocess launcher({HIL_LAUNCH, "batch", (kScenarios / "spider4-long.yaml").string(), "--set",
                                   "seed=1,2,3", "--jobs", "1", "--no-report", "--out", out.string()});
  ASSERT_TRUE(launcher.wait_for_line("0/3 runs done", 60s)) << launcher.transcript();
  // ([h]: the pattern does not match the shell that runs pgrep)
  const std::string mine = "pgrep -f '[h]il-batch .*" + out.string() + "' > /dev/null";
  // The first run is going (30 s simulated: seconds of work) once its folder has a record.
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (!fs::exists(out / "spider4-long_seed=1" / "signals.csv") && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(50ms);
  }
  std::this_thread::sleep_for(500ms);
  ASSERT_EQ(std::system(mine.c_str()), 0) << "no hil-batch of the batch found";
  launcher.signal(SIGINT);
  const int status = launcher.wait(60s).value_or(-1);
  while (launcher.read_line(100ms)) {
  }
  EXPECT_EQ(status, 1) << launcher.transcript();
  EXPECT_EQ(std::system(mine.c_str()), 256) << "a hil-batch outlived the batch";
  const json first = read_summary(out / "spider4-long_seed=1");
  ASSERT_FALSE(first.is_null()) << "the interrupted run wrote no summary";
  EXPECT_EQ(first["failure"], "interrupted");
  EXPECT_FALSE(first["ok"].get<bool>());
  EXPECT_GT(first["samples"].get<int>(), 0);
  EXPECT_LT(first["samples"].get<int>(), first["expected_samples"].get<int>());
  EXPECT_FALSE(fs::exists(out / "spider4-long_seed=3" / "summary.json"));
  // The table has every run; those not started say so.
  std::ifstream table(out / "batch.csv");
  std::vector<std::string> rows;
  for (std::string line; std::getline(table, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 4U);
  EXPECT_NE(rows[1].find(",no"), std::string::npos) << rows[1];
  EXPECT_NE(rows[3].find(",no"), std::string::npos) << rows[3];
}

}  // namespace
}  // namespace hil::test
