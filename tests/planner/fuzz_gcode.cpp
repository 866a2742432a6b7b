// Fuzz target for the G-code reader, the robot-free planner and the robot mapping: any input
// either parses or throws GcodeError; a parsed program either plans or throws PlanError; a plan
// either maps onto each robot (the IKM stream: every sample inside the workspace, with finite
// actuator motion; the stream checked the actuator forces when it was built) or the mapping
// throws PlanError. Nothing else happens.
// Built with libFuzzer (clang -fsanitize=fuzzer) or, without clang, as a replay driver over files.
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/robots/robot.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string_view>

namespace {

void check_stream(const std::shared_ptr<const hil::planner::Plan>& plan,
                  const std::shared_ptr<const hil::robots::Robot>& robot) {
  // The stream checks every sample (IKM and inverse dynamics): bounded, for the per-input timeout.
  if (plan->sample_count() > 10000) return;
  try {
    hil::planner::TrajectoryStream stream(plan, robot, hil::planner::default_placement(*robot));
    hil::planner::TrajectorySample s;
    const std::size_t n = stream.total_samples();
    for (std::size_t k = 0; k < n; k += 1 + n / 64) {
      stream.sample(k, s);
      if (!s.x.allFinite() || !s.q.allFinite() || !s.qd.allFinite() || !s.qdd.allFinite()) std::abort();
      if (!robot->workspace_violation(s.x).empty()) std::abort();
    }
  } catch (const hil::planner::PlanError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hil::planner::GcodeProgram program;
  try {
    program = hil::planner::parse_gcode(text, "fuzz.gcode");
  } catch (const hil::planner::GcodeError& e) {
    if (e.line() < 1 || e.column() < 1) std::abort();  // every refusal points somewhere
    return 0;
  }
  // Plan only what a test machine can do in bounded time: a few short moves.
  if (program.moves.size() > 32) return 0;
  for (const auto& mv : program.moves)
    if (mv.start.cwiseAbs().maxCoeff() > 0.5 || mv.end.cwiseAbs().maxCoeff() > 0.5) return 0;
  hil::planner::PlanParameters params;
  params.limits = hil::planner::limits_for("spider4");
  params.period_s = 0.4e-3;
  try {
    const auto plan = hil::planner::plan_program(program, params);
    hil::planner::PathSampler sampler(plan);
    hil::planner::PathSample s;
    for (std::size_t k = 0; k < sampler.size(); k += 1 + sampler.size() / 64) {
      sampler.sample(k, s);
      if (!s.position.allFinite() || !s.velocity.allFinite()) std::abort();
    }
    static const std::shared_ptr<const hil::robots::Robot> spider4 = hil::robots::make_robot("spider4");
    check_stream(plan, spider4);  // planned at SPIDER4's period above
  } catch (const hil::planner::PlanError&) {
  }
  try {
    static const std::shared_ptr<const hil::robots::Robot> arrow = hil::robots::make_robot("arrow");
    hil::planner::PlanParameters arrow_params;
    arrow_params.limits = hil::planner::limits_for("arrow");
    arrow_params.period_s = arrow->info().period_s;
    check_stream(hil::planner::plan_program(program, arrow_params), arrow);
  } catch (const hil::planner::PlanError&) {
  }
  return 0;
}
