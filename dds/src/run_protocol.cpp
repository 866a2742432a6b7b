#include "hil/dds/run_protocol.hpp"

namespace hil::dds {

bool RunProtocol::poll() {
  wire::RunControl command;
  while (!dispatcher_.shutdown_requested() && node_.next_command(command)) dispatcher_.dispatch(command);
  return !dispatcher_.shutdown_requested() && !stop_requested();
}

}  // namespace hil::dds
