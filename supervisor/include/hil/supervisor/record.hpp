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
// happened (its id, domain, the real-time scheduling the machine granted), and how late the
// real-time plant's loop woke (null in lockstep).
inline constexpr std::array<std::string_view, 11> kWallClockSummaryKeys{
    "wall_time_s", "latency_us", "deadline_misses", "nodes", "observed_events", "foreign_participants",
    "joined_controllers", "run_id", "domain", "scheduling", "plant_tick_lateness_us"};

// Columns of signals.csv measured on the wall clock: the command round trip of the step and how
// late the plant woke for it (both 0 in lockstep but for the round trip).
inline constexpr std::array<std::string_view, 2> kWallClockCsvColumns{"latency_us", "tick_late_us"};

}  // namespace hil::supervisor
