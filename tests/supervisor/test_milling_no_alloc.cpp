// MillingModel::evaluate() and StockMaterial::remove_tool_at() may run wherever a wrench is
// needed at the control rate: they must not touch the heap (counted at malloc:
// tests/support/malloc_limiter.hpp).
#include "hil/supervisor/milling.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

namespace hs = hil::supervisor;

TEST(MillingNoAllocation, EvaluateAndMaterialRemovalDoNotAllocate) {
  hs::MillingParameters p;
  p.coefficients = hs::CuttingCoefficients::aluminium_7075();
  p.tool.teeth = 4;
  p.stock.min_m = Eigen::Vector3d(-0.1, -0.1, -0.05);
  p.stock.max_m = Eigen::Vector3d(0.1, 0.1, 0.0);
  const hs::MillingModel model(p);

  // The counter does count (so a zero below means something).
  {
    const hil::test::MallocLimiter probe;
    double* volatile allocated = new double(1.0);  // volatile: the pair cannot be elided
    delete allocated;
    ASSERT_EQ(probe.count(), 1);
  }

  hs::StockMaterial material(model, 0.25e-3);  // built before counting: it owns its grid
  hs::MillingInput in;
  in.spindle = hs::SpindleDirection::clockwise;
  in.spindle_rpm = 12000.0;
  double checksum = 0.0;
  int engaged = 0;
  long allocations = 0;
  {
    const hil::test::MallocLimiter limiter;
    for (int k = 0; k < 20000; ++k) {
      const double t = k * 0.2e-3;
      // A path that goes in and out of the stock, over its edge and above it.
      in.tip_position_m = Eigen::Vector3d(0.11 * std::sin(0.7 * t), 0.11 * std::cos(0.5 * t), -0.004 + 0.003 * std::sin(t));
      in.velocity_m_s = Eigen::Vector3d(0.077 * std::cos(0.7 * t), -0.055 * std::sin(0.5 * t), 0.003 * std::cos(t));
      in.spindle_angle_rad = 2 * 3.141592653589793 * 200.0 * t;
      const hs::MillingResult r = model.evaluate(in);
      const hs::MillingResult remaining = model.evaluate(in, material);
      material.remove_tool_at(in.tip_position_m);
      checksum += r.wrench.norm() + remaining.wrench.norm();
      engaged += r.engaged_teeth;
    }
    allocations = limiter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(engaged, 1000);  // the loop did cut
  EXPECT_TRUE(std::isfinite(checksum));
  EXPECT_GT(material.removed_volume_m3(), 0.0);
}
