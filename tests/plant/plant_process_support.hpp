#pragma once
// What the tests that drive the real hil-plant process over DDS share: starting the process in
// its own domain, the test's side of the wire, and a simple controller.
//
// The controller is deliberately not one of the project's laws: a joint-space PD on the encoder
// positions plus the nominal model's gravity hold, Γ = Γ_hold(x_ref) + Kp (q_ref − q) − Kd v̂, with
// q_ref = IKM(x_ref) along a small motion around home and v̂ a filtered backward difference.
// Joint-space PD through Jᵀ K J > 0 stabilises a redundantly actuated machine.

#include "hil/dds/node.hpp"
#include "hil/dds/participant.hpp"
#include "hil/dds/topics.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/plant/plant.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "process_harness.hpp"
#include "plant_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hil::plant::test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using dds::Vendor;

using hil::test::read_text_file;
using hil::test::vendor_name;

// The plant process (tests/support/process_harness.hpp), its stderr in a file shown when a test fails.
struct PlantProcess : hil::test::BenchProcess {
  PlantProcess(Vendor vendor, int domain, const std::vector<std::string>& args, const std::string& tag)
      : BenchProcess("plant_" + tag, domain, plant_argv(vendor, domain, args)) {}

  static std::vector<std::string> plant_argv(Vendor vendor, int domain, const std::vector<std::string>& args) {
    std::vector<std::string> argv{HIL_PLANT_BINARY, "--dds", vendor_name(vendor), "--domain", std::to_string(domain),
                                  "--name", "plant"};
    argv.insert(argv.end(), args.begin(), args.end());
    if (std::find(args.begin(), args.end(), "--log-level") == args.end()) argv.insert(argv.end(), {"--log-level", "info"});
    return argv;
  }
};

// The test's endpoints: it reads what the plant publishes, sends run control and wrenches.
struct TestSide {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Reader<wire::JointState>> joint_states;
  std::unique_ptr<dds::Reader<wire::PlantTruth>> truths;
  std::unique_ptr<dds::Reader<wire::NodeStatus>> statuses;
  std::unique_ptr<dds::Writer<wire::RunControl>> control;
  std::unique_ptr<dds::Writer<wire::ContactWrench>> wrenches;
  dds::LoopTiming timing;
  std::optional<wire::NodeStatus> last_status;
  std::uint64_t control_id = 0;

  TestSide(Vendor vendor, int domain, const dds::LoopTiming& t) : timing(t) {
    participant = dds::Participant::create(vendor, {domain, "plant-test"});
    joint_states = participant->create_reader(dds::topics::joint_state, dds::profiles::joint_state(timing));
    truths = participant->create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
    statuses = participant->create_reader(dds::topics::node_status, dds::profiles::node_status());
    control = participant->create_writer(dds::topics::run_control, dds::profiles::run_control());
    wrenches = participant->create_writer(dds::topics::contact_wrench, dds::profiles::contact_wrench());
  }

  // The strength rides in each command (make_command); the plant applies the strongest live one.
  std::unique_ptr<dds::Writer<wire::TorqueCommand>> command_writer(dds::Participant* on = nullptr) {
    return (on ? on : participant.get())
        ->create_writer(dds::topics::torque_command, dds::profiles::torque_command(timing));
  }

  // Latest plant status; true if one arrived.
  bool poll_status() {
    bool any = false;
    wire::NodeStatus s;
    while (statuses->take(s)) {
      if (s.node == "plant") {
        last_status = s;
        any = true;
      }
    }
    return any;
  }

  // Until the plant is READY, sees `writers` command writers, and every endpoint has matched.
  bool wait_ready(std::uint32_t writers, std::chrono::seconds timeout = 30s) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll_status();
      if (last_status && last_status->state == wire::NodeState::ready && last_status->matched_writers >= writers &&
          joint_states->status().matched_writers > 0 && truths->status().matched_writers > 0 &&
          control->status().matched_readers > 0 && wrenches->status().matched_readers > 0) {
        return true;
      }
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  void send(wire::RunCommandKind kind, double value = 0.0, const std::string& target = "plant") {
    wire::RunControl rc;
    rc.id = ++control_id;
    rc.command = kind;
    rc.target = target;
    rc.value = value;
    control->write(rc);
  }

