#pragma once
// hil-supervisor's node: one run driven over DDS (supervisor_node.cpp).

#include "hil/dds/node.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace hil::supervisor {

struct SupervisorOptions {
  dds::NodeOptions node;
  std::string scenario;
  std::vector<std::string> sets;  // KEY=VALUE edits of the scenario (hil run --set)
  std::string out = "results/run";
  double discovery_timeout_s = 60.0;
  std::vector<std::string> expect;  // nodes that must be READY before the start
  std::string scheduling;           // JSON: the real-time scheduling the launcher got for the run
};

void add_supervisor_options(CLI::App& app, SupervisorOptions& options);

// Loads the scenario, waits for the run's nodes, drives the run and writes its results. Leaves the
// process with the run's exit code (dds::ExitCode) once the results are on disk; returns
// exit_bad_input when the scenario cannot be read.
int run_supervisor(SupervisorOptions options);

}  // namespace hil::supervisor
