#pragma once
// hil-view: the live view of a run. Joins the run's DDS domain as a plain participant (no
// status of its own: the supervisor does not count it among the run's nodes), feeds what it
// takes to a LiveStore, and serves the page on 127.0.0.1 (`hil view`, `hil run --view`).
// Once summary.json appears in the run's results folder it shows it and takes nothing more
// from the domain: the run's final state stays on the page as long as this process lives.
// view_main.cpp is hil-view's command line; this is what it runs.

#include "hil/dds/node.hpp"

#include <string>

namespace hil::view {

// The page: where it is served and what it is made of.
struct PageOptions {
  int port = 8640;               // on 127.0.0.1; 0: a free one
  std::string assets_dir;        // index.html, view.js, view.css
  std::string dygraphs_dir;      // dygraph.min.js
};

// Joins the run on `node`'s domain, feeds the view until summary.json appears in `results`, then
// shows it until SIGINT/SIGTERM; without `read_only` the page has the run's verbs (swap, inject,
// stop). Exit status as the nodes' (dds::exit_ok, exit_bad_input, exit_failed).
int watch_run(const dds::NodeOptions& node, const std::string& scenario_path, const std::string& results,
              const PageOptions& page, bool read_only);

// `hil replay RUN --view`: the record, paced at `speed` (0: at once), into a view without the run's verbs.
int replay_into_view(const std::string& run, const PageOptions& page, double speed, bool exit_when_done);

}  // namespace hil::view
