// The fault matrix (issue 13, item 2). A cell is a process of a run (the plant, the planner, the
// supervisor, the only controller), a fault (SIGKILL; SIGSTOP for 1 s, then SIGCONT) and a timing
// (lockstep, real time), and states the outcome the run must have. In every cell:
//   - `hil run` exits with the status of the outcome (run_outcome.hpp), and summary.json says the
//     same outcome;
//   - signals.csv is whole: every row has the header's columns and ends with a newline;
//   - no process of the run is left.
// A kill is a process fault (exit 4): summary.json's process_exits names the process and how it
// died, and its failure names it too. A killed supervisor writes nothing, so the launcher rebuilds
// summary.json from record.sqlite (its `recovered` block). In lockstep a stop shorter than the step
// timeout changes nothing: the run's figures equal hil-batch's to the last bit. In real time a
// stopped controller trips the plant's watchdog (a safe stop, a degraded run); a stopped plant,
// planner or supervisor delays the run, which completes, ok or degraded by the verdict.
// Both vendors are in every run (fault-lockstep.yaml, fault-realtime.yaml).

#include "hil/supervisor/subprocess.hpp"
#include "hil/supervisor/topic_record.hpp"
#include "run_harness.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

namespace hil::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const fs::path kScenarios = fs::path(HIL_TEST_SOURCE_DIR) / "scenarios";

enum class Fault { kill, stop };

struct Cell {
  const char* process;  // the binary's role: plant, planner, supervisor, controller
  Fault fault;
  bool lockstep;
};

std::string cell_name(const Cell& c) {
  return std::string(c.lockstep ? "lockstep_" : "realtime_").append(c.process).append(c.fault == Fault::kill ? "_kill" : "_stop");
}

std::string binary_of(const std::string& process) { return "hil-" + process; }

struct Outcome {
  int status = -1;
  std::string output;
  json summary;
  fs::path out;
  bool launcher_ran_past_the_fault = false;
};

Outcome run_cell(const Cell& c) {
  const std::string name = "hil-fm-" + cell_name(c) + "-" + std::to_string(::getpid());
  Outcome o;
  o.out = fs::temp_directory_path() / name;
  fs::remove_all(o.out);
  const fs::path scenario = kScenarios / (c.lockstep ? "fault-lockstep.yaml" : "fault-realtime.yaml");
  supervisor::Subprocess launcher({HIL_LAUNCH, "run", scenario.string(), "--out", o.out.string(), "--log-level", "warn"});
  // Every process runs and the plant has stepped half a second of the run.
  EXPECT_TRUE(wait_for_sim_time(launcher, 0.5)) << launcher.transcript();
  const std::vector<pid_t> pids = pids_of_run(binary_of(c.process), name);
  EXPECT_EQ(pids.size(), 1U) << "no single " << binary_of(c.process) << " of run " << name;
  for (const pid_t pid : pids) ::kill(pid, c.fault == Fault::kill ? SIGKILL : SIGSTOP);
  if (c.fault == Fault::stop) {
    std::this_thread::sleep_for(1s);
    o.launcher_ran_past_the_fault = launcher.running();
    for (const pid_t pid : pids) ::kill(pid, SIGCONT);
  }
  o.status = launcher.wait(240s).value_or(-1);
  o.output = launcher.transcript();
  o.summary = read_json(o.out / "summary.json");
  EXPECT_FALSE(any_process_of_run(name)) << "a process of run " << name << " is still there";
  return o;
}

// The figures a lockstep run must repeat (the batch gives the DDS run's, bit for bit).
const char* const kFigures[] = {"samples", "expected_samples", "rmse_cartesian_m", "mse_cartesian_m", "rmse_joint",
                                "mse_joint", "max_cartesian_error_m", "saturation_count", "safe_stops",
                                "measured_from_encoders", "diagnostics", "late_commands"};

