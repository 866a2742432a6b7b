// Fuzz target for what reaches the plant from DDS: torque commands of any length with any
// doubles (NaN, ±inf, denormals, huge), contact wrenches alike, safe-stop requests and re-arms,
// in any order, between steps, on either robot. The invariants are the plant's promise
// (SYSTEM.md, plant.hpp): it never applies a non-finite force or one beyond its limit, its state
// stays finite (a numerical failure is undone and latched), and the encoders read finite values.
// Built with libFuzzer (tests/support/libfuzzer.cmake) or as a replay driver over files.
#include "hil/plant/plant.hpp"
#include "fuzz_input.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace {

using Input = hil::test::FuzzInput;

const hil::plant::PlantSimulator& plant(bool arrow) {
  static const auto make = [](const char* robot) {
    hil::plant::PlantConfig c;
    c.robot = robot;
    c.mismatch.mass_scale = 1.05;
    c.mismatch.geometry_offset_m = 2e-4;
    c.mismatch.seed = 1;
    return std::make_unique<hil::plant::PlantSimulator>(c);
  };
  static const auto a = make("arrow");
  static const auto s = make("spider4");
  return arrow ? *a : *s;
}

void check(const hil::plant::PlantSimulator& p, const hil::plant::PlantState& s) {
  const auto& limit = p.info().force_limit;
  if (!s.applied_force.allFinite() || !s.commanded_force.allFinite()) std::abort();
  for (Eigen::Index i = 0; i < s.commanded_force.size(); ++i) {
    if (std::abs(s.commanded_force[i]) > limit[i]) std::abort();
  }
  for (Eigen::Index i = 0; i < s.applied_force.size(); ++i) {
    if (std::abs(s.applied_force[i]) > limit[i] * (1 + 1e-12)) std::abort();
  }
  if (!s.pose.allFinite() || !s.velocity.allFinite() || !s.joint_position.allFinite()) std::abort();
  if (!s.encoder_position.allFinite()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;
  Input in(data, size);
  const hil::plant::PlantSimulator& p = plant(in.byte() % 2 == 0);
  hil::plant::PlantState state = p.initial_state();
  const int actuators = p.info().actuators;
  // At most 200 periods: long enough for the watchdog, the brake and a workspace exit.
  for (int step = 0; step < 200 && !in.empty(); ++step) {
    const std::uint8_t op = in.byte();
    switch (op % 8) {
      case 0:
      case 1:
      case 2: {  // a command, usually of the right length
        const int n = op % 16 < 12 ? actuators : in.byte() % (hil::robots::kMaxActuators + 1);
        hil::robots::ActuatorVector command(n);
        for (int i = 0; i < n; ++i) command[i] = (op & 0x80) ? in.number() : (in.byte() - 128.0) * 10.0;
        (void)p.apply_command(state, command);
        break;
      }
      case 3: {
        hil::robots::Wrench w;
        for (int i = 0; i < 6; ++i) w[i] = (op & 0x80) ? in.number() : (in.byte() - 128.0);
        (void)p.set_wrench(state, w);
        break;
      }
      case 4:
        p.request_safe_stop(state);
        break;
      case 5:
        (void)p.rearm(state);
        break;
      default:  // no message this period
        break;
    }
    p.step(state);
    check(p, state);
  }
  return 0;
}
