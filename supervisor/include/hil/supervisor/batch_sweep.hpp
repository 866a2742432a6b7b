#pragma once
// `hil batch`: many lockstep runs, each in its own process without DDS (hil-batch,
// batch_run.hpp), side by side over the machine's cores. Scenarios × the product of the --set
// sweeps; every run writes the results folder `hil run` writes (summary.json, signals.csv,
// plots, report.md), and the batch a table of all runs (batch.csv, batch.md) and a plot of one
// figure against the swept keys (batch.png, supervisor/batch_plot.py).

#include <functional>
#include <string>
#include <vector>

namespace hil::supervisor {

struct BatchRequest {
  std::vector<std::string> scenarios;
  std::vector<std::string> sets;  // KEY=V1,V2,...: one run per value (a [list] value keeps its commas)
  int jobs = 0;                   // runs at once; 0: one per core
  std::string out;                // empty: results/batch-<time>
  std::string figure = "rmse_cartesian_m";  // the summary.json key batch.png plots
  bool report = true;             // plots and report.md of every run (report.py)
  bool record = false;            // record.sqlite of every run (about 2.8 MB per simulated second, SPIDER4)
  std::string batch_binary;       // hil-batch
  std::function<bool()> stop_requested = [] { return false; };
};

// One run of the batch, as it ended.
struct BatchOutcome {
  std::string scenario;  // as given
  std::string out;       // its results folder
  int status = -1;       // hil-batch's exit status (0: ok), 1 when its report failed; -1: not run
};

// Every run is checked (scenario, --set keys, program) before any starts: a bad one is refused
// (ScenarioError naming the file, key and value). Returns 0 when every run is ok, 1 when one is
// not. Ctrl-C stops the batch: runs not started are not started. `outcomes`, if given, gets
// every run in the order planned.
int run_batch(const BatchRequest& request, std::vector<BatchOutcome>* outcomes = nullptr);

}  // namespace hil::supervisor
