#pragma once
// What the tests of whole runs (hil run, hil batch, the fault matrix) share: a run's results as
// they are on disk, and the run's processes as the system lists them.

#include "hil/supervisor/subprocess.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <sys/types.h>

namespace hil::test {

// A JSON file (summary.json, bench.json), or null when it is absent or unreadable.
inline nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  nlohmann::json j;
  if (!in) return j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << p << ": " << e.what();
    return nlohmann::json();
  }
  return j;
}

// The launcher names every process of a run with `--run-id NAME.<launcher pid>`, NAME the
// results folder's name. "[h]" keeps the pattern from matching the shell that runs pgrep.
inline std::string run_process_pattern(const std::string& binary_glob, const std::string& run_name) {
  return "[h]" + binary_glob.substr(1) + " .*--run-id " + run_name + "[.]";
}

// The pids of the run's processes of `binary` (hil-plant, hil-controller, ...).
inline std::vector<pid_t> pids_of_run(const std::string& binary, const std::string& run_name) {
  const std::string cmd = "pgrep -f '" + run_process_pattern(binary, run_name) + "'";
  std::vector<pid_t> pids;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    long pid = 0;
    while (std::fscanf(p, "%ld", &pid) == 1) pids.push_back(static_cast<pid_t>(pid));
    ::pclose(p);
  }
  return pids;
}

// Whether any process of the run is still there.
inline bool any_process_of_run(const std::string& run_name) {
  const std::string cmd = "pgrep -f '" + run_process_pattern("hil-[a-z]*", run_name) + "' > /dev/null";
  return std::system(cmd.c_str()) == 0;
}

// Every row of signals.csv has the header's columns and ends with a newline. Returns the rows.
inline std::size_t expect_whole_csv(const std::filesystem::path& csv) {
  std::ifstream in(csv, std::ios::binary);
  EXPECT_TRUE(in) << csv;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(text.empty()) << csv;
  if (text.empty()) return 0;
  EXPECT_EQ(text.back(), '\n') << csv << ": the last row is cut";
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    if (std::count(line.begin(), line.end(), ',') != columns) {
      ADD_FAILURE() << csv << ": row " << rows << " has " << std::count(line.begin(), line.end(), ',') + 1
                    << " columns, the header " << columns + 1;
      break;
    }
  }
  return rows;
}

// Reads the launcher's lines until a progress line says the run is at `t_s` simulated or later.
inline bool wait_for_sim_time(supervisor::Subprocess& launcher, double t_s,
                              std::chrono::seconds within = std::chrono::seconds(120)) {
  const auto end = std::chrono::steady_clock::now() + within;
  const std::regex progress("^progress t=([0-9.]+)/");
  while (std::chrono::steady_clock::now() < end) {
    const auto line = launcher.read_line(std::chrono::seconds(1));
    if (!line) {
      if (!launcher.running()) return false;
      continue;
    }
    std::smatch m;
    if (std::regex_search(*line, m, progress) && std::stod(m[1].str()) >= t_s) return true;
  }
  return false;
}

}  // namespace hil::test