json batch_figures(const fs::path& scenario) {
  const fs::path out = fs::temp_directory_path() / ("hil-fm-batch-" + std::to_string(::getpid()));
  fs::remove_all(out);
  supervisor::Subprocess batch({HIL_BATCH, "--scenario", scenario.string(), "--out", out.string()});
  const int status = batch.wait(240s).value_or(-1);
  EXPECT_EQ(status, 0) << batch.transcript();
  const json s = read_json(out / "summary.json");
  fs::remove_all(out);
  return s;
}

class FaultMatrix : public ::testing::TestWithParam<Cell> {};

TEST_P(FaultMatrix, TheRunEndsAsStatedWithItsRecordsWholeAndNoProcessLeft) {
  const Cell c = GetParam();
  Outcome o = run_cell(c);  // not const: a key absent from the summary reads as null
  ASSERT_FALSE(o.summary.is_null()) << "no summary.json\n" << o.output;
  const std::string outcome = o.summary.value("outcome", "");
  const std::map<std::string, int> status_of{{"ok", 0}, {"degraded", 1}, {"process_fault", 4}, {"interrupted", 5}};
  ASSERT_TRUE(status_of.count(outcome)) << outcome;
  EXPECT_EQ(o.status, status_of.at(outcome)) << "exit status against summary.json's outcome " << outcome << "\n" << o.output;
  const std::size_t rows = expect_whole_csv(o.out / "signals.csv");
  EXPECT_GT(rows, 0U);
  std::printf("%s: exit %d, %s, %s, %llu of %llu samples, RMSE %.3f um, %zu rows in signals.csv\n", cell_name(c).c_str(),
              o.status, outcome.c_str(), o.summary.value("failure", "").c_str(),
              o.summary.value("samples", 0ULL), o.summary.value("expected_samples", 0ULL),
              o.summary.value("rmse_cartesian_m", 0.0) * 1e6, rows);

  if (c.fault == Fault::kill) {
    // A process fault, named with how it died.
    EXPECT_EQ(o.status, 4) << o.output;
    EXPECT_FALSE(o.summary["ok"].get<bool>());
    bool named = false;
    for (const auto& e : o.summary["process_exits"]) {
      const std::string process = e["process"];
      if ((process == c.process || (std::string(c.process) == "controller" && process == "ctl-main")) &&
          e["how"] == "killed by SIGKILL" && !e["rode_through"].get<bool>()) {
        named = true;
      }
    }
    EXPECT_TRUE(named) << o.summary["process_exits"].dump(1);
    const std::string failure = o.summary["failure"];
    const std::string who = std::string(c.process) == "controller" ? "ctl-main" : c.process;
    EXPECT_NE(failure.find(who), std::string::npos) << failure;
    EXPECT_GT(o.summary["samples"].get<std::uint64_t>(), 0U);
    // The record says what summary.json says.
    const fs::path record = o.out / supervisor::kRecordFile;
    if (fs::exists(record)) {
      const supervisor::RecordReader r(record.string());
      EXPECT_EQ(r.meta("ok"), "false");
      EXPECT_EQ(r.meta("failure"), failure);
      EXPECT_EQ(json::parse(r.meta("process_exits")), o.summary["process_exits"]);
    } else {
      ADD_FAILURE() << "no " << record;
    }
    if (std::string(c.process) == "supervisor") {
      // Rebuilt from what record.sqlite committed, up to the last 250 ms or so before the kill.
      const json& r = o.summary["recovered"];
      ASSERT_TRUE(r.is_object()) << o.summary.dump(1);
      EXPECT_EQ(r["from"], "record.sqlite");
      EXPECT_EQ(r["plant_steps"], o.summary["samples"]);
      EXPECT_EQ(r["signals_csv"]["rows"].get<std::size_t>(), rows);
      EXPECT_LT(o.summary["samples"].get<std::uint64_t>(), o.summary["expected_samples"].get<std::uint64_t>());
    }
    if (std::string(c.process) == "controller") {
      EXPECT_GE(o.summary["safe_stops"].get<int>(), 1) << "the only controller's death brakes the plant";
    }
    return;
  }

  // SIGSTOP for 1 s, then SIGCONT.
  // The run completes: every step recorded, or counted as lost (a real-time plant does not wait
  // for a stopped supervisor's reader).
  EXPECT_EQ(o.summary["samples"].get<std::uint64_t>() + o.summary["lost_samples"].get<std::uint64_t>(),
            o.summary["expected_samples"].get<std::uint64_t>());
  EXPECT_TRUE(o.summary["process_exits"].is_null() || o.summary["process_exits"].empty()) << o.summary["process_exits"];
  if (c.lockstep) {
    // Shorter than the step timeout (2 s): nothing changes.
    EXPECT_EQ(o.status, 0) << o.output;
    const json batch = batch_figures(kScenarios / "fault-lockstep.yaml");
    for (const char* k : kFigures) EXPECT_EQ(o.summary[k], batch[k]) << k;
    if (std::string(c.process) == "plant" || std::string(c.process) == "controller") {
      EXPECT_TRUE(o.launcher_ran_past_the_fault) << "the run ended before the SIGCONT: the stop was not mid-run";
    }
    return;
  }
  if (std::string(c.process) == "controller") {
    // 1 s of silence against the watchdog's 25 ms: a latched safe stop, a degraded run.
    EXPECT_EQ(o.status, 1) << o.output;
    EXPECT_GE(o.summary["safe_stops"].get<int>(), 1);
    return;
  }
  if (std::string(c.process) == "plant") {
    // The plant stood still for a second against the verdict's 25 ms: a degraded run, said where.
    EXPECT_EQ(o.status, 1) << o.output;
    const json& tick = o.summary["plant_tick_lateness_us"];
    ASSERT_TRUE(tick.is_object()) << o.summary.dump(1);
    EXPECT_GT(tick["max"].get<double>(), 0.5e6) << tick;
    bool named = false;
    for (const auto& r : o.summary["verdict"]["reasons"]) {
      named = named || r.get<std::string>().find("the plant's loop fell") != std::string::npos;
    }
    EXPECT_TRUE(named) << o.summary["verdict"].dump(1);
    // The plant's own account of its loop says the same.
    const std::string message = o.summary["nodes"]["plant"]["message"];
    std::smatch m;
    ASSERT_TRUE(std::regex_search(message, m, std::regex("max ([0-9.]+) us"))) << message;
    EXPECT_NEAR(std::stod(m[1].str()), tick["max"].get<double>(), 0.05e6) << message;
    return;
  }
  EXPECT_TRUE(o.status == 0 || o.status == 1) << o.output;
}

