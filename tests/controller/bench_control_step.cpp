// One control step per law on the real models, with the shipped gains (not run by ctest):
//   ./tests/controller/controller_benchmark
#include "hil/controller/law.hpp"
#include "hil/robots/robot.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

using namespace hil;

void control_step(benchmark::State& bench, const char* robot_name, const char* law_name) {
  const auto robot = robots::make_robot(robot_name);
  const auto law = controller::make_law(robot_name, law_name, "", *robot);
  auto state = law->make_state();
  controller::Reference r;
  r.x = robot->info().home;
  r.xd = robots::PoseVector::Zero(r.x.size());
  r.xdd = robots::PoseVector::Zero(r.x.size());
  r.xd[0] = 0.02;
  r.xdd[1] = 0.1;
  robots::actuator_motion(*robot, r.x, r.xd, r.xdd, r.q, r.qd, r.qdd);
  controller::Measurement m{0.0, r.q};
  long k = 0;
  for (auto _ : bench) {
    m.time_s = static_cast<double>(k) * law->sample_period();
    m.q[0] = r.q[0] + 1e-6 * static_cast<double>(k % 7);  // keep the filters and integrals busy
    const controller::Command c = law->step(*state, m, r);
    benchmark::DoNotOptimize(c.force.data());
    ++k;
  }
}

BENCHMARK_CAPTURE(control_step, arrow_pid, "arrow", "pid")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, arrow_pidff, "arrow", "pidff")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, spider4_pid, "spider4", "pid")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, spider4_pid_ff, "spider4", "pid_ff")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, spider4_rise, "spider4", "rise")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, spider4_rise_ff, "spider4", "rise_ff")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(control_step, spider4_rise_ff_ag, "spider4", "rise_ff_ag")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
