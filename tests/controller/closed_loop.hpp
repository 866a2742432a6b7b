#pragma once
// In-process closed loop: the plant simulator (true robot with friction, mismatch, encoders)
// and one control law, no transport. The reference is a smooth motion around the robot's home
// that starts at rest, turned into actuator references with actuator_motion.

#include "hil/controller/law.hpp"
#include "hil/plant/plant.hpp"
#include "hil/robots/robot.hpp"

#include <cmath>
#include <memory>
#include <string>

namespace hil::controller::testing {

struct ReferenceMotion {
  robots::PoseVector home;
  robots::PoseVector amplitude;  // per coordinate
  double omega = 2.0;            // rad/s

  // x_j(t) = home_j + a_j (1 − cos(w_j t)), w_j = ω (1 + j/3): at rest at t = 0, C∞.
  void pose(double t, PoseVector& x, PoseVector& xd, PoseVector& xdd) const {
    const Eigen::Index m = home.size();
    x.resize(m);
    xd.resize(m);
    xdd.resize(m);
    for (Eigen::Index j = 0; j < m; ++j) {
      const double w = omega * (1.0 + static_cast<double>(j) / 3.0);
      x[j] = home[j] + amplitude[j] * (1.0 - std::cos(w * t));
      xd[j] = amplitude[j] * w * std::sin(w * t);
      xdd[j] = amplitude[j] * w * w * std::cos(w * t);
    }
  }
  void reference(const robots::Robot& robot, double t, Reference& r) const {
    pose(t, r.x, r.xd, r.xdd);
    robots::actuator_motion(robot, r.x, r.xd, r.xdd, r.q, r.qd, r.qdd);
  }
};

struct LoopResult {
  double rmse_joint = 0.0;      // eq. 58 style: sqrt(mean Σ_i e_i²) over the given actuators, true q
  double final_error = 0.0;     // max |e_i| over the last 0.1 s
  double max_force_ratio = 0.0; // max |Γ_i| / limit_i
  bool safe_stop = false;
  long saturated_samples = 0;
};

// Runs `law` owning the plant for `duration_s`; errors are measured on the true joint positions
// of actuators [first, first + count).
inline LoopResult run_closed_loop(const plant::PlantSimulator& plant, const ControlLaw& law,
                                  const robots::Robot& nominal, const ReferenceMotion& motion, double duration_s,
                                  int first, int count) {
  plant::PlantState ps = plant.initial_state(motion.home);
  auto state = law.make_state();
  Reference r;
  const double ts = plant.period_s();
  const int steps = static_cast<int>(std::lround(duration_s / ts));
  const int tail = static_cast<int>(std::lround(0.1 / ts));
  double sum = 0.0;
  LoopResult out;
  const auto& limit = nominal.info().force_limit;
  for (int k = 0; k < steps; ++k) {
    const double t = k * ts;
    motion.reference(nominal, t, r);
    const Measurement m{ps.time_s, ps.encoder_position};
    const Command c = law.step(*state, m, r);
    if (c.saturated_actuators > 0) ++out.saturated_samples;
    for (Eigen::Index i = 0; i < c.force.size(); ++i) {
      out.max_force_ratio = std::max(out.max_force_ratio, std::abs(c.force[i]) / limit[i]);
    }
    (void)plant.apply_command(ps, c.force);
    plant.step(ps);
    if (ps.safe_stop()) {
      out.safe_stop = true;
      out.rmse_joint = INFINITY;
      return out;
    }
    // Error of the sample just reached, against the reference at that time.
    Reference next;
    motion.reference(nominal, ps.time_s, next);
    double e2 = 0.0;
    for (int i = first; i < first + count; ++i) {
      const double e = next.q[i] - ps.joint_position[i];
      e2 += e * e;
      if (k >= steps - tail) out.final_error = std::max(out.final_error, std::abs(e));
    }
    sum += e2;
  }
  out.rmse_joint = std::sqrt(sum / steps);
  return out;
}

}  // namespace hil::controller::testing
