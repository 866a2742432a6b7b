#pragma once
// A scenario turned into what each part of its run is given: the planner's feed and plan, the
// plant's options, the controllers' swap schedule. One place for both ways of running it: the
// launcher puts them on the processes' command lines, the batch runner builds the parts from them.

#include "hil/planner/trajectory_stream.hpp"
#include "hil/supervisor/scenario.hpp"
#include "plant_loop.hpp"

#include <memory>

namespace hil::supervisor {

// feed_mm_min is the forward speed F of the program's cutting moves, as the papers state it: the
// first programmed feed becomes F and any other feeds of the program scale with it. 1 without
// feed_mm_min. Throws ScenarioError when the program has no feed to scale.
double feed_override(const Scenario& scenario);

// The program as hil-planner plans and streams it (its defaults: the workspace centre, home
// orientation, the robot's period), every sample checked against the workspace and the actuators.
// Throws the planner's error, which names the program's line.
std::unique_ptr<planner::TrajectoryStream> plan_scenario(const Scenario& scenario);

// The plant's options for the scenario (hil-plant's command line: plant::plant_arguments).
plant::PlantOptions plant_options(const Scenario& scenario);

}  // namespace hil::supervisor
