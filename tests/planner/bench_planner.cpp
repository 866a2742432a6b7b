// Planning time of a generated 10,000-line program: reading, spline construction with the
// deviation and curvature checks, arc lengths and S-curves (not the resampling, which is lazy).
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <sstream>
#include <string>

namespace {

// A milling-like program: passes of short G1 polylines over a wavy surface, tangent-ish arcs, rapids.
std::string generated_program(int lines) {
  std::ostringstream os;
  os << "G17 G21 G90 G94\nM3 S7000\nG0 X0 Y0 Z5\nG1 Z0 F1200\n";
  int written = 4;
  double x = 0, y = 0;
  int pass = 0;
  while (written < lines - 2) {
    for (int k = 0; k < 200 && written < lines - 4; ++k, ++written) {
      x = (pass % 2 == 0) ? k * 0.5 : 100 - k * 0.5;
      const double z = 2.0 * std::sin(x / 8.0) * std::cos(y / 11.0);
      os << "G1 X" << x << " Y" << y << " Z" << z << "\n";
    }
    os << "G2 X" << x << " Y" << y + 2 << " I0 J1\n";
    y += 2;
    ++pass;
    written += 1;
    if (pass % 10 == 0) {
      os << "G0 Z5\nG1 Z0\n";
      written += 2;
    }
  }
  os << "M5\nM30\n";
  return os.str();
}

void BM_PlanTenThousandLines(benchmark::State& state) {
  const std::string text = generated_program(10000);
  hil::planner::PlanParameters params;
  params.limits = hil::planner::limits_for("spider4");
  params.period_s = 0.4e-3;
  std::size_t segments = 0;
  double duration = 0;
  for (auto _ : state) {
    const auto program = hil::planner::parse_gcode(text, "generated.gcode");
    const auto plan = hil::planner::plan_program(program, params);
    segments = plan->segments().size();
    duration = plan->duration();
    benchmark::DoNotOptimize(plan);
  }
  state.counters["segments"] = static_cast<double>(segments);
  state.counters["program_s"] = duration;
}
BENCHMARK(BM_PlanTenThousandLines)->Unit(benchmark::kMillisecond);

void BM_ParseTenThousandLines(benchmark::State& state) {
  const std::string text = generated_program(10000);
  for (auto _ : state) benchmark::DoNotOptimize(hil::planner::parse_gcode(text, "generated.gcode"));
}
BENCHMARK(BM_ParseTenThousandLines)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
