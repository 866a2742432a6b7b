#pragma once
// What the tests that drive the real processes share: a run of hil-planner + hil-plant + one or
// more hil-controller processes in lockstep, with the test playing the supervisor (run control,
// status, the plant's truth and the trajectory recorded), and the same run replayed in-process:
// PlantSimulator with the configuration the plant process builds from the same options
// (hil::plant::make_plant_config) and the controllers' own per-sample function (ControlLoop) on
// the recorded trajectory, stepping the plant in the order the plant process does.

#include "controller_node.hpp"
#include "plant_node.hpp"

#include "hil/controller/law.hpp"
#include "hil/dds/participant.hpp"
#include "hil/dds/qos.hpp"
#include "hil/dds/topics.hpp"
#include "hil/plant/plant.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "process_harness.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hil::controller::test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using dds::Vendor;

using hil::test::read_text_file;
using hil::test::vendor_name;
// A bench process with its stderr (spdlog) in a file, shown when a test fails.
using Process = hil::test::BenchProcess;

struct ControllerSpec {
  std::string name;
  std::string law;
  int strength = 10;
  Vendor vendor = Vendor::fastdds;
  std::vector<std::string> extra;  // further command-line options
};

struct RunSpec {
  std::string robot = "arrow";
  std::string program;  // G-code file
  Vendor plant_vendor = Vendor::fastdds;
  Vendor planner_vendor = Vendor::fastdds;
  Vendor test_vendor = Vendor::fastdds;
  std::vector<ControllerSpec> controllers;
  plant::PlantOptions plant;  // robot/timing are filled from this spec
  double duration_s = 0.5;
  // Lockstep waits this long for an answer before holding the command: a safety net only, long
  // enough that a loaded test machine never trips it.
  double step_timeout_s = 5.0;
};

// The test's side of the wire: the supervisor's endpoints.
class Bench {
 public:
  Bench(const RunSpec& spec, int domain) : spec_(spec), domain_(domain) {
    participant_ = dds::Participant::create(spec.test_vendor, {domain, "controller-test"});
    statuses_ = participant_->create_reader(dds::topics::node_status, dds::profiles::node_status());
    truths_ = participant_->create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
    trajectory_ = participant_->create_reader(dds::topics::trajectory, dds::profiles::trajectory());
    control_ = participant_->create_writer(dds::topics::run_control, dds::profiles::run_control());
  }

  void start_planner() {
    planner_ = std::make_unique<Process>(
        "planner", domain_,
        std::vector<std::string>{HIL_PLANNER_BINARY, "--robot", spec_.robot, "--program", spec_.program, "--dds",
                                 vendor_name(spec_.planner_vendor), "--domain", std::to_string(domain_), "--name",
                                 "planner", "--log-level", "info"});
  }
  void start_plant() {
    plant::PlantOptions o = spec_.plant;
    o.robot = spec_.robot;
    o.timing = "lockstep";
    o.step_timeout_s = spec_.step_timeout_s;
    std::vector<std::string> argv{HIL_PLANT_BINARY, "--dds", vendor_name(spec_.plant_vendor), "--domain",
                                  std::to_string(domain_), "--name", "plant", "--log-level", "info"};
    for (auto& a : plant::plant_arguments(o)) argv.push_back(a);
    plant_ = std::make_unique<Process>("plant", domain_, argv);
  }
  Process& start_controller(const ControllerSpec& c, std::vector<std::string> prefix = {}) {
    std::ostringstream timeout;
    timeout.precision(17);
    timeout << spec_.step_timeout_s;
    std::vector<std::string> argv{HIL_CONTROLLER_BINARY, "--robot", spec_.robot, "--law", c.law, "--strength",
                                  std::to_string(c.strength), "--timing", "lockstep", "--step-timeout", timeout.str(),
                                  "--dds", vendor_name(c.vendor), "--domain", std::to_string(domain_), "--name",
                                  c.name, "--log-level", "info"};
    argv.insert(argv.end(), c.extra.begin(), c.extra.end());
    controllers_.push_back(std::make_unique<Process>(c.name, domain_, argv, prefix));
    return *controllers_.back();
  }
  void start_all() {
    start_planner();
    start_plant();
    for (const auto& c : spec_.controllers) start_controller(c);
  }

  // Takes what arrived: statuses, trajectory chunks, truths.
  void poll() {
    wire::NodeStatus s;
    while (statuses_->take(s)) status_[s.node] = s;
    wire::TrajectoryChunk c;
    while (trajectory_->take(c)) chunks_[c.first_sample] = c;
    wire::PlantTruth t;
    while (truths_->take(t)) truths_seen_.push_back(t);
  }

  [[nodiscard]] std::optional<wire::NodeStatus> status(const std::string& node) const {
    auto it = status_.find(node);
    if (it == status_.end()) return std::nullopt;
    return it->second;
  }

