#pragma once
// One run of a lockstep scenario in one process, without DDS: the planner's stream, the plant
// loop (plant/src/plant_loop.hpp), one control loop per controller (controller/src/control_loop.hpp),
// the contact wrenches (disturbance_feed.hpp) and the record (run_recorder.hpp), stepped as the
// processes step over DDS in lockstep:
//   the plan is handed out a second ahead of the plant, as the planner streams it; per step k the
//   plant's wrench and records, the record to the recorder, every controller's answer (the loser
//   of a scheduled swap withholding its one), the plant's decision and its step.
// The same components and the same order give the DDS lockstep run's numbers bit for bit (tests:
// tests/supervisor/test_batch.cpp). It writes the results folder `hil run` writes: summary.json
// and signals.csv here, the plots and report.md by supervisor/report.py.

#include "hil/planner/trajectory_stream.hpp"
#include "hil/supervisor/scenario.hpp"

#include <functional>
#include <memory>
#include <string>

namespace hil::supervisor {

// The scenario's plan, if it can run in one process; throws ScenarioError naming the file and
// key otherwise (real-time timing, or a program the planner refuses).
std::unique_ptr<planner::TrajectoryStream> batch_plan(const Scenario& scenario);

// Runs the scenario and writes OUT/summary.json and OUT/signals.csv; returns 0 when the run is
// ok, 1 when it is not (the summary says why). Throws (naming the file and key) for a scenario
// that cannot run in one process: real-time timing, or a program the planner refuses.
// `stop_requested` is asked now and then: once true, the run ends "interrupted" and what it
// recorded so far is written. `record`: also OUT/record.sqlite (topic_record.hpp). Off by
// default: a study writes hundreds of runs, each of which the same scenario reproduces exactly.
int run_in_process(const Scenario& scenario, const std::string& out,
                   const std::function<bool()>& stop_requested = [] { return false; }, bool record = false);

}  // namespace hil::supervisor
