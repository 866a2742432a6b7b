// Hot standby: a law fed the same samples and the applied command takes over without a jump.
#include "hil/controller/arrow_pid.hpp"
#include "hil/controller/spider4_laws.hpp"
#include "linear_test_robot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace hil::controller {
namespace {

using testing::LinearTestRobot;

// A motion with a tracking error that keeps changing (what a plant under control looks like),
// so filters, integrals and adaptive gains all have something to do.
struct Scenario {
  Eigen::MatrixXd J;
  double ts;
  Reference reference(int k) const {
    const double t = k * ts;
    const int m = static_cast<int>(J.cols());
    Reference r;
    r.x = PoseVector::Zero(m);
    r.xd = PoseVector::Zero(m);
    r.xdd = PoseVector::Zero(m);
    for (int j = 0; j < m; ++j) {
      const double w = 2.0 + j;
      r.x[j] = 0.01 * std::sin(w * t);
      r.xd[j] = 0.01 * w * std::cos(w * t);
      r.xdd[j] = -0.01 * w * w * std::sin(w * t);
    }
    r.q = J * r.x;
    r.qd = J * r.xd;
    r.qdd = J * r.xdd;
    return r;
  }
  Measurement measurement(int k) const {
    const double t = k * ts;
    const Reference r = reference(k);
    ActuatorVector q = r.q;
    for (Eigen::Index i = 0; i < q.size(); ++i) q[i] += 2e-4 * std::sin(7.0 * t + static_cast<double>(i)) + 1e-4;
    return Measurement{t, q};
  }
};

// Runs `owner` for 1 s with `standby` tracking it, then hands over; returns the jump at hand-over
// relative to the owner's own sample-to-sample change.
struct Handover {
  double jump = 0.0;          // |standby's first command − owner's last applied|
  double owner_change = 0.0;  // |owner(k) − owner(k−1)| around the hand-over
  double cold_jump = 0.0;     // the same jump for a law that was not tracking
  // The standby law's own sample-to-sample change when it runs the scenario by itself: what
  // "one sample's change of reference and measurement" amounts to for that law.
  double standby_change = 0.0;
  // The designed fade of the SPIDER4 wrist hand-over offset over one sample.
  double offset_fade = 0.0;
  [[nodiscard]] double bound() const { return 2.0 * (owner_change + standby_change) + offset_fade + 1e-9; }
};

Handover handover(const ControlLaw& owner, const ControlLaw& standby, const Scenario& sc) {
  auto so = owner.make_state();
  auto ss = standby.make_state();
  auto cold = standby.make_state();
  auto alone = standby.make_state();
  const int switch_at = static_cast<int>(1.0 / sc.ts);
  ActuatorVector applied, previous, alone_previous;
  Handover h;
  for (int k = 0; k < switch_at; ++k) {
    previous = applied;
    applied = owner.step(*so, sc.measurement(k), sc.reference(k)).force;
    standby.track(*ss, sc.measurement(k), sc.reference(k), applied);
    const ActuatorVector alone_now = standby.step(*alone, sc.measurement(k), sc.reference(k)).force;
    if (k > switch_at - 50) h.standby_change = std::max(h.standby_change, (alone_now - alone_previous).norm());
    alone_previous = alone_now;
  }
  if (const auto* spider = dynamic_cast<const Spider4Law*>(&standby)) {
    const auto& st = static_cast<const Spider4Law::State&>(*ss);
    h.offset_fade = (1.0 - std::exp(-sc.ts / spider->gains().transfer_time_constant_s)) * st.wrist_offset.norm();
  }
  const Command first = standby.step(*ss, sc.measurement(switch_at), sc.reference(switch_at));
  const Command owner_next = owner.step(*so, sc.measurement(switch_at), sc.reference(switch_at));
  const Command cold_first = standby.step(*cold, sc.measurement(switch_at), sc.reference(switch_at));
  h.jump = (first.force - applied).norm();
  h.owner_change = std::max((owner_next.force - applied).norm(), (applied - previous).norm());
  h.cold_jump = (cold_first.force - applied).norm();
  return h;
}

TEST(Bumpless, ArrowPidTakesOverFromPidff) {
  Eigen::MatrixXd J(3, 2);
  J << 1.0, 0.0, 0.0, 1.0, 1.0, 1.0;
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(2, 2) * 20.0;
  const LinearTestRobot robot("arrow", J, M, Eigen::Vector2d(50.0, 120.0), 2e-4, 2500.0);
  ArrowPidGains g;
  g.kp = ActuatorVector::Constant(3, 5.0e5);
  g.ki = ActuatorVector::Constant(3, 2.0e6);
  g.kd = ActuatorVector::Constant(3, 2000.0);
  g.k_awp = ActuatorVector::Constant(3, 1e-4);
  g.velocity_filter_cutoff_hz = 500.0;
  ArrowPidGains gff = g;
  gff.feedforward = true;
  gff.kp *= 1.5;
  const ArrowPidLaw pidff(robot, gff);
  const ArrowPidLaw pid(robot, g);
  const Scenario sc{J, 2e-4};
  for (const auto& [from, to] : {std::pair{&pidff, &pid}, std::pair{&pid, &pidff}}) {
    const Handover h = handover(*from, *to, sc);
    std::printf("%s -> %s: jump %.4g N, bound %.4g N, cold start %.4g N\n", std::string(from->name()).c_str(),
                std::string(to->name()).c_str(), h.jump, h.bound(), h.cold_jump);
    EXPECT_LE(h.jump, h.bound()) << from->name() << " -> " << to->name();
    EXPECT_GT(h.cold_jump, 10.0 * h.jump) << "the scenario must be one where a cold start would jump";
  }
}

TEST(Bumpless, Spider4LawsTakeOverFromEachOther) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 5);
  J.block<4, 3>(0, 0) << 1.0, 0.2, -0.5, -1.0, 0.3, -0.5, 0.9, -0.1, 0.6, -0.8, -0.2, 0.4;
  J(4, 3) = 1.0;
  J(5, 4) = 1.0;
  Eigen::VectorXd h(5);
  h << 0.0, 300.0, 0.0, 5.0, 2.0;
  const LinearTestRobot robot("spider4", J, Eigen::MatrixXd::Identity(5, 5) * 30.0, h, 4e-4, 3100.0);
  Spider4Gains base;
  for (int i = 0; i < 4; ++i) base.positioning[static_cast<size_t>(i)] = true;
  for (ActuatorVector* v : {&base.kp, &base.ki, &base.kd, &base.lambda1, &base.beta, &base.ks_bar, &base.ks_min,
                            &base.lambda2_bar, &base.lambda2_min, &base.wrist_kp, &base.wrist_kd}) {
    v->setZero(6);
  }
  base.wrist_kp.tail(2).setConstant(2000.0);
  base.wrist_kd.tail(2).setConstant(40.0);
  base.velocity_filter_cutoff_hz = 200.0;
  Spider4Gains pid = base;
  pid.feedback = Spider4Feedback::pid;
  pid.kp.head(4).setConstant(8000.0);
  pid.ki.head(4).setConstant(4000.0);
  pid.kd.head(4).setConstant(100.0);
  Spider4Gains ag = base;
  ag.feedback = Spider4Feedback::rise;
  ag.feedforward = ag.adaptive = true;
  ag.lambda1.head(4).setConstant(110.0);
  ag.beta.head(4).setConstant(0.5);
  ag.ks_bar.head(4).setConstant(3500.0);
  ag.lambda2_bar.head(4).setConstant(3500.0);
  ag.ks_min.head(4).setConstant(33.0);
  ag.lambda2_min.head(4).setConstant(1.0);
  const Spider4Law pid_law(robot, pid, "pid");
  const Spider4Law ag_law(robot, ag, "rise_ff_ag");
  const Scenario sc{J, 4e-4};
  {
    // An owner whose command carries 100 N·m along the antagonistic direction (the motor torque
    // combination that moves nothing, outside the range of R_H), as another maker's controller
    // may send. The standby's integral must not take it in: only R_H Δ moves its output, and
    // the rest, added every sample, grew the integral by 100 N·m a sample (625,000 N·m in 2.5 s,
    // measured before the fix). What remains is the law's own: RISE integrates each motor's e2,
    // which leaves the range too, as when it owns (1.6 N·m for PID, 77 N·m for RISE FF AG here).
    for (const Spider4Law* standby : {&pid_law, &ag_law}) {
      auto so = pid_law.make_state();
      auto ss = standby->make_state();
      const auto& st = static_cast<const Spider4Law::State&>(*ss);
      ActuatorVector antagonistic;
      for (int k = 0; k < static_cast<int>(2.5 / sc.ts); ++k) {
        ActuatorVector applied = pid_law.step(*so, sc.measurement(k), sc.reference(k)).force;
        if (k == 0) {
          standby->track(*ss, sc.measurement(k), sc.reference(k), applied);
          const ActuatorVector any = ActuatorVector::Constant(applied.size(), 1.0).cwiseProduct(
              Eigen::VectorXd::LinSpaced(applied.size(), 1.0, 2.0));
          antagonistic = any - st.projector * any;
          antagonistic.tail(2).setZero();  // the wrist motors are not redundant
          antagonistic *= 100.0 / antagonistic.norm();
          continue;
        }
        applied += antagonistic;
        standby->track(*ss, sc.measurement(k), sc.reference(k), applied);
      }
      const ActuatorVector wound = st.integral - st.projector * st.integral;
      std::printf("%s behind an antagonistic owner: integral outside the range of R_H %.3g N·m after 2.5 s\n",
                  std::string(standby->name()).c_str(), wound.norm());
      EXPECT_LT(wound.norm(), 1000.0) << standby->name();
      // And the output is still the applied command less its antagonistic part.
      EXPECT_LT((st.projector * antagonistic).norm(), 1e-9);
    }
  }
  for (const auto& [from, to] : {std::pair{&pid_law, &ag_law}, std::pair{&ag_law, &pid_law}}) {
    const Handover hv = handover(*from, *to, sc);
    std::printf("%s -> %s: jump %.4g N·m, bound %.4g N·m, cold start %.4g N·m\n", std::string(from->name()).c_str(),
                std::string(to->name()).c_str(), hv.jump, hv.bound(), hv.cold_jump);
    EXPECT_LE(hv.jump, hv.bound()) << from->name() << " -> " << to->name();
    EXPECT_GT(hv.cold_jump, 10.0 * hv.jump) << from->name() << " -> " << to->name();
  }
}

}  // namespace
}  // namespace hil::controller
