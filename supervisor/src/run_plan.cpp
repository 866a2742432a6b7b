#include "hil/supervisor/run_plan.hpp"

#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/robots/robot.hpp"

namespace hil::supervisor {

double feed_override(const Scenario& s) {
  if (!s.feed_mm_min) return 1.0;
  try {
    return planner::feed_override_for(planner::read_gcode_file(s.program), *s.feed_mm_min);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(s.file + ": 'feed_mm_min': " + e.what());
  }
}

std::unique_ptr<planner::TrajectoryStream> plan_scenario(const Scenario& s) {
  const std::shared_ptr<const robots::Robot> robot = robots::make_robot(s.robot);
  planner::PlanParameters params;
  params.limits = planner::limits_for(robot->info().name);
  params.period_s = robot->info().period_s;
  params.path.feed_override = feed_override(s);
  const auto plan = planner::plan_program(planner::read_gcode_file(s.program), params);
  return std::make_unique<planner::TrajectoryStream>(plan, robot, planner::default_placement(*robot));
}

plant::PlantOptions plant_options(const Scenario& s) {
  plant::PlantOptions o;
  o.robot = s.robot;
  o.timing = s.timing;
  o.seed = s.seed;
  o.step_timeout_s = s.step_timeout_s;
  o.machine = s.machine;
  o.wait_wrench_horizon = s.milling.enabled || !s.wrenches.empty();
  if (const auto* strongest = strongest_controller(s); strongest && s.timing == "lockstep") {
    o.first_owner = strongest->name;
  }
  return o;
}

}  // namespace hil::supervisor