  // Until planner, plant and every controller are READY (plant: matched_writers = controllers)
  // and the run control reaches all of them.
  bool wait_ready(std::chrono::seconds timeout = 30s) {
    const auto end = Clock::now() + timeout;
    const std::uint32_t n = static_cast<std::uint32_t>(spec_.controllers.size());
    while (Clock::now() < end) {
      poll();
      bool ok = control_->status().matched_readers >= static_cast<std::int32_t>(n + 2) &&
                truths_->status().matched_writers >= 1;
      const auto plant = status("plant");
      ok = ok && plant && plant->state == wire::NodeState::ready && plant->matched_writers == n;
      const auto planner = status("planner");
      ok = ok && planner &&
           (planner->state == wire::NodeState::ready || planner->state == wire::NodeState::done ||
            planner->state == wire::NodeState::running);
      for (const auto& c : spec_.controllers) {
        const auto s = status(c.name);
        // matched_writers of a controller: the plant's joint-state writer is matched.
        ok = ok && s && s->state == wire::NodeState::ready && s->matched_writers >= 1;
      }
      if (ok) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  }

  void send(wire::RunCommandKind kind, double value = 0.0, const std::string& target = {}) {
    wire::RunControl rc;
    rc.id = ++control_id_;
    rc.command = kind;
    rc.value = value;
    rc.target = target;
    control_->write(rc);
  }

  [[nodiscard]] std::uint64_t steps() const {
    const double period = robots::make_robot(spec_.robot)->info().period_s;
    return static_cast<std::uint64_t>(std::round(spec_.duration_s / period));
  }

  // RUN_START, then collects the truths until every step has been recorded (or timeout).
  // `during` is called after each poll with the truths so far (e.g. to send a swap).
  // Run control is volatile: a reader that has not yet matched this writer when RUN_START goes
  // out (discovery completes on each side separately) never sees it. Until the plant reports
  // something other than READY or a truth arrives, RUN_START is repeated every 500 ms; a plant
  // ignores a second START (one run per process).
  template <class During>
  bool run(During during, std::chrono::seconds timeout = 60s) {
    send(wire::RunCommandKind::start, spec_.duration_s);
    auto last_start = Clock::now();
    const std::uint64_t n = steps();
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll();
      const auto plant = status("plant");
      if (truths_seen_.empty() && plant && plant->state == wire::NodeState::ready &&
          Clock::now() - last_start > 500ms) {
        send(wire::RunCommandKind::start, spec_.duration_s);
        last_start = Clock::now();
        ++start_repeats_;
      }
      during(truths_seen_);
      if (truths_seen_.size() >= n) return true;
      truths_->wait(5ms);
    }
    return false;
  }
  bool run() {
    return run([](const std::vector<wire::PlantTruth>&) {});
  }

  // RUN_SHUTDOWN to everybody; the exit code of each process (nullopt: did not exit).
  std::map<std::string, std::optional<int>> shutdown() {
    send(wire::RunCommandKind::shutdown);
    std::map<std::string, std::optional<int>> codes;
    auto wait = [&](std::unique_ptr<Process>& p) {
      if (!p) return;
      codes[p->name] = p->process->wait(15s);
    };
    for (auto& c : controllers_) wait(c);
    wait(plant_);
    wait(planner_);
    return codes;
  }

  [[nodiscard]] std::string logs() const {
    std::string out;
    for (const auto& [node, st] : status_) {
      out += "status " + node + ": state " + std::to_string(static_cast<int>(st.state)) + " samples " +
             std::to_string(st.samples) + " matched " + std::to_string(st.matched_writers) + " late " +
             std::to_string(st.late_commands) + " message '" + st.message + "'\n";
    }
    auto add = [&](const std::unique_ptr<Process>& p) {
      if (p) out += "---- " + p->name + " ----\n" + p->log();
    };
    add(plant_);
    add(planner_);
    for (const auto& c : controllers_) add(c);
    return out;
  }

  [[nodiscard]] const std::vector<wire::PlantTruth>& truths() const { return truths_seen_; }
  [[nodiscard]] const std::map<std::uint64_t, wire::TrajectoryChunk>& chunks() const { return chunks_; }
  [[nodiscard]] const RunSpec& spec() const { return spec_; }
  [[nodiscard]] int domain() const { return domain_; }
  std::vector<std::unique_ptr<Process>>& controllers() { return controllers_; }

 private:
  RunSpec spec_;
  int domain_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<wire::NodeStatus>> statuses_;
  std::unique_ptr<dds::Reader<wire::PlantTruth>> truths_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_;
  std::unique_ptr<dds::Writer<wire::RunControl>> control_;
  std::map<std::string, wire::NodeStatus> status_;
  std::map<std::uint64_t, wire::TrajectoryChunk> chunks_;
  std::vector<wire::PlantTruth> truths_seen_;
  std::unique_ptr<Process> planner_, plant_;
  std::vector<std::unique_ptr<Process>> controllers_;
  std::uint64_t control_id_ = 0;
  int start_repeats_ = 0;

 public:
  [[nodiscard]] int start_repeats() const { return start_repeats_; }
};

// The recorded plan as references by global sample index (the plan's last one held after it).
struct RecordedPlan {
  std::vector<Reference> samples;
  bool complete = false;

