#pragma once
// Shared pieces of the plant tests: a reference motion around home and a computed-torque
// controller that follows it, so the plant can be exercised over seconds without leaving the
// workspace. The controller reads the true state (these tests check the plant, not a law).

#include "hil/plant/plant.hpp"
#include "hil/robots/robot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace hil::plant::test {

using hil::robots::ActuatorVector;
using hil::robots::PoseVector;
using hil::robots::Robot;

// x_ref(t) = home + a ⊙ sin(2π f t + φ_i): a few centimetres and a few degrees at 1 Hz.
struct ReferenceMotion {
  PoseVector center;
  PoseVector amplitude;
  double frequency_hz = 1.0;

  static ReferenceMotion around_home(const hil::robots::RobotInfo& info, double scale = 1.0) {
    ReferenceMotion r;
    r.center = info.home;
    r.amplitude.resize(info.dof);
    for (int i = 0; i < info.dof; ++i) r.amplitude[i] = scale * (info.pose_is_angle[i] ? 0.05 : 0.02);
    r.angle_coordinates = info.pose_is_angle;
    return r;
  }

  // The same with the orientation coordinates held (every angle's amplitude zero).
  [[nodiscard]] ReferenceMotion translations_only() const {
    ReferenceMotion r = *this;
    for (Eigen::Index i = 0; i < r.amplitude.size(); ++i) {
      if (static_cast<std::size_t>(i) < angle_coordinates.size() && angle_coordinates[static_cast<std::size_t>(i)]) {
        r.amplitude[i] = 0.0;
      }
    }
    return r;
  }
  std::vector<bool> angle_coordinates;  // RobotInfo::pose_is_angle, for translations_only

  void at(double t, PoseVector& x, PoseVector& xd, PoseVector& xdd) const {
    const int n = static_cast<int>(center.size());
    x.resize(n);
    xd.resize(n);
    xdd.resize(n);
    const double w = 2.0 * std::numbers::pi * frequency_hz;
    for (int i = 0; i < n; ++i) {
      const double phase = 0.7 * i;  // different phases so every coordinate moves differently
      x[i] = center[i] + amplitude[i] * std::sin(w * t + phase) - amplitude[i] * std::sin(phase);
      xd[i] = amplitude[i] * w * std::cos(w * t + phase);
      xdd[i] = -amplitude[i] * w * w * std::sin(w * t + phase);
    }
  }
};

// Γ = IDM(x, ẋ, ẍ_ref + Kp (x_ref − x) + Kd (ẋ_ref − ẋ)) with the robot's minimum-norm distribution.
inline void computed_torque(const Robot& robot, const ReferenceMotion& ref, double t, const PoseVector& x,
                            const PoseVector& xd, const PoseVector& tau_ext, ActuatorVector& force,
                            double bandwidth_hz = 10.0) {
  PoseVector xr, xdr, xddr;
  ref.at(t, xr, xdr, xddr);
  const double w = 2.0 * std::numbers::pi * bandwidth_hz;
  const PoseVector xdd_cmd = xddr + w * w * (xr - x) + 2.0 * w * (xdr - xd);
  hil::robots::inverse_dynamics(robot, x, xd, xdd_cmd, tau_ext, force);
}


inline std::string param_name(const testing::TestParamInfo<std::string>& info) { return info.param; }

}  // namespace hil::plant::test
