// MillingModel::evaluate() and StockMaterial::remove_tool_at() may run wherever a wrench is
// needed at the control rate: they must not touch the heap. Global operator new is replaced by a counting one for this executable.
#include "hil/supervisor/milling.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& t) noexcept { return operator new(size, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace hs = hil::supervisor;

TEST(MillingNoAllocation, EvaluateAndMaterialRemovalDoNotAllocate) {
  hs::MillingParameters p;
  p.coefficients = hs::CuttingCoefficients::aluminium_7075();
  p.tool.teeth = 4;
  p.stock.min_m = Eigen::Vector3d(-0.1, -0.1, -0.05);
  p.stock.max_m = Eigen::Vector3d(0.1, 0.1, 0.0);
  const hs::MillingModel model(p);

  // The counter does count (so a zero below means something).
  const long probe = g_allocations.load();
  double* volatile allocated = new double(1.0);  // volatile: the pair cannot be elided
  delete allocated;
  ASSERT_EQ(g_allocations.load(), probe + 1);

  hs::StockMaterial material(model, 0.25e-3);  // built before counting: it owns its grid
  hs::MillingInput in;
  in.spindle = hs::SpindleDirection::clockwise;
  in.spindle_rpm = 12000.0;
  double checksum = 0.0;
  int engaged = 0;
  const long before = g_allocations.load();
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
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_GT(engaged, 1000);  // the loop did cut
  EXPECT_TRUE(std::isfinite(checksum));
  EXPECT_GT(material.removed_volume_m3(), 0.0);
}
