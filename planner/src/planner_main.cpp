// hil-planner: G-code → constant-feed, jerk-limited trajectory → TrajectoryChunks on DDS,
// a horizon ahead of the plant. See planner_node.hpp for the streaming rule and the status.

#include "planner_node.hpp"

#include "hil/dds/node.hpp"
#include "hil/dds/run_protocol.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <exception>

int main(int argc, char** argv) {
  CLI::App app{
      "hil-planner: plans a G-code program for ARROW or SPIDER4 and publishes its trajectory chunks "
      "(joint and Cartesian desired values and derivatives) a horizon ahead of the plant's time."};
  app.footer(
      "Feed: --feed-override multiplies every programmed F (a CNC's override knob); rapids run at the "
      "machine's rapid speed.\n"
      "The whole program is checked against the workspace and the actuator limits before anything is "
      "published. A program that does not parse or violates a limit is reported (file and line) on stderr "
      "and as NodeStatus FAILED; the exit code is then 2. Usage errors also exit with 2.\n"
      "Status: READY once the first horizon is published (sim_time = plan duration in s), RUNNING while "
      "following the plant, DONE once the last chunk is out; the process stays until RUN_SHUTDOWN or "
      "SIGINT/SIGTERM so late joiners get the transient-local chunks.");
  hil::dds::NodeOptions node_options;
  hil::planner::PlannerNodeOptions options;
  hil::dds::add_node_options(app, node_options, "planner");
  hil::planner::add_planner_options(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  hil::dds::setup_logging(node_options);
  hil::dds::install_stop_handlers();
  try {
    return hil::planner::run_planner_node(node_options, options);
  } catch (const std::exception& e) {
    // Before the node exists (no participant) there is nobody to tell but stderr.
    spdlog::error("{}", e.what());
    return hil::dds::exit_bad_input;
  }
}
