// Fuzz target for the G-code reader and the robot-free planner: any input either parses or
// throws GcodeError; a parsed program either plans or throws PlanError; nothing else happens.
// Built with libFuzzer (clang -fsanitize=fuzzer) or, without clang, as a replay driver over files.
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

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
  } catch (const hil::planner::PlanError&) {
  }
  return 0;
}
