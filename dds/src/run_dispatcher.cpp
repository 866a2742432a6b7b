// The run protocol's checks and verbs (run_dispatcher.hpp).

#include "hil/dds/run_dispatcher.hpp"

#include <spdlog/spdlog.h>

#include <bit>
#include <cmath>
#include <limits>

namespace hil::dds {

void RunDispatcher::dispatch(const wire::RunControl& c) {
  if (shutdown_ || !addressed_to(c, name_)) return;
  const auto [it, fresh] = seen_.emplace(c.id, static_cast<int>(c.command), c.target, c.argument,
                                         std::bit_cast<std::uint64_t>(c.value), std::bit_cast<std::uint64_t>(c.at_time_s));
  if (!fresh) return;
  order_.push_back(it);
  if (order_.size() > kRemembered) {
    seen_.erase(order_.front());
    order_.pop_front();
  }
  const bool by_name = c.target == name_;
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
      const bool timed = c.command == wire::RunCommandKind::swap && c.target.empty() && c.at_time_s != 0.0;
      if (!by_name && !timed) return;  // a swap names the node it concerns, or is a timed one for all
      if (role_ == wire::NodeRole::supervisor) {
        if (by_name && c.command == wire::RunCommandKind::swap) component_.swap_request(c);
        return;
      }
      const double v = std::round(c.value);
      constexpr auto kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
      if (!(v >= 0.0 && v <= kMax)) {
        spdlog::error("run control {}: strength {} is not in 0..{}; ignored", c.id, c.value,
                      std::numeric_limits<std::int32_t>::max());
        return;
      }
      if (timed) {
        if (!std::isfinite(c.at_time_s) || c.at_time_s < 0.0 || c.argument.empty()) {
          spdlog::error("run control {}: a timed swap needs a controller (argument '{}') and a simulated time "
                        "(at_time_s {} s, > 0); ignored",
                        c.id, c.argument, c.at_time_s);
          return;
        }
        component_.timed_swap(c.argument, static_cast<std::uint32_t>(v), c.at_time_s);
        return;
      }
      component_.set_strength(static_cast<std::uint32_t>(v), c.command == wire::RunCommandKind::swap);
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