  // Waits for a plant status satisfying `pred`.
  template <class Pred>
  bool wait_status(Pred pred, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll_status();
      if (last_status && pred(*last_status)) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
};

// Joint-space PD plus nominal gravity hold (see the top of this file).
class TestPd {
 public:
  TestPd(const std::string& robot_name, double reference_scale)
      : robot_(hil::robots::make_robot(robot_name)),
        reference_(ReferenceMotion::around_home(robot_->info(), reference_scale)) {
    const auto& info = robot_->info();
    const int n = info.actuators;
    kp_.resize(n);
    kd_.resize(n);
    for (int i = 0; i < n; ++i) {
      const bool rotary = info.actuator_is_angle[static_cast<std::size_t>(i)];
      if (info.name == "arrow") {
        kp_[i] = rotary ? 5550.0 : 2.0e6;  // Saied et al. Table 2 orders of magnitude
        kd_[i] = rotary ? 25.9 : 6000.0;
      } else {
        // SPIDER4: principal axes as the shipped PID gains (Table II × 22² reflection), wrist PD.
        kp_[i] = i < 4 ? 77440.0 : (i == 4 ? 2880.0 : 900.0);
        kd_[i] = i < 4 ? 9680.0 : (i == 4 ? 96.0 : 30.0);
      }
    }
    period_ = info.period_s;
    const double cutoff_hz = info.name == "arrow" ? 1000.0 : 250.0;
    alpha_ = 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * period_);
  }

  [[nodiscard]] const hil::robots::Robot& robot() const { return *robot_; }

  hil::robots::ActuatorVector command(const hil::robots::ActuatorVector& q, double t) {
    const auto& info = robot_->info();
    hil::robots::PoseVector xr, xdr, xddr;
    reference_.at(t, xr, xdr, xddr);
    hil::robots::ActuatorVector qr;
    robot_->inverse_kinematics(xr, qr);
    hil::robots::InverseJacobian J;
    robot_->inverse_jacobian(xr, J);
    hil::robots::ActuatorVector hold;
    gravity_hold(*robot_, xr, J, hold);
    if (q_previous_.size() != q.size()) {
      q_previous_ = q;
      velocity_ = hil::robots::ActuatorVector::Zero(info.actuators);
    }
    velocity_ += alpha_ * ((q - q_previous_) / period_ - velocity_);
    q_previous_ = q;
    const hil::robots::ActuatorVector qdr = J * xdr;
    return hold + kp_.cwiseProduct(qr - q) + kd_.cwiseProduct(qdr - velocity_);
  }

 private:
  std::unique_ptr<hil::robots::Robot> robot_;
  ReferenceMotion reference_;
  hil::robots::ActuatorVector kp_, kd_;
  hil::robots::ActuatorVector q_previous_, velocity_;
  double period_ = 0.0;
  double alpha_ = 0.0;
};

// The in-process simulator the process must agree with, built by the test from the same options
// (independently of the plant's option parsing).
struct ReferenceConfig {
  std::string robot = "arrow";
  double mass_scale = 1.0;
  double inertia_scale = 1.0;
  double geometry_offset_m = 0.0;
  double encoder_noise_counts = 0.0;
  unsigned long long seed = 1;

  [[nodiscard]] std::vector<std::string> plant_args() const {
    std::ostringstream ms, is, go, en;
    ms.precision(17);
    is.precision(17);
    go.precision(17);
    en.precision(17);
    ms << mass_scale;
    is << inertia_scale;
    go << geometry_offset_m;
    en << encoder_noise_counts;
    return {"--robot",         robot,    "--seed",          std::to_string(seed), "--mass-scale", ms.str(),
            "--inertia-scale", is.str(), "--geometry-offset", go.str(),           "--encoder-noise", en.str()};
  }

  [[nodiscard]] PlantSimulator simulator() const {
    auto nominal = hil::robots::make_robot(robot);
    PlantConfig c = default_plant_config(nominal->info());
    c.robot = robot;
    c.mismatch.mass_scale = mass_scale;
    c.mismatch.inertia_scale = inertia_scale;
    c.mismatch.geometry_offset_m = geometry_offset_m;
    c.mismatch.seed = static_cast<unsigned long>(seed);
    c.encoder.noise_counts.assign(static_cast<std::size_t>(nominal->info().actuators), encoder_noise_counts);
    c.encoder.seed = seed;
    return PlantSimulator(c);
  }
};

// Everything the test saw of one run.
struct RunRecord {
  std::vector<wire::JointState> joint_states;
  std::vector<wire::PlantTruth> truths;
  std::vector<std::optional<hil::robots::ActuatorVector>> sent;  // by k: the owner's answer
};

inline bool drain_truths(TestSide& side, RunRecord& rec) {
  bool any = false;
  wire::PlantTruth t;
  while (side.truths->take(t)) {
    rec.truths.push_back(t);
    any = true;
  }
  return any;
}

