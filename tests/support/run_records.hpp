#pragma once
// What of a run's results must be the same on every lockstep run of a scenario, however it ran
// (over DDS in separate processes on any vendor mix, side by side with other runs, or in one
// process by hil-batch): summary.json without the wall-clock keys, and signals.csv without the
// wall-clock columns (supervisor/include/hil/supervisor/record.hpp names both).

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace hil::test {

// The summary without what the wall clock decides (the keys the supervisor names, which must be
// exactly these: a key moved into that list would hide a difference from the tests).
inline nlohmann::json deterministic_part(nlohmann::json summary) {
  const std::set<std::string> wall_clock{"wall_time_s",     "latency_us",           "deadline_misses",
                                         "nodes",           "observed_events",      "foreign_participants",
                                         "joined_controllers", "run_id",            "domain",
                                         "scheduling",      "plant_tick_lateness_us"};
  EXPECT_EQ(summary["wall_clock_keys"].get<std::set<std::string>>(), wall_clock);
  for (const auto& k : wall_clock) summary.erase(k);
  return summary;
}

// signals.csv of the run folder as lines, without the wall-clock columns (as the summary names
// them, which must be exactly these).
inline std::vector<std::string> deterministic_record(const std::filesystem::path& out, const nlohmann::json& summary) {
  const std::vector<std::string> wall_clock{"latency_us", "tick_late_us"};
  EXPECT_EQ(summary["wall_clock_csv_columns"], nlohmann::json(wall_clock));
  std::ifstream in(out / "signals.csv");
  std::vector<std::string> lines;
  std::set<std::size_t> dropped;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    for (std::size_t a = 0, b; a <= line.size(); a = b + 1) {
      b = line.find(',', a);
      if (b == std::string::npos) b = line.size();
      f.push_back(line.substr(a, b - a));
    }
    if (lines.empty()) {
      for (const auto& c : wall_clock) {
        const auto at = std::find(f.begin(), f.end(), c);
        EXPECT_NE(at, f.end()) << "signals.csv has no column " << c;
        dropped.insert(static_cast<std::size_t>(at - f.begin()));
      }
    }
    std::string kept;
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (!dropped.count(i)) kept.append(f[i]).append(",");
    }
    lines.push_back(kept);
  }
  return lines;
}

// The first line where two records differ, or "" when they are equal.
inline std::string record_difference(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  if (a.size() != b.size()) return "rows: " + std::to_string(a.size()) + " vs " + std::to_string(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) return "line " + std::to_string(i + 1) + ":\n  " + a[i] + "\n  " + b[i];
  }
  return "";
}

// The README's figures of the default run (supervisor/scenarios/default.yaml), measured once and
// pinned: the same on every vendor pairing and in one process.
inline void expect_readme_figures(const nlohmann::json& summary) {
  EXPECT_EQ(summary["samples"], 88895);
  EXPECT_NEAR(summary["rmse_cartesian_m"].get<double>(), 14.7146e-6, 0.00005e-6);
  EXPECT_NEAR(summary["rmse_joint"].get<double>(), 2.17536e-5, 0.000005e-5);
  EXPECT_NEAR(summary["max_cartesian_error_m"].get<double>(), 37.7792e-6, 0.00005e-6);
  // Measured the papers' way (from the encoders through the nominal kinematics).
  const nlohmann::json& enc = summary["measured_from_encoders"];
  EXPECT_NEAR(enc["rmse_cartesian_m"].get<double>(), 14.1462e-6, 0.00005e-6);
  EXPECT_NEAR(enc["rmse_joint"].get<double>(), 2.17913e-5, 0.000005e-5);
  EXPECT_NEAR(enc["max_cartesian_error_m"].get<double>(), 38.4262e-6, 0.00005e-6);
  EXPECT_EQ(enc["kinematics_failures"], 0);
  EXPECT_EQ(summary["safe_stops"], 0);
  EXPECT_EQ(summary["late_commands"], 0);
  EXPECT_GT(summary["milling_segments"].get<int>(), 0);
}

}  // namespace hil::test
