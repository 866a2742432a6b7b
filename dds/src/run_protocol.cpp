#include "hil/dds/run_protocol.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>

namespace hil::dds {

bool RunProtocol::poll() {
  wire::RunControl command;
  while (!shutdown_ && node_.next_command(command)) dispatch(command);
  return !shutdown_ && !stop_requested();
}

void RunProtocol::dispatch(const wire::RunControl& c) {
  if (!seen_.emplace(c.id, static_cast<int>(c.command), c.target, c.argument, c.value, c.at_time_s).second) return;
  const bool by_name = c.target == node_.name();
  switch (c.command) {
    case wire::RunCommandKind::start:
      if (!std::isfinite(c.value) || c.value <= 0.0) {
        spdlog::warn("RUN_START {} ignored: value {} is not a run duration (simulated s, > 0)", c.id, c.value);
        return;
      }
      component_.start(c.value);
      return;
    case wire::RunCommandKind::stop:
      component_.stop();
      return;
    case wire::RunCommandKind::rearm:
      component_.rearm();
      return;
    case wire::RunCommandKind::swap:
    case wire::RunCommandKind::set_strength: {
      if (!by_name) return;  // a swap names the node it concerns
      if (node_.status().role == wire::NodeRole::supervisor) {
        if (c.command == wire::RunCommandKind::swap) component_.swap_request(c);
        return;
      }
      if (!std::isfinite(c.at_time_s) || c.at_time_s < 0.0) {
        spdlog::error("run control {}: at_time_s {} is not a simulated time (s, >= 0); ignored", c.id, c.at_time_s);
        return;
      }
      const double v = std::round(c.value);
      constexpr auto kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
      if (!(v >= 0.0 && v <= kMax)) {
        spdlog::error("run control {}: strength {} is not in 0..{}; ignored", c.id, c.value,
                      std::numeric_limits<std::int32_t>::max());
        return;
      }
      component_.set_strength(static_cast<std::uint32_t>(v), c.command == wire::RunCommandKind::swap, c.at_time_s);
      return;
    }
    case wire::RunCommandKind::retire:
      if (by_name) component_.retire_request(c);
      return;
    case wire::RunCommandKind::shutdown:
      shutdown_ = true;
      component_.shutdown();
      return;
    case wire::RunCommandKind::configure:
      return;
  }
}

}  // namespace hil::dds
