#include "hil/supervisor/run_recovery.hpp"

#include "hil/supervisor/run_outcome.hpp"
#include "hil/supervisor/run_recorder.hpp"
#include "hil/supervisor/topic_record.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string.h>  // sigabbrev_np

namespace hil::supervisor {

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// Cuts what follows the last newline of `csv` (a row the writer was killed in the middle of).
// Returns the whole rows left, header included.
std::uint64_t cut_partial_row(const fs::path& csv, std::uint64_t& cut_bytes) {
  cut_bytes = 0;
  std::ifstream in(csv, std::ios::binary);
  if (!in) return 0;
  std::uint64_t rows = 0, end_of_last_row = 0, offset = 0;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const auto n = static_cast<std::uint64_t>(in.gcount());
    for (std::uint64_t i = 0; i < n; ++i) {
      if (buffer[i] == '\n') {
        ++rows;
        end_of_last_row = offset + i + 1;
      }
    }
    offset += n;
  }
  in.close();
  if (end_of_last_row < offset) {
    cut_bytes = offset - end_of_last_row;
    fs::resize_file(csv, end_of_last_row);
  }
  return rows;
}
}  // namespace

std::string exit_text(int status) {
  if (status > 128 && status < 128 + NSIG) {
    const char* abbrev = sigabbrev_np(status - 128);
    return abbrev != nullptr ? std::string("killed by SIG").append(abbrev) : "killed by signal " + std::to_string(status - 128);
  }
  return "exited with status " + std::to_string(status);
}

std::string death_text(const std::string& name, int status) { return name + " " + exit_text(status) + " during the run"; }

std::string recover_results(const Scenario& scenario, const std::string& out, const std::string& why) {
  const RecordReader reader((fs::path(out) / kRecordFile).string());  // throws RecordError naming the file
  std::string kept;
  const fs::path csv = fs::path(out) / "signals.csv";
  json csv_facts = nullptr;
  if (fs::exists(csv)) {
    std::uint64_t cut = 0;
    const std::uint64_t rows = cut_partial_row(csv, cut);
    csv_facts = {{"rows", rows > 0 ? rows - 1 : 0}, {"partial_row_cut_bytes", cut}};
    kept = "signals.csv keeps its " + std::to_string(rows > 0 ? rows - 1 : 0) + " whole rows" +
           (cut > 0 ? " (a partial last row of " + std::to_string(cut) + " bytes was cut)" : std::string());
  } else {
    kept = "no signals.csv";
  }
  // The record's own truths and plan, through the recorder the supervisor runs: the same figures
  // over the steps committed before the death. signals.csv is the supervisor's and stays.
  RunRecorder recorder(scenario, out, /*record_topics=*/false, /*signals_csv=*/false);
  double plan_s = 0.0;  // the time of the plan's last sample (the planner's status says the same)
  reader.each_chunk([&](const wire::TrajectoryChunk& c) {
    recorder.add_chunk(c);
    if (!c.samples.empty()) plan_s = std::max(plan_s, c.start_time + static_cast<double>(c.samples.size() - 1) * c.step);
  });
  recorder.start(scenario.duration_s.value_or(plan_s + scenario.settle_s));
  std::uint64_t steps = 0;
  double last_s = 0.0;
  reader.each_truth([&](const wire::PlantTruth& t) {
    recorder.record(t);
    ++steps;
    last_s = t.sim_time;
  });
  RunFacts facts;
  facts.run_id = reader.meta("run_id");
  recorder.finish(false, why, facts);
  // finish() wrote summary.json; say what it was made from.
  const fs::path summary_path = fs::path(out) / "summary.json";
  json summary;
  {
    std::ifstream in(summary_path);
    in >> summary;
  }
  summary["record"] = kRecordFile;
  summary["recovered"] = {{"by", "hil run, after the supervisor died"},
                          {"from", kRecordFile},
                          {"plant_steps", steps},
                          {"last_step_time_s", last_s},
                          {"signals_csv", csv_facts}};
  std::ofstream(summary_path) << summary.dump(2) << "\n";
  return kept + "; summary.json rebuilt from the " + std::to_string(steps) + " plant steps record.sqlite committed (to t = " +
         std::to_string(last_s) + " s)";
}

std::string record_process_exits(const std::string& out, const std::vector<ProcessExit>& exits) {
  const fs::path summary_path = fs::path(out) / "summary.json";
  json summary;
  {
    std::ifstream in(summary_path);
    in >> summary;
  }
  json list = json::array();
  std::string deaths;
  for (const auto& e : exits) {
    list.push_back({{"process", e.name},
                    {"role", e.role},
                    {"status", e.status},
                    {"how", exit_text(e.status)},
                    {"wall_s", e.wall_s},
                    {"rode_through", e.rode_through}});
    if (e.rode_through) continue;
    const std::string death = death_text(e.name, e.status);
    deaths += (deaths.empty() ? "" : ", ") + death;
  }
  summary["process_exits"] = list;
  if (!deaths.empty()) {
    summary["ok"] = false;
    // Ctrl-C after a death, or a stop the launcher sent because of it: the death is what happened.
    summary["outcome"] = outcome_name(RunOutcome::process_fault);
    if (summary.value("failure", std::string()).empty()) summary["failure"] = deaths;
    auto& reasons = summary["verdict"]["reasons"];
    if (!reasons.is_array()) reasons = json::array();
    for (const auto& e : exits) {
      const std::string death = death_text(e.name, e.status);
      if (!e.rode_through && std::find(reasons.begin(), reasons.end(), json(death)) == reasons.end()) reasons.push_back(death);
    }
  }
  std::ofstream(summary_path) << summary.dump(2) << "\n";
  const fs::path record = fs::path(out) / kRecordFile;
  if (!deaths.empty() && fs::exists(record)) {
    try {
      RecordReader amended(record.string());
      amended.amend_meta("ok", "false");
      amended.amend_meta("failure", summary.value("failure", deaths));
      amended.amend_meta("process_exits", list.dump());
    } catch (const RecordError& e) {
      spdlog::warn("{}: the record keeps the supervisor's verdict ({})", record.string(), e.what());
    }
  }
  return summary.value("outcome", std::string(outcome_name(RunOutcome::process_fault)));
}

}  // namespace hil::supervisor