// A stranger's writer on the command, trajectory and wrench topics of an unsecured lockstep run
// (tests/supervisor/stranger.cpp: NaN, inf, wrong sizes, answers to future, past and the same
// steps, a forged controller_id, chunks from another writer, another plan, going back in time,
// wrenches of absurd size and duration). Every one is refused and counted where it arrives, and
// none is applied: the run's figures equal hil-batch's, to the last bit.
class Stranger : public ::testing::TestWithParam<const char*> {};

TEST_P(Stranger, EveryMalformedMessageIsRefusedCountedAndNeverApplied) {
  const std::string vendor = GetParam();
  const std::string name = "hil-fm-stranger-" + vendor + "-" + std::to_string(::getpid());
  const fs::path out = fs::temp_directory_path() / name;
  fs::remove_all(out);
  const fs::path scenario = kScenarios / "fault-lockstep.yaml";
  supervisor::Subprocess launcher({HIL_LAUNCH, "run", scenario.string(), "--out", out.string(), "--log-level", "warn"});
  ASSERT_TRUE(wait_for_sim_time(launcher, 0.5)) << launcher.transcript();
  std::smatch m;
  const std::string head = launcher.transcript();
  ASSERT_TRUE(std::regex_search(head, m, std::regex("on DDS domain ([0-9]+)"))) << head;
  const int rounds = 5;
  supervisor::Subprocess stranger({HIL_STRANGER, "--dds", vendor, "--domain", m[1].str(), "--robot", "spider4",
                                   "--controller", "ctl-main", "--rounds", std::to_string(rounds)});
  const int stranger_status = stranger.wait(150s).value_or(-1);
  const int status = launcher.wait(240s).value_or(-1);
  ASSERT_EQ(stranger_status, 0) << stranger.transcript();
  const json sent = json::parse(stranger.transcript().substr(stranger.transcript().rfind('{')));
  json summary = read_json(out / "summary.json");
  ASSERT_FALSE(summary.is_null()) << launcher.transcript();
  EXPECT_EQ(status, 0) << launcher.transcript();
  EXPECT_FALSE(any_process_of_run(name));
  std::printf("sent %s\nplant: %s\n", sent.dump().c_str(), summary["nodes"]["plant"]["message"].get<std::string>().c_str());

  // Nothing of it was applied.
  const json batch = batch_figures(scenario);
  for (const char* k : kFigures) EXPECT_EQ(summary[k], batch[k]) << k;
  EXPECT_EQ(summary["unrequested_owner_changes"], 0);
  // Counted where it arrived: the plant's refusals of commands (each kind), the supervisor's and
  // the controller's of chunks, the plant's of wrenches.
  const std::string plant = summary["nodes"]["plant"]["message"];
  const auto counted = [&](const std::string& what) -> long {
    std::smatch c;
    if (!std::regex_search(plant, c, std::regex(what + " ([0-9]+)"))) return -1;
    return std::stol(c[1].str());
  };
  EXPECT_EQ(counted("malformed"), sent["nan"].get<int>() + sent["inf"].get<int>() + sent["wrong_size"].get<int>() +
                                      sent["no_id"].get<int>())
      << plant;
  // A forged answer to the next step may arrive before the plant publishes it: then it is a future one.
  EXPECT_EQ(counted("future") + counted("forged"), sent["future"].get<int>() + sent["forged"].get<int>()) << plant;
  EXPECT_GE(counted("forged"), rounds) << plant;
  EXPECT_EQ(counted("duplicate"), sent["duplicate"].get<int>()) << plant;
  EXPECT_EQ(counted("refused wrenches"),
            sent["wrench_force"].get<int>() + sent["wrench_torque"].get<int>() + sent["wrench_nan"].get<int>() +
                sent["wrench_duration"].get<int>() + sent["wrench_negative_duration"].get<int>())
      << plant;
  const json& chunks = summary["refused_chunks"];
  ASSERT_TRUE(chunks.is_object()) << summary.dump(1);
  std::uint64_t refused = 0;
  for (const auto& [why, count] : chunks.items()) refused += count.get<std::uint64_t>();
  EXPECT_EQ(refused, sent["chunk_foreign"].get<std::uint64_t>() + sent["chunk_other_plan"].get<std::uint64_t>() +
                         sent["chunk_backwards"].get<std::uint64_t>())
      << chunks.dump();
  EXPECT_EQ(chunks["from a writer other than the plan's"], refused) << "the writer is what gives each of them away";
  const std::string controller = summary["nodes"]["ctl-main"]["message"];
  EXPECT_NE(controller.find("refused chunks " + std::to_string(refused)), std::string::npos) << controller;
  fs::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Stranger, ::testing::Values("fastdds", "cyclonedds"),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

std::vector<Cell> all_cells() {
  std::vector<Cell> cells;
  for (const bool lockstep : {true, false}) {
    for (const char* process : {"plant", "planner", "supervisor", "controller"}) {
      for (const Fault f : {Fault::kill, Fault::stop}) cells.push_back({process, f, lockstep});
    }
  }
  return cells;
}

INSTANTIATE_TEST_SUITE_P(Cells, FaultMatrix, ::testing::ValuesIn(all_cells()),
                         [](const ::testing::TestParamInfo<Cell>& i) { return cell_name(i.param); });

}  // namespace
}  // namespace hil::test