inline double max_abs_diff(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  return a.size() == 0 ? 0.0 : (a - b).cwiseAbs().maxCoeff();
}

}  // namespace hil::plant::test

namespace hil::plant::test {

// Hook on each answer: may change the forces (bad commands); returns false to not answer.
using AnswerHook = std::function<bool(std::uint64_t k, hil::robots::ActuatorVector& forces)>;

inline wire::TorqueCommand make_command(std::uint64_t k, const std::string& id, std::uint32_t strength,
                                        const hil::robots::ActuatorVector& forces) {
  wire::TorqueCommand c;
  c.answers_sequence = k;
  c.controller_id = id;
  c.law = "test-pd";
  c.strength = strength;
  c.forces = forces;
  return c;
}

// The test as a lockstep controller: answers every joint state at once, until `steps` truths
// arrived or `stop()` says so. Asserts liveliness while idle, as the controllers do.
inline void answer_lockstep(TestSide& side, dds::Writer<wire::TorqueCommand>& writer, const std::string& id,
                            TestPd& pd, std::uint64_t steps, RunRecord& rec, const AnswerHook& hook = {},
                            const std::function<bool()>& stop = {}, std::chrono::seconds timeout = 60s) {
  rec.sent.resize(steps);
  const auto end = Clock::now() + timeout;
  auto last_assert = Clock::now();
  // Truth k and joint state k come on different readers: the last truth can be taken before the
  // last joint state arrives, which must still be answered.
  while ((rec.truths.size() < steps || rec.joint_states.size() < rec.truths.size()) && Clock::now() < end) {
    if (stop && stop()) return;
    wire::JointState js;
    while (side.joint_states->take(js)) {
      if (js.sequence_number == wire::kNoStep) continue;  // the plant between runs
      rec.joint_states.push_back(js);
      hil::robots::ActuatorVector forces = pd.command(js.positions, js.sim_time);
      if (hook && !hook(js.sequence_number, forces)) continue;
      writer.write(make_command(js.sequence_number, id, 10, forces));
      if (js.sequence_number < rec.sent.size()) rec.sent[js.sequence_number] = forces;
    }
    drain_truths(side, rec);
    if (Clock::now() - last_assert > 20ms) {
      writer.assert_liveliness();
      last_assert = Clock::now();
    }
    side.joint_states->wait(2ms);
  }
}

// Replays the run in-process: the commands the plant received, in order, into a simulator built
// by the test, and compares every published state. Lockstep runs must agree bit for bit.
// `wrench(k)` gives the contact wrench the test scheduled for step k.
inline void expect_replay_matches(const ReferenceConfig& config, const RunRecord& rec, std::uint64_t steps,
                                  const std::function<hil::robots::Wrench(std::uint64_t)>& wrench = {},
                                  double tolerance = 1e-12) {
  ASSERT_EQ(rec.truths.size(), steps);
  ASSERT_EQ(rec.joint_states.size(), steps);
  const PlantSimulator sim = config.simulator();
  PlantState s = sim.initial_state();
  double worst_pose = 0.0, worst_encoder = 0.0, worst_force = 0.0;
  std::uint64_t first_bad = steps;
  for (std::uint64_t k = 0; k < steps; ++k) {
    if (wrench) sim.set_wrench(s, wrench(k));
    const auto& t = rec.truths[k];
    const auto& js = rec.joint_states[k];
    const double dp = std::max(max_abs_diff(t.pose, s.pose), max_abs_diff(t.pose_velocity, s.velocity));
    const double de = max_abs_diff(js.positions, s.encoder_position);
    const double df = max_abs_diff(t.applied_command, s.applied_force);
    worst_pose = std::max(worst_pose, dp);
    worst_encoder = std::max(worst_encoder, de);
    worst_force = std::max(worst_force, df);
    if (first_bad == steps && (dp > tolerance || de > tolerance || df > tolerance * 1e6)) first_bad = k;
    if (k + 1 < steps) {
      if (k < rec.sent.size() && rec.sent[k]) sim.apply_command(s, *rec.sent[k]);
      sim.step(s);
    }
  }
  std::printf("replay: max |pose/velocity diff| %.3g, max |encoder diff| %.3g, max |force diff| %.3g\n", worst_pose,
              worst_encoder, worst_force);
  EXPECT_EQ(first_bad, steps) << "the process departs from the in-process simulator at step " << first_bad;
}

}  // namespace hil::plant::test
