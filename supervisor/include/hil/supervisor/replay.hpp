#pragma once
// `hil replay RUN --controller LAW [--gains FILE]`: a regression check of a controller against a
// recorded run, open loop. The run's record (record.sqlite, topic_record.hpp) gives every joint
// state the plant published and the plan; the law answers each of them as the owner would (its
// own step, never a standby's tracking), and its commands are compared with the ones the run
// recorded: the answer the plant applied to each step, and each recorded controller's own.
// Transport-free: the law and the control loop are hil-controller's, in this process.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hil::supervisor {

struct ReplayRequest {
  std::string run;      // a results folder, or its record.sqlite
  std::string law;      // the law to replay
  std::string gains;    // empty: the recorded controller's gains if one ran this law, else the shipped file
  std::string out;      // empty: no files; else replay.json and replay.csv in this folder
  std::optional<double> tolerance;  // largest |difference| (N or N·m) still passing
};

// How the replayed commands differ from one recorded stream, per actuator.
struct CommandDifference {
  std::string against;       // "applied" (what the plant applied to each step) or a controller's name
  std::string recorded_law;  // the law of that stream ("" for a mix, e.g. across a swap)
  std::uint64_t steps = 0;   // steps compared
  std::vector<double> rms;           // RMS of replayed − recorded
  std::vector<double> max_abs;       // largest |replayed − recorded|
  std::vector<double> rms_recorded;  // RMS of the recorded commands: the scale
  double worst = 0;          // largest |difference| of any actuator
  int worst_actuator = -1;   // 0-based
  double worst_time_s = 0;
  std::uint32_t worst_gcode_line = 0;
};

struct ReplayResult {
  std::string robot;
  std::string law;
  std::string gains;                // as used ("" the shipped file)
  std::uint64_t joint_states = 0;   // answered
  std::uint64_t refused = 0;        // joint states the loop refused (not finite, wrong size)
  std::vector<std::string> actuator_names;
  std::vector<CommandDifference> differences;  // "applied" first, then every recorded controller
};

// Throws RecordError (naming the file) for a missing or foreign record, std::invalid_argument or
// GainsError for an unknown law or bad gains file.
ReplayResult replay(const ReplayRequest& request);

// Prints the table; returns 0, or 1 when a tolerance was given and the difference to the applied
// commands exceeds it.
int print_replay(const ReplayRequest& request, const ReplayResult& result);

}  // namespace hil::supervisor
