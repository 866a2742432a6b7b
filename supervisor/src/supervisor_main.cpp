// hil-supervisor: drives one HIL run, injects disturbances, records and reports.

#include "supervisor_node.hpp"

#include "hil/dds/run_protocol.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hil-supervisor: drives a HIL run, injects disturbances, records and reports"};
  hil::supervisor::SupervisorOptions options;
  hil::supervisor::add_supervisor_options(app, options);
  CLI11_PARSE(app, argc, argv);
  hil::dds::setup_logging(options.node);
  hil::dds::install_stop_handlers();
  return hil::supervisor::run_supervisor(std::move(options));
}
