#pragma once
// The planner process: plans a G-code program for one robot with the transport-free core
// (hil::planner::TrajectoryStream) and publishes it as wire::TrajectoryChunk a horizon ahead of
// the plant's simulated time.
//
// Streaming rule, stated once. Chunk c holds samples [100 c, 100 c + 100) of the whole trajectory
// (the last chunk fewer). With the plant at sample k = sim_time / period (the latest sim_time
// of a NodeStatus of role plant and this node's run id, 0 before any) and a horizon of H_s = ceil(horizon / period) samples, the planner has
// published exactly the whole chunks that cover samples [0, k + H_s):
//   published samples = min(total, 100 · ceil((k + H_s) / 100)).
// So at most H_s + 100 samples lie ahead of the plant, and never more than
// ceil(H_s / 100) + 1 chunks from the one the plant is in: the trajectory QoS keeps that many
// (see profiles::trajectory()), so a controller that joins late still gets every chunk from the
// plant's current time on.
//
// Status (NodeStatus, about every 100 ms):
//   STARTING  while reading and checking the program;
//   READY     once the first horizon is published; sim_time = the plan's duration (s);
//   RUNNING   once the plant's time has advanced, while chunks are being topped up;
//             sim_time = the plant time the planner follows;
//   DONE      once the last chunk is published (the process stays for late joiners);
//   FAILED    the program does not parse, cannot be planned or leaves the robot's limits; the
//             message names file and line; the process exits with code 2 after a short linger.
// samples = samples published so far; matched_writers = 1 once a plant's status was seen.
// The message always carries the plan summary (plan id, samples, duration).
// The process ends on RUN_SHUTDOWN (by name or to all) or SIGINT/SIGTERM, with code 0.

#include "hil/dds/node.hpp"

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace hil::planner {

struct PlannerNodeOptions {
  std::string robot;                 // "arrow" or "spider4"
  std::string robot_parameters;      // empty: the shipped robots/<name>/<name>.yaml
  std::string program;               // G-code file
  double feed_override = 1.0;        // multiplies every programmed F; rapids are not affected
  double feed_mm_min = 0.0;          // > 0: the override that makes the first programmed F this feed
  std::vector<double> origin;        // m, base frame; empty: the home tool position
  double rotate_z_deg = 0.0;         // program axes turned about the base z axis
  std::vector<double> tool_angles_deg;  // ARROW θz θx, SPIDER4 φ ψ; empty: the home pose's
  double force_margin = 0.2;         // share of each actuator's limit kept for feedback
  double horizon_s = 2.0;            // simulated seconds published ahead of the plant
  std::string plan_id;               // empty: <program stem>-<robot>-<hash of program and options>
  double failure_linger_s = 2.0;     // how long FAILED is republished before exiting
};

// Adds the planner's own options (not the node options) to a command line.
void add_planner_options(CLI::App& app, PlannerNodeOptions& options);

// The streaming rule above.
[[nodiscard]] std::size_t horizon_samples(double horizon_s, double period_s);
[[nodiscard]] std::size_t plant_sample_index(double sim_time, double period_s);
[[nodiscard]] std::size_t samples_to_publish(std::size_t plant_sample, std::size_t horizon, std::size_t total);

// Runs the process until shutdown; returns its exit code (0, or 2 on a failed program).
int run_planner_node(const hil::dds::NodeOptions& node_options, const PlannerNodeOptions& options);

}  // namespace hil::planner