  explicit RecordedPlan(const std::map<std::uint64_t, wire::TrajectoryChunk>& chunks) {
    std::uint64_t next = 0;
    for (const auto& [first, c] : chunks) {
      if (first != next) break;  // a gap: stop at what is contiguous
      for (const auto& s : c.samples) {
        Reference r;
        to_reference(s, r);
        samples.push_back(r);
      }
      next = first + c.samples.size();
      if (c.last) complete = true;
    }
  }
  [[nodiscard]] const Reference& at(std::uint64_t k) const {
    return samples[std::min<std::size_t>(static_cast<std::size_t>(k), samples.size() - 1)];
  }
};

// The plan as the test's reader recorded it, once complete (its chunks may still be arriving
// when the run ends on a loaded machine), or as far as it got within `timeout`.
inline RecordedPlan wait_for_plan(Bench& bench, std::chrono::seconds timeout = 10s) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    bench.poll();
    RecordedPlan plan(bench.chunks());
    if (plan.complete || Clock::now() >= end) return plan;
    std::this_thread::sleep_for(10ms);
  }
}

// Joint-space tracking error of one step: Σ_i (q_d,i − q_i)² over every actuator.
inline double squared_error(const Reference& r, const robots::ActuatorVector& q) { return (r.q - q).squaredNorm(); }

// Root mean square over the run of the joint-space error norm, from the plant's truth.
inline double rmse_from_truth(const std::vector<wire::PlantTruth>& truths, const RecordedPlan& plan) {
  double sum = 0.0;
  for (const auto& t : truths) sum += squared_error(plan.at(t.sequence_number), t.joint_positions);
  return std::sqrt(sum / static_cast<double>(truths.size()));
}

// The in-process replay of a run.
struct ReplayController {
  std::string name;
  std::string law;
};

struct ReplayStep {
  robots::ActuatorVector joint_position;   // truth at k
  robots::ActuatorVector encoder;          // what the controllers saw at k
  robots::ActuatorVector applied;          // what the plant applied over k−1 → k
  std::string applied_owner;
  std::map<std::string, robots::ActuatorVector> answers;  // each controller's answer to k
};

// Replays `steps` steps. owner_of(k) names the controller whose answer to k the plant applies
// (over DDS: the strongest live writer at the time; read back from the truths). A controller
// named in join_at starts (fresh state, nothing tracked) at that step: a cold start.
template <class OwnerOf>
std::vector<ReplayStep> replay(const RunSpec& spec, const std::vector<ReplayController>& controllers,
                               const RecordedPlan& plan, std::uint64_t steps, OwnerOf owner_of,
                               const std::map<std::string, std::uint64_t>& join_at = {}) {
  plant::PlantOptions o = spec.plant;
  o.robot = spec.robot;
  o.timing = "lockstep";
  o.step_timeout_s = spec.step_timeout_s;
  const plant::PlantSimulator sim(plant::make_plant_config(o));
  plant::PlantState state = sim.initial_state();
  const auto nominal = robots::make_robot(spec.robot);
  std::vector<std::unique_ptr<ControlLaw>> laws;
  std::vector<std::unique_ptr<ControlLoop>> loops;
  for (const auto& c : controllers) {
    laws.push_back(make_law(spec.robot, c.law, "", *nominal));
    loops.push_back(std::make_unique<ControlLoop>(*laws.back(), c.name, 10));
  }
  std::vector<ReplayStep> out;
  out.reserve(static_cast<std::size_t>(steps));
  std::string applied_owner;
  wire::JointState js;
  for (std::uint64_t k = 0; k < steps; ++k) {
    // As PlantNode::run_lockstep: the wrench of step k (none here), publish k, apply, step.
    sim.set_wrench(state, robots::Wrench::Zero());
    js.sequence_number = k;
    js.sim_time = static_cast<double>(k) * sim.period_s();
    js.positions = state.encoder_position;
    js.applied_command = state.applied_force;
    js.applied_owner = applied_owner;
    ReplayStep step;
    step.joint_position = state.joint_position;
    step.encoder = state.encoder_position;
    step.applied = state.applied_force;
    step.applied_owner = applied_owner;
    for (auto& loop : loops) {
      const auto join = join_at.find(loop->command().controller_id);
      if (join != join_at.end() && k < join->second) continue;
      EXPECT_TRUE(loop->answer(js, plan.at(k)));
      step.answers[loop->command().controller_id] = loop->command().forces;
    }
    const std::string owner = owner_of(k);
    const auto it = step.answers.find(owner);
    if (it != step.answers.end()) {
      (void)sim.apply_command(state, it->second);
      applied_owner = owner;
    }
    out.push_back(std::move(step));
    sim.step(state);
  }
  return out;
}

inline double rmse_from_replay(const std::vector<ReplayStep>& steps, const RecordedPlan& plan) {
  double sum = 0.0;
  for (std::size_t k = 0; k < steps.size(); ++k) sum += squared_error(plan.at(k), steps[k].joint_position);
  return std::sqrt(sum / static_cast<double>(steps.size()));
}

}  // namespace hil::controller::test
