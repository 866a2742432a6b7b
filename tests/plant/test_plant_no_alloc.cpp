// The real-time calls never touch the heap: every malloc of the test's thread is counted while a
// limiter is alive (tests/support/malloc_limiter.hpp), operator new's and Eigen's alike.

#include "hil/plant/plant.hpp"
#include "plant_test_support.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <new>

namespace hil::plant::test {
namespace {

using CountAllocations = hil::test::MallocLimiter;

class PlantNoAlloc : public testing::TestWithParam<std::string> {};

TEST_P(PlantNoAlloc, StepAndCommandsDoNotAllocateInAnyMode) {
  PlantConfig c;
  c.robot = GetParam() == "spider4-gearheads" ? "spider4" : GetParam();
  if (GetParam() == "spider4-gearheads") {  // the catalogue's gearheads, 220 N·m/arcmin and 1 arcmin
    c.gearhead.stiffness = {756304.3, 756304.3, 756304.3, 756304.3, 0.0, 0.0};
    c.gearhead.backlash = {2.909e-4, 2.909e-4, 2.909e-4, 2.909e-4, 0.0, 0.0};
  }
  c.encoder.noise_counts = {0.5};
  c.mismatch.geometry_offset_m = 1e-4;
  const PlantSimulator plant(c);
  PlantState s = plant.initial_state();
  ActuatorVector force(plant.info().actuators);
  ActuatorVector nan_cmd = ActuatorVector::Constant(plant.info().actuators, std::numeric_limits<double>::quiet_NaN());
  ActuatorVector big = 10.0 * plant.info().force_limit;
  hil::robots::Wrench w = hil::robots::Wrench::Zero();
  w[2] = 30.0;
  long allocations = 0;
  {
    const CountAllocations guard;
    plant.set_wrench(s, w);
    for (int k = 0; k < 50; ++k) plant.step(s);  // holding
    for (int k = 0; k < 200; ++k) {
      force.setZero();
      plant.apply_command(s, force);
      plant.step(s);
    }
    plant.apply_command(s, nan_cmd);
    plant.apply_command(s, big);
    plant.step(s);
    for (int k = 0; k < 50; ++k) plant.step(s);  // watchdog → safe stop, braking
    plant.request_safe_stop(s);
    plant.apply_command(s, force);
    plant.rearm(s);
    plant.step(s);
    allocations = guard.count();
  }
  EXPECT_EQ(s.mode, PlantMode::Holding);
  EXPECT_EQ(s.counters.safe_stops, 1u);
  EXPECT_EQ(allocations, 0);
}

TEST(PlantNoAllocGuard, CountsAnAllocation) {
  long n = 0;
  {
    const CountAllocations guard;
    double* volatile p = new double(1.0);  // volatile: the allocation may not be elided
    n = guard.count();
    delete p;
  }
  EXPECT_EQ(n, 1);
}

INSTANTIATE_TEST_SUITE_P(BothRobots, PlantNoAlloc, testing::Values("arrow", "spider4", "spider4-gearheads"),
                         [](const testing::TestParamInfo<std::string>& i) {
                           std::string name = i.param;
                           for (char& ch : name) ch = ch == '-' ? '_' : ch;
                           return name;
                         });

}  // namespace
}  // namespace hil::plant::test
