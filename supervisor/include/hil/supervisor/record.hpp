#pragma once
// What of a run's record depends on the wall clock. Everything else in summary.json and
// signals.csv of a lockstep run is a function of the scenario alone: two runs of one scenario,
// one after the other or side by side, give the same bytes there (tests/supervisor check it).

#include <array>
#include <string_view>

namespace hil::supervisor {

// Top-level keys of summary.json whose values come from the wall clock or the machine: how long
// the run took, round-trip latencies and the middleware's deadline counters, the nodes' last
// status (its counters and messages), what was observed as it happened (node state changes,
// requests from tools, participants of other runs, controllers that joined), and where the run
// happened (its id, domain, the real-time scheduling the machine granted).
inline constexpr std::array<std::string_view, 10> kWallClockSummaryKeys{
    "wall_time_s", "latency_us", "deadline_misses", "nodes", "observed_events", "foreign_participants",
    "joined_controllers", "run_id", "domain", "scheduling"};

// Columns of signals.csv measured on the wall clock: the command round trip of the step.
inline constexpr std::array<std::string_view, 1> kWallClockCsvColumns{"latency_us"};

}  // namespace hil::supervisor
