// hil-view: the live view of a run in the browser (view_session.hpp). The command line only.

#include "view_session.hpp"

#include "hil/dds/node.hpp"
#include "hil/dds/run_protocol.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

using namespace hil;

int main(int argc, char** argv) {
  CLI::App app{"hil-view: the live view of a HIL run in the browser (http://127.0.0.1:PORT/)"};
  dds::NodeOptions node;
  dds::add_node_options(app, node, "hil-view");
  std::string scenario_path, results;
  int port = 8640;
  bool read_only = false;
  std::string assets = HIL_VIEW_ASSETS, dygraphs = "/usr/share/javascript/dygraphs";
  std::string replay;
  double speed = 1.0;
  bool exit_when_done = false;
  app.add_option("--scenario", scenario_path, "the run's scenario (robot, controllers, duration)");
  app.add_option("--replay", replay, "play a recorded run (its record.sqlite) into the view instead of joining a domain");
  app.add_option("--speed", speed, "replay: simulated seconds per wall second (0: at once)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--exit-when-done", exit_when_done, "replay: leave once the record is played (else: until Ctrl-C)");
  app.add_option("--results", results, "the run's results folder, where summary.json appears");
  app.add_option("--port", port, "HTTP port on 127.0.0.1 (0: a free one)")->check(CLI::Range(0, 65535))->capture_default_str();
  app.add_flag("--read-only", read_only, "no buttons: the page only watches");
  app.add_option("--assets", assets, "folder of index.html, view.js, view.css")->capture_default_str();
  app.add_option("--dygraphs", dygraphs, "folder of dygraph.min.js (Debian's libjs-dygraphs)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  dds::setup_logging(node);
  dds::install_stop_handlers();
  view::PageOptions page{port, assets, dygraphs};
  if (!replay.empty()) return view::replay_into_view(replay, page, speed, exit_when_done);
  if (scenario_path.empty()) {
    std::fprintf(stderr, "hil-view: --scenario is required (or --replay RECORD)\n");
    return dds::exit_bad_input;
  }
  return view::watch_run(node, scenario_path, results, page, read_only);
}
