// Cost of one plant period per robot, and the real-time factor of the plant alone in lockstep
// with a constant command. Not run by ctest:
//   /work/build-<name>/tests/plant/bench_plant --benchmark_min_time=2
// "rtf" is simulated seconds per wall-clock second (> 1: faster than real time).

#include "hil/plant/plant.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

namespace {

using hil::plant::PlantConfig;
using hil::plant::PlantSimulator;
using hil::plant::PlantState;
using hil::robots::ActuatorVector;

// SPIDER4 with the catalogue's gearheads (220 N·m/arcmin, 1 arcmin of backlash) on its chains.
constexpr double kGearStiffness = 220.0 / 2.908882086657216e-4;
constexpr double kGearPlay = 2.908882086657216e-4;

std::unique_ptr<PlantSimulator> make_plant(const std::string& robot, int substeps, bool friction,
                                           bool gearheads = false) {
  PlantConfig c;
  c.robot = robot;
  if (gearheads) {
    c.gearhead.stiffness = {kGearStiffness, kGearStiffness, kGearStiffness, kGearStiffness, 0.0, 0.0};
    c.gearhead.backlash = {kGearPlay, kGearPlay, kGearPlay, kGearPlay, 0.0, 0.0};
  }
  c.substeps = substeps;
  c.friction.enabled = friction;
  c.mismatch.mass_scale = 1.05;
  c.encoder.noise_counts = {0.3};
  return std::make_unique<PlantSimulator>(c);
}

// The constant command holds the machine against gravity at home (minimum-norm hold of the
// true model) plus 1 % of each limit: the machine moves slowly, the step does its full work
// (friction, wrench mapping, IKM, encoders, noise) on every period.
void run(benchmark::State& bench, const std::string& robot, int substeps, bool brake, bool gearheads = false) {
  const auto plant = make_plant(robot, substeps, true, gearheads);
  PlantState s = plant->initial_state();
  hil::robots::InverseJacobian J;
  plant->robot().inverse_jacobian(s.pose, J);
  ActuatorVector command;
  hil::plant::gravity_hold(plant->robot(), s.pose, J, command);
  hil::robots::Wrench w = hil::robots::Wrench::Zero();
  w.head<3>() << 20.0, 0.0, -30.0;
  plant->set_wrench(s, w);
  if (brake) plant->request_safe_stop(s);
  const PlantState start = s;
  long periods = 0;
  for (auto _ : bench) {
    if (!brake) plant->apply_command(s, command);
    plant->step(s);
    benchmark::DoNotOptimize(s.encoder_position.data());
    if (++periods % 20000 == 0) s = start;  // stay near home whatever the command does
  }
  bench.counters["substeps"] = plant->substeps();
  bench.counters["period_us"] = plant->period_s() * 1e6;
  bench.counters["rtf"] = benchmark::Counter(static_cast<double>(bench.iterations()) * plant->period_s(),
                                             benchmark::Counter::kIsRate);
  bench.SetLabel(robot + (brake ? " braking" : " commanded") + (gearheads ? ", compliant gearheads" : ""));
}

void BM_PlantStep_Arrow(benchmark::State& b) { run(b, "arrow", 0, false); }
void BM_PlantStep_Spider4(benchmark::State& b) { run(b, "spider4", 0, false); }
void BM_PlantStep_Arrow_OneSubstep(benchmark::State& b) { run(b, "arrow", 1, false); }
void BM_PlantStep_Spider4_OneSubstep(benchmark::State& b) { run(b, "spider4", 1, false); }
void BM_PlantStep_Arrow_Braking(benchmark::State& b) { run(b, "arrow", 0, true); }
void BM_PlantStep_Spider4_Braking(benchmark::State& b) { run(b, "spider4", 0, true); }
void BM_PlantStep_Spider4_Gearheads(benchmark::State& b) { run(b, "spider4", 0, false, true); }

BENCHMARK(BM_PlantStep_Arrow)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Spider4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Arrow_OneSubstep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Spider4_OneSubstep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Arrow_Braking)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Spider4_Braking)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep_Spider4_Gearheads)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
