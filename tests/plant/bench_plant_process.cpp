// Real-time factor of the hil-plant process in lockstep: this program is the controller and
// answers every joint state at once with a constant command (the nominal gravity hold at home),
// while draining the plant truth as the supervisor would. Not a test: prints figures.
//
//   bench_plant_process --robot arrow --dds fastdds --controller-dds fastdds --duration 2

#include "plant_process_support.hpp"

#include <CLI/CLI.hpp>

using namespace hil;
using namespace hil::plant::test;

int main(int argc, char** argv) {
  CLI::App app{"real-time factor of hil-plant in lockstep with a constant command"};
  std::string robot = "arrow", plant_dds = "fastdds", controller_dds = "fastdds";
  double duration = 2.0;
  int domain = 78;
  app.add_option("--robot", robot)->check(CLI::IsMember({"arrow", "spider4"}))->capture_default_str();
  app.add_option("--dds", plant_dds, "plant's vendor")->check(CLI::IsMember({"fastdds", "cyclonedds"}))->capture_default_str();
  app.add_option("--controller-dds", controller_dds, "this program's vendor")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}))
      ->capture_default_str();
  app.add_option("--duration", duration, "simulated seconds")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--domain", domain)->check(CLI::Range(0, 232))->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const auto nominal = robots::make_robot(robot);
  const auto& info = nominal->info();
  robots::InverseJacobian J;
  nominal->inverse_jacobian(info.home, J);
  robots::ActuatorVector hold;
  plant::gravity_hold(*nominal, info.home, J, hold);
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / info.period_s));

  PlantProcess plant(dds::parse_vendor(plant_dds), domain,
                     {"--robot", robot, "--timing", "lockstep", "--step-timeout", "2", "--log-level", "warn"}, "bench");
  TestSide side(dds::parse_vendor(controller_dds), domain, dds::loop_timing("lockstep", info.period_s, 2.0));
  auto writer = side.command_writer();
  if (!side.wait_ready(1)) {
    std::fprintf(stderr, "plant not ready:\n%s\n", plant.log().c_str());
    return 1;
  }
  RunRecord rec;
  side.send(wire::RunCommandKind::start, duration);
  std::uint64_t answered = 0;
  Clock::time_point first{}, last{};
  const auto end = Clock::now() + 600s;
  wire::JointState js;
  while (rec.truths.size() < steps && Clock::now() < end) {
    while (side.joint_states->take(js)) {
      if (js.sequence_number == wire::kNoStep) continue;
      if (answered == 0) first = Clock::now();
      writer->write(make_command(js.sequence_number, "bench", 10, hold));
      ++answered;
    }
    wire::PlantTruth t;
    while (side.truths->take(t)) rec.truths.push_back(t);
    last = Clock::now();
    side.joint_states->wait(2ms);
  }
  if (rec.truths.size() != steps) {
    std::fprintf(stderr, "only %zu of %llu truths\n%s\n", rec.truths.size(), static_cast<unsigned long long>(steps),
                 plant.log().c_str());
    return 1;
  }
  const double wall = std::chrono::duration<double>(last - first).count();
  std::printf("%s, plant on %s, controller on %s: %llu lockstep steps (%.2f s simulated) in %.3f s wall: "
              "%.0f steps/s, %.1f us per step (plant + DDS round trip), real-time factor %.2f\n",
              robot.c_str(), plant_dds.c_str(), controller_dds.c_str(), static_cast<unsigned long long>(steps),
              duration, wall, static_cast<double>(steps) / wall, wall / static_cast<double>(steps) * 1e6,
              duration / wall);
  side.send(wire::RunCommandKind::shutdown);
  plant.process->wait(10s);
  return 0;
}
