// hil-controller: one control law of the papers (ARROW pid/pidff, SPIDER4 pid/pid_ff/rise/rise_ff/
// rise_ff_ag) answering the plant's joint states over DDS, as owner or hot standby (the plant
// applies the strongest live controller's answers). See controller_node.hpp for the loop, the status and the trajectory memory.

#include "controller_node.hpp"

#include "hil/dds/node.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <exception>
#include <memory>

int main(int argc, char** argv) {
  CLI::App app{
      "hil-controller: runs one control law against the plant over DDS. Answers every joint state with a "
      "torque command carrying its strength; while another controller owns the plant it runs as a hot "
      "standby, so raising its strength (RUN_SWAP) hands over without a jump."};
  app.footer(
      "Real time: --rt-policy/--rt-priority, --lock-memory and --cpu are each reported as granted or refused; "
      "a refusal is a warning and the controller carries on, unless --rt-insist is given: then it exits with "
      "code 3 naming what was refused.\n"
      "Exit codes: 0 after RUN_SHUTDOWN or SIGINT/SIGTERM; 1 for a failure while running; 2 for usage or "
      "configuration errors (unknown law, bad gains file); 3 for refused real-time settings with --rt-insist.");
  hil::dds::NodeOptions node_options;
  hil::controller::ControllerOptions options;
  hil::dds::add_node_options(app, node_options, "controller");
  hil::controller::add_controller_options(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? hil::dds::exit_ok : hil::dds::exit_bad_input;
  }
  hil::dds::setup_logging(node_options);
  hil::dds::install_stop_handlers();
  std::unique_ptr<hil::controller::ControllerNode> node;
  try {
    node = std::make_unique<hil::controller::ControllerNode>(node_options, options);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return hil::dds::exit_bad_input;
  }
  try {
    return node->run();
  } catch (const std::exception& e) {
    spdlog::error("controller failed: {}", e.what());
    return hil::dds::exit_failed;
  }
}
