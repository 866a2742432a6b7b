// hil-supervisor: drives one HIL run (the run protocol of dds/include/hil/dds/node.hpp),
// injects contact wrenches, performs scheduled and requested controller swaps, records every
// signal and writes the run's results.

#include "hil/dds/node.hpp"
#include "hil/supervisor/metrics.hpp"
#include "hil/supervisor/milling.hpp"
#include "hil/supervisor/record.hpp"
#include "hil/supervisor/scenario.hpp"
#include "hil/planner/gcode.hpp"
#include "hil/robots/forward_kinematics.hpp"
#include "hil/robots/robot.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kSwapWindowS = 0.5;  // the transient after a swap is measured over this

struct Options {
  dds::NodeOptions node;
  std::string scenario;
  std::string out = "results/run";
  double discovery_timeout_s = 60.0;
  std::vector<std::string> expect;  // nodes that must be READY before the start
  std::string scheduling;           // JSON: the real-time scheduling the launcher got for the run
};

struct NodeRecord {
  wire::NodeStatus last;
  Clock::time_point seen;
};

// A run of steps in which the owner's answers were missing and a hot standby's stood in (the
// plant's FLAG_FAILOVER), from its first such step to the next step without the flag.
struct FailoverRecord {
  double at_s = 0;                 // sim time of the first step a standby's answer was applied
  double silent_from_s = 0;        // of the first step the owner's answer was missing
  std::string owner, standby;
  std::uint64_t held_before = 0;   // steps held (answer missing) just before it: periods to failover − 1
  std::uint64_t steps = 0;
  std::string ended;               // "the owner answered again", "<standby> became the owner", ...
  std::optional<double> until_s;   // sim time of the step that ended it
  double peak_cartesian_error = 0;  // from the first held step to kSwapWindowS after the end
};

struct SwapRecord {
  double time = 0;
  std::string from, to;
  double peak_cartesian_error = 0;   // over kSwapWindowS after the swap
  double peak_cartesian_error_before = 0;  // over kSwapWindowS before it, under the old owner
  std::optional<double> effective;        // when the plant first applied the new owner's command
  double peak_command_jump = 0;      // largest one-step change of any actuator command
  bool requested = false;            // by hil swap, not the scenario
};

struct EventRecord {
  double time;
  std::string what;
};

// A node seen on the run's domain, as it first showed itself: one of another run, or a controller
// that joined this one.
struct Sighting {
  wire::NodeStatus first;
  double seen_at_sim_time = 0;
};

// Desired samples by global index, kept only as long as the plant may still reach them.
class DesiredBuffer {
 public:
  void add(const wire::TrajectoryChunk& c) {
    if (step_ == 0) step_ = c.step;
    for (std::size_t i = 0; i < c.samples.size(); ++i) {
      const std::uint64_t k = c.first_sample + i;
      if (k < base_ + samples_.size()) continue;  // already have it (redelivery)
      if (samples_.empty()) base_ = k;
      samples_.push_back(c.samples[i]);
    }
    if (c.last) {
      last_seen_ = true;
      total_ = c.first_sample + c.samples.size();
    }
  }
  // The sample for global index k, or the last one after the plan ended.
  const wire::TrajectorySample* at(std::uint64_t k) const {
    if (samples_.empty()) return nullptr;
    if (k < base_) return &samples_.front();
    if (k - base_ < samples_.size()) return &samples_[k - base_];
    if (last_seen_) return &samples_.back();
    return nullptr;
  }
  void drop_before(std::uint64_t k) {
    while (samples_.size() > 1 && base_ < k) {
      samples_.pop_front();
      ++base_;
    }
  }
  double step() const { return step_; }
  bool complete() const { return last_seen_; }
  std::uint64_t total() const { return total_; }

 private:
  std::deque<wire::TrajectorySample> samples_;
  std::uint64_t base_ = 0;
  double step_ = 0;
  bool last_seen_ = false;
  std::uint64_t total_ = 0;
};

class Supervisor {
 public:
  Supervisor(const Options& options, supervisor::Scenario scenario)
      : options_(options),
        scenario_(std::move(scenario)),
        node_(options.node, wire::NodeRole::supervisor),
        metrics_(supervisor::error_definition_for(scenario_.robot)),
        encoder_metrics_(supervisor::error_definition_for(scenario_.robot)),
        nominal_(robots::make_robot(scenario_.robot)) {
    auto& p = node_.participant();
    status_reader_ = p.create_reader(dds::topics::node_status, dds::profiles::node_status());
    truth_reader_ = p.create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
    trajectory_reader_ = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
    // Every controller's commands (shared): the laws for the record, and who has announced itself.
    // Requests no deadline and a lease no writer exceeds: compatible with every controller's
    // offer (requested deadline and lease must not be shorter than offered). The plant is the
    // one that counts deadlines and liveliness; the supervisor only logs.
    dds::LoopTiming timing;
    timing.deadline_slack = std::chrono::seconds(3600);
    timing.liveliness_lease = std::chrono::seconds(3600);
    command_reader_ = p.create_reader(dds::topics::torque_command, dds::profiles::torque_command(timing));
    injected_reader_ = p.create_reader(dds::topics::contact_wrench, dds::profiles::contact_wrench());
    control_writer_ = p.create_writer(dds::topics::run_control, dds::profiles::run_control());
    wrench_writer_ = p.create_writer(dds::topics::contact_wrench, dds::profiles::contact_wrench());
    for (const auto& c : scenario_.controllers) strengths_[c.name] = c.strength;
    if (scenario_.milling.enabled) setup_milling();
    fs::create_directories(options_.out);
    csv_.open(fs::path(options_.out) / "signals.csv");
    if (!csv_) throw std::runtime_error("cannot write " + (fs::path(options_.out) / "signals.csv").string());
  }

  int run() {
    node_.status().state = wire::NodeState::ready;
    node_.publish_status(true);
    if (!wait_for_nodes()) return finish(false);
    publish_scripted_wrenches();
    start_run();
    const bool completed = supervise();
    if (completed) await_plant_done();
    return finish(completed);
  }

 private:
  // The plant's final status carries its whole-run figures (tick lateness, counts frozen at
  // the last step); it comes just after the last truth.
  void await_plant_done() {
    const auto end = Clock::now() + 3s;
    while (Clock::now() < end) {
      poll_status();
      const auto plant = nodes_.find("plant");
      if (plant != nodes_.end() && (plant->second.last.state == wire::NodeState::done ||
                                     plant->second.last.state == wire::NodeState::failed)) {
        return;
      }
      std::this_thread::sleep_for(10ms);
    }
    spdlog::warn("the plant's final status did not come within 3 s; its last one is recorded");
  }

  // ---------------------------------------------------------------- discovery
  bool wait_for_nodes() {
    const auto deadline = Clock::now() + std::chrono::duration<double>(options_.discovery_timeout_s);
    auto last_report = Clock::now();
    for (;;) {
      poll_status();
      // Contact wrenches are volatile: the first milling segments (sent as the plan arrives) reach
      // only the readers this writer has matched when it sends them. Our own reader of injected
      // wrenches is one of them; the plant's is the other.
      const int wrench_readers = wrench_writer_->status().matched_readers;
      if (wrench_readers >= 2) poll_trajectory();
      node_.publish_status();
      std::vector<std::string> missing;
      if (wrench_readers < 2) missing.push_back("the plant's contact-wrench reader");
      for (const auto& name : options_.expect) {
        auto it = nodes_.find(name);
        if (it == nodes_.end()) {
          missing.push_back(name + " (not seen)");
          continue;
        }
        const auto s = it->second.last.state;
        if (s == wire::NodeState::failed) {
          spdlog::error("{} failed before the start: {}", name, it->second.last.message);
          failure_ = name + " failed: " + it->second.last.message;
          return false;
        }
        if (s != wire::NodeState::ready && s != wire::NodeState::running && s != wire::NodeState::standby &&
            s != wire::NodeState::done) {
          missing.push_back(name + " (" + dds::state_name(s) + ")");
        }
      }
      // Joint states are volatile: a controller whose reader has not matched the plant's writer
      // (both sides: discovery completes on each separately) misses the first steps.
      const auto plant = nodes_.find("plant");
      const std::size_t n_controllers = scenario_.controllers.size();
      if (plant != nodes_.end() && plant->second.last.matched_writers < n_controllers) {
        missing.push_back("plant sees " + std::to_string(plant->second.last.matched_writers) + " of " +
                          std::to_string(n_controllers) + " controllers");
      }
      if (plant != nodes_.end() && plant->second.last.matched_readers < n_controllers) {
        missing.push_back("plant's joint states reach " + std::to_string(plant->second.last.matched_readers) + " of " +
                          std::to_string(n_controllers) + " controllers");
      }
      for (const auto& c : scenario_.controllers) {
        const auto it = nodes_.find(c.name);
        if (it != nodes_.end() && it->second.last.matched_writers < 1) missing.push_back(c.name + " sees no plant");
      }
      // Exclusive ownership settles on the strongest writer once its first sample arrives; before
      // that the weaker one owns the plant's reader. Matched is not enough: a fresh-clone CI run
      // (three runs at once beside other tests) applied the weaker controller for the first 9
      // steps. Our reader of commands has the same ownership: the run starts once the strongest
      // controller's idle commands are delivered here, so they are flowing to the plant too.
      poll_commands();
      if (const auto* strongest = supervisor::strongest_controller(scenario_);
          strongest && idle_from_.count(strongest->name) == 0) {
        missing.push_back("no idle command from " + strongest->name + " yet");
      }
      // RUN_START is volatile: every node's run-control reader must have matched our writer
      // (discovery is not symmetric in time), and our own reader is matched too.
      const int control_readers = control_writer_->status().matched_readers;
      if (control_readers < static_cast<int>(options_.expect.size()) + 1) {
        missing.push_back("run control reaches " + std::to_string(control_readers - 1) + " of " +
                          std::to_string(options_.expect.size()) + " nodes");
      }
      if (missing.empty() && desired_.step() > 0) return true;
      if (dds::stop_requested()) {
        failure_ = "interrupted before the start";
        return false;
      }
      if (Clock::now() > deadline) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        if (desired_.step() <= 0) list += (list.empty() ? "" : ", ") + std::string("no trajectory yet");
        failure_ = "discovery timed out after " + std::to_string(static_cast<int>(options_.discovery_timeout_s)) +
                   " s waiting for: " + list;
        spdlog::error("{}", failure_);
        return false;
      }
      if (Clock::now() - last_report > 2s) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        spdlog::info("waiting for: {}", list);
        last_report = Clock::now();
      }
      std::this_thread::sleep_for(20ms);
    }
  }

  // ---------------------------------------------------------------- wrenches
  void setup_milling() {
    const auto program = planner::read_gcode_file(scenario_.program);
    for (const auto& move : program.moves) {
      const auto dir = move.spindle == planner::SpindleState::clockwise          ? supervisor::SpindleDirection::clockwise
                       : move.spindle == planner::SpindleState::counterclockwise ? supervisor::SpindleDirection::counterclockwise
                                                                                : supervisor::SpindleDirection::off;
      spindle_by_line_[move.line] = {move.spindle_rpm, dir};
    }
    supervisor::MillingParameters params;
    try {
      params.coefficients = supervisor::CuttingCoefficients::by_name(scenario_.milling.material);
    } catch (const std::exception& e) {
      throw std::runtime_error(scenario_.file + ": 'disturbances.milling.material': " + e.what());
    }
    params.tool.teeth = scenario_.milling.teeth;
    params.tool.diameter_m = scenario_.milling.tool_diameter_mm * 1e-3;
    params.tool.flute_length_m = scenario_.milling.max_axial_depth_mm * 1e-3;
    for (int i = 0; i < 3; ++i) {
      params.stock.min_m[i] = scenario_.milling.stock_min_mm[static_cast<std::size_t>(i)] * 1e-3;
      params.stock.max_m[i] = scenario_.milling.stock_max_mm[static_cast<std::size_t>(i)] * 1e-3;
    }
    milling_.emplace(params, scenario_.file + ": disturbances.milling");
    milling_schedule_.emplace(*milling_);
  }

  void publish_wrench(double start, double duration, const Eigen::Matrix<double, 6, 1>& w, const std::string& source) {
    wire::ContactWrench msg;
    msg.id = ++wrench_id_;
    msg.apply_time = start;
    msg.duration = duration;
    for (std::size_t i = 0; i < 3; ++i) {
      msg.force[i] = w[static_cast<Eigen::Index>(i)];
      msg.torque[i] = w[static_cast<Eigen::Index>(i + 3)];
    }
    msg.source = source;
    wrench_writer_->write(msg);
    if (resend_wrenches_) sent_wrenches_.push_back(msg);
  }

  void publish_horizon(double until) {
    wire::ContactWrench msg;
    msg.id = ++wrench_id_;
    msg.apply_time = until;
    msg.source = "horizon";
    wrench_writer_->write(msg);
    if (resend_wrenches_) sent_wrenches_.push_back(msg);
  }

  // Contact wrenches are volatile, and discovery is not symmetric in time: our writer can see the
  // plant's reader before that reader knows our writer, and what we send in between never arrives
  // (seen once in CI: supervisor on Fast DDS, plant on Cyclone DDS, the plant waiting at t = 0 for
  // a horizon it never got, until the test's 300 s ran out). Until the plant's first record, say
  // again everything sent so far, as RUN_START is said again; the plant replaces a segment of the
  // same id, so nothing is counted twice.
  void resend_wrenches_until_the_plant_steps() {
    if (!resend_wrenches_) return;
    if (truth_samples_ > 0) {
      resend_wrenches_ = false;
      sent_wrenches_.clear();
      sent_wrenches_.shrink_to_fit();
      return;
    }
    if (sent_wrenches_.empty() || Clock::now() - last_wrench_resend_ < 1s) return;
    last_wrench_resend_ = Clock::now();
    spdlog::info("no plant record yet: sending the {} contact-wrench message(s) so far again", sent_wrenches_.size());
    for (const auto& msg : sent_wrenches_) wrench_writer_->write(msg);
  }

  // Step, ramp, impulse and sine events of the scenario, as piecewise-constant segments.
  void publish_scripted_wrenches() {
    for (const auto& e : scenario_.wrenches) {
      Eigen::Matrix<double, 6, 1> w;
      w << e.force_n[0], e.force_n[1], e.force_n[2], e.torque_nm[0], e.torque_nm[1], e.torque_nm[2];
      switch (e.kind) {
        case supervisor::WrenchKind::step:
          publish_wrench(e.at_s, e.duration_s, w, "step");
          break;
        case supervisor::WrenchKind::impulse:
          publish_wrench(e.at_s, e.duration_s, w, "impulse");
          break;
        case supervisor::WrenchKind::ramp: {
          constexpr int kSegments = 50;
          const double dt = e.duration_s / kSegments;
          for (int i = 0; i < kSegments; ++i) publish_wrench(e.at_s + i * dt, dt, w * ((i + 0.5) / kSegments), "ramp");
          break;
        }
        case supervisor::WrenchKind::sine: {
          const double dt = 1.0 / (e.frequency_hz * 20.0);  // 20 segments per period
          const int n = static_cast<int>(std::ceil(e.duration_s / dt));
          for (int i = 0; i < n; ++i) {
            const double t = (i + 0.5) * dt;
            publish_wrench(e.at_s + i * dt, dt, w * std::sin(2 * std::numbers::pi * e.frequency_hz * t), "sine");
          }
          break;
        }
      }
    }
    if (!milling_) publish_horizon(1e18);  // nothing more will come: the plant need not wait
  }

  // Milling segments for newly received desired samples, then the new horizon.
  void feed_milling(const wire::TrajectoryChunk& chunk) {
    if (!milling_ || milling_finished_) return;
    path_.clear();
    for (std::size_t i = 0; i < chunk.samples.size(); ++i) {
      // Only samples not fed before: a chunk may come again (transient-local redelivery).
      if (chunk.first_sample + i < milling_next_sample_) continue;
      milling_next_sample_ = chunk.first_sample + i + 1;
      const auto& s = chunk.samples[i];
      supervisor::PathSample ps;
      ps.time_s = chunk.start_time + static_cast<double>(i) * chunk.step;
      ps.position_m = tool_position(s);
      ps.velocity_m_s = tool_velocity(s);
      if (auto it = spindle_by_line_.find(static_cast<int>(s.gcode_line)); it != spindle_by_line_.end()) {
        ps.spindle_rpm = it->second.first;
        ps.spindle = it->second.second;
      }
      path_.push_back(ps);
    }
    segments_.clear();
    milling_schedule_->feed(path_, segments_);
    if (chunk.last) {
      milling_schedule_->finish(segments_);
      milling_finished_ = true;
    }
    for (const auto& seg : segments_) {
      publish_wrench(seg.start_time_s, seg.duration_s, seg.wrench, "milling");
      ++milling_segments_;
    }
    publish_horizon(chunk.last ? 1e18 : milling_schedule_->emitted_until());
  }

  // The planner's pose is the robot's operational pose; for milling we need the tool tip in the
  // program frame, which the planner placed at the workspace centre: the tool position relative
  // to the first sample's is what the stock box is written in (program coordinates).
  Eigen::Vector3d tool_position(const wire::TrajectorySample& s) {
    Eigen::Vector3d p(s.pose[0], s.pose[1], s.pose[2]);
    if (!program_origin_) program_origin_ = p - first_program_point_;
    return p - *program_origin_;
  }
  Eigen::Vector3d tool_velocity(const wire::TrajectorySample& s) const {
    return {s.pose_velocity[0], s.pose_velocity[1], s.pose_velocity[2]};
  }

  // ---------------------------------------------------------------- the run
  void start_run() {
    double plan = 0.0;
    if (auto it = nodes_.find("planner"); it != nodes_.end()) plan = it->second.last.sim_time;
    duration_ = scenario_.duration_s.value_or(plan + scenario_.settle_s);
    expected_steps_ = static_cast<std::uint64_t>(std::llround(duration_ / desired_.step()));
    send(wire::RunCommandKind::start, "", duration_);
    start_id_ = command_id_;
    started_ = Clock::now();
    last_start_sent_ = started_;
    spdlog::info("run started: {:.3f} s simulated ({} steps of {:.1f} us), {} controller(s), timing {}", duration_,
                 expected_steps_, desired_.step() * 1e6, scenario_.controllers.size(), scenario_.timing);
    for (const auto& c : scenario_.controllers) {
      if (!owner_candidate_ || strengths_[c.name] > strengths_[*owner_candidate_]) owner_candidate_ = c.name;
    }
  }

  void send(wire::RunCommandKind kind, const std::string& target, double value, const std::string& arg = {},
            std::uint64_t id = 0) {
    wire::RunControl rc;
    rc.id = id != 0 ? id : ++command_id_;
    rc.command = kind;
    rc.target = target;
    rc.value = value;
    rc.argument = arg;
    control_writer_->write(rc);
  }

  // A scheduled swap is carried out by the controllers themselves (each has the schedule on its
  // command line: the hand-over step is then the same on every run); here it is recorded. A
  // requested one is sent, with a strength above the whole schedule's.
  void swap_to(const std::string& name, bool requested, int scheduled_strength = 0) {
    if (requested) {
      int top = 0;
      for (const auto& [n, s] : strengths_) top = std::max(top, s);
      for (const auto& sw : scenario_.swaps) top = std::max(top, sw.strength);
      strengths_[name] = top + 10;
      send(wire::RunCommandKind::swap, name, strengths_[name]);
      // Run control is volatile: a controller that joined late may not have matched our writer
      // yet. Said again until the plant applies the new owner (the controller acts on it once).
      pending_swap_ = PendingSwap{name, command_id_, Clock::now(), Clock::now()};
    } else {
      strengths_[name] = scheduled_strength;
    }
    SwapRecord r;
    r.time = sim_time_;
    r.from = owner_;
    r.to = name;
    r.requested = requested;
    swaps_.push_back(r);
    // A requested swap happens when the request arrives (wall clock); a scheduled one at its step.
    (requested ? observed_events_ : events_)
        .push_back({sim_time_, "swap to " + name + " (strength " + std::to_string(strengths_[name]) + ")"});
    spdlog::info("t={:.3f} s: swap {} -> {}", sim_time_, owner_, name);
  }

  void repeat_pending_swap() {
    if (!pending_swap_) return;
    const auto swap_over = [&] {
      pending_swap_.reset();
      if (retire_after_swap_) send(wire::RunCommandKind::shutdown, *retire_after_swap_, 0);
      retire_after_swap_.reset();
    };
    if (owner_ == pending_swap_->to) {
      swap_over();
      return;
    }
    const auto now = Clock::now();
    if (now - pending_swap_->first_sent > 10s) {
      spdlog::warn("swap to {}: the plant still applies {} 10 s after the request", pending_swap_->to, owner_);
      observed_events_.push_back({sim_time_, "swap to " + pending_swap_->to + " did not take effect within 10 s"});
      swap_over();
    } else if (now - pending_swap_->last_sent > 200ms) {
      send(wire::RunCommandKind::swap, pending_swap_->to, strengths_[pending_swap_->to], {}, pending_swap_->id);
      pending_swap_->last_sent = now;
    }
  }

  bool supervise() {
    auto last_progress = Clock::now();
    auto last_truth = Clock::now();
    for (;;) {
      poll_status();
      poll_trajectory();
      poll_commands();
      poll_requests();
      repeat_pending_swap();
      node_.status().state = wire::NodeState::running;
      node_.status().sim_time = sim_time_;
      node_.status().samples = truth_samples_;
      node_.publish_status();  // throttled to ~10 Hz; tools wait for it
      const bool got = poll_truth();
      if (got) last_truth = Clock::now();
      resend_wrenches_until_the_plant_steps();
      if (truth_samples_ >= expected_steps_) return true;
      const auto plant = nodes_.find("plant");
      if (plant != nodes_.end()) {
        const auto st = plant->second.last.state;
        // Run control is volatile and a reader may match our writer after we saw it match: until
        // the plant leaves READY, say RUN_START again (the same command; a running plant ignores it).
        if (st == wire::NodeState::ready && truth_samples_ == 0 && Clock::now() - last_start_sent_ > 500ms) {
          send(wire::RunCommandKind::start, "", duration_, {}, start_id_);
          last_start_sent_ = Clock::now();
        }
        if (st == wire::NodeState::failed) {
          failure_ = "plant failed: " + plant->second.last.message;
          return false;
        }
        // The plant stops publishing once done or braking to rest; wait for the last samples.
        if ((st == wire::NodeState::done) && Clock::now() - last_truth > 1s) {
          failure_ = "plant finished after " + std::to_string(truth_samples_) + " of " +
                     std::to_string(expected_steps_) + " steps";
          return false;
        }
        if (Clock::now() - plant->second.seen > 3s) {
          failure_ = "plant fell silent (no status for 3 s)";
          return false;
        }
      }
      for (const auto& [name, rec] : nodes_) {
        if (rec.last.state == wire::NodeState::failed && !reported_failures_.count(name)) {
          reported_failures_.insert(name);
          observed_events_.push_back({sim_time_, name + " failed: " + rec.last.message});
          spdlog::warn("{} failed: {}", name, rec.last.message);
        }
      }
      if (dds::stop_requested()) {
        failure_ = "interrupted";
        return false;
      }
      if (Clock::now() - last_progress > 1s) {
        last_progress = Clock::now();
        progress();
      }
      if (!got) truth_reader_->wait(5ms);
    }
  }

  void progress() {
    const double wall = std::chrono::duration<double>(Clock::now() - started_).count();
    std::string standby;
    for (const auto& [name, rec] : nodes_) {
      if (rec.last.role == wire::NodeRole::controller && rec.last.state == wire::NodeState::standby &&
          !retired_.count(name)) {
        standby += (standby.empty() ? "" : " ") + name;
      }
    }
    std::printf("progress t=%.2f/%.2f s sim (%.0f%%), %.1f s wall, owner %s, standby [%s], rmse %.2f um\n", sim_time_,
                duration_, 100.0 * sim_time_ / std::max(duration_, 1e-9), wall, owner_.c_str(), standby.c_str(),
                metrics_.rmse_cartesian() * 1e6);
    std::fflush(stdout);
  }

  // Ours: the same run id; or no run id and a name this run expects, or a controller (someone
  // joining this run by hand: the domain is the run's own; admitted as a hot standby). Another
  // run's nodes carry their own run id, whatever their names.
  bool of_this_run(const wire::NodeStatus& s) const {
    if (!s.run_id.empty()) return s.run_id == options_.node.run_id;
    if (s.node == node_.name() || s.role == wire::NodeRole::controller) return true;
    return std::find(options_.expect.begin(), options_.expect.end(), s.node) != options_.expect.end();
  }

  bool in_scenario(const std::string& name) const {
    return std::any_of(scenario_.controllers.begin(), scenario_.controllers.end(),
                       [&](const supervisor::ControllerSpec& c) { return c.name == name; });
  }

  // A controller that joined the run: logged and recorded once, when first seen.
  void note_joined(const wire::NodeStatus& s) {
    if (s.role != wire::NodeRole::controller || in_scenario(s.node) || joined_.count(s.node)) return;
    joined_[s.node] = {s, sim_time_};
    spdlog::info("controller '{}' joined the run at t = {:.3f} s ({}, {})", s.node, sim_time_, s.vendor, s.message);
    observed_events_.push_back({sim_time_, "controller " + s.node + " joined (" + s.vendor + ", " + s.message + ")"});
  }

  // The controllers of the run: the scenario's and those that joined it.
  bool is_controller(const std::string& name) const { return in_scenario(name) || joined_.count(name) > 0; }

  void answer_request(const wire::RunControl& rc, bool done, const std::string& what) {
    node_.status().message = "request " + std::to_string(rc.id) + (done ? " done: " : " refused: ") + what;
    node_.publish_status(true);
    if (!done) spdlog::warn("{}", node_.status().message);
  }

  // hil swap: to a controller by name or by the law a scenario controller runs; a controller that
  // joined must be tracking (a hot standby) before it may take the plant.
  void request_swap(const wire::RunControl& rc) {
    std::string to = rc.argument;
    for (const auto& c : scenario_.controllers) {
      if (c.law == rc.argument) to = c.name;
    }
    if (!is_controller(to)) {
      answer_request(rc, false, "no controller named or running law '" + rc.argument + "'");
      return;
    }
    const auto it = nodes_.find(to);
    const auto state = it == nodes_.end() ? wire::NodeState::starting : it->second.last.state;
    if (state != wire::NodeState::standby && state != wire::NodeState::running) {
      answer_request(rc, false, to + " is " + dds::state_name(state) + ", not yet tracking the plant as a standby");
      return;
    }
    if (to == owner_) {
      answer_request(rc, true, to + " already owns the plant");
      return;
    }
    swap_to(to, true);
    answer_request(rc, true, "swap to " + to);
  }

  // hil retire: stop a controller cleanly. The owner only when forced, and then the strongest
  // other controller takes over, or, with none, the plant's watchdog brakes it to a safe stop.
  void request_retire(const wire::RunControl& rc) {
    const std::string& name = rc.argument;
    if (!is_controller(name)) {
      answer_request(rc, false, "no controller named '" + name + "'");
      return;
    }
    if (retired_.count(name)) {
      answer_request(rc, true, name + " was retired already");
      return;
    }
    std::optional<std::string> successor;
    for (const auto& [n, strength] : strengths_) {
      if (n == name || retired_.count(n)) continue;
      if (!successor || strength > strengths_.at(*successor)) successor = n;
    }
    for (const auto& [n, j] : joined_) {
      if (n != name && !retired_.count(n) && !successor) successor = n;
    }
    const std::string then = successor ? *successor + " takes over" : "no controller is left: the plant's watchdog brakes it to a safe stop";
    if (name == owner_ && rc.value < 0.5) {
      answer_request(rc, false, name + " owns the plant; retire it with --force (then " + then + ")");
      return;
    }
    retired_.insert(name);
    if (name == owner_ && successor) {
      // Hand the plant over first, as a requested swap (bumpless, and in lockstep no step waits
      // for an owner that is gone), then stop the old owner once the plant applies the new one.
      swap_to(*successor, true);
      retire_after_swap_ = name;
    } else {
      send(wire::RunCommandKind::shutdown, name, 0);
    }
    observed_events_.push_back({sim_time_, "retire " + name + (name == owner_ ? " (the owner, forced: " + then + ")" : "")});
    answer_request(rc, true, "retire " + name + (name == owner_ ? "; " + then : ""));
  }

  void note_foreign(const wire::NodeStatus& s) {
    const std::string key = s.run_id + "/" + s.node;
    if (foreign_.count(key)) return;
    foreign_[key] = {s, sim_time_};
    const std::string who = "node '" + s.node + "' (" + std::string(dds::role_name(s.role)) + ", " + s.vendor + ", " +
                            (s.run_id.empty() ? std::string("no run id") : "run " + s.run_id) + ")";
    spdlog::warn("a participant of another run is on domain {}: {}; it is left out of this run's record",
                 options_.node.domain_id, who);
    observed_events_.push_back({sim_time_, "foreign participant on the domain: " + who});
  }

  void poll_status() {
    wire::NodeStatus s;
    while (status_reader_->take(s)) {
      if (!of_this_run(s)) {
        note_foreign(s);
        continue;
      }
      note_joined(s);
      auto& rec = nodes_[s.node];
      if (rec.last.state != s.state && !rec.last.node.empty()) {
        observed_events_.push_back(
            {sim_time_, s.node + " " + dds::state_name(rec.last.state) + " -> " + dds::state_name(s.state)});
      }
      rec.last = s;
      rec.seen = Clock::now();
    }
  }

  void poll_trajectory() {
    wire::TrajectoryChunk c;
    while (trajectory_reader_->take(c)) {
      if (first_chunk_ && !c.samples.empty()) {
        first_chunk_ = false;
        // The program starts at its origin (0,0,0), where the first sample is.
        first_program_point_ = Eigen::Vector3d::Zero();
      }
      desired_.add(c);
      feed_milling(c);
    }
  }

  void poll_commands() {
    wire::TorqueCommand c;
    while (command_reader_->take(c)) {
      if (c.answers_sequence == wire::kAnswersNothing) {
        idle_from_.insert(c.controller_id);
        continue;
      }
      laws_[c.controller_id] = c.law;
    }
  }

  // hil swap / hil inject from another terminal.
  void poll_requests() {
    wire::RunControl rc;
    while (node_.next_command(rc)) {
      // Tools repeat a request (their writer may match us late); act on each id once.
      if (rc.target == node_.name() && !handled_requests_.insert(rc.id).second) continue;
      if (rc.command == wire::RunCommandKind::swap && rc.target == node_.name()) {
        request_swap(rc);
      } else if (rc.command == wire::RunCommandKind::retire && rc.target == node_.name()) {
        request_retire(rc);
      } else if (rc.command == wire::RunCommandKind::shutdown) {
        failure_ = "shut down by request";
      }
    }
    wire::ContactWrench w;
    while (injected_reader_->take(w)) {
      if (w.source == "inject") {
        injected_.push_back(w);
        observed_events_.push_back({sim_time_, "wrench injected: id " + std::to_string(w.id)});
      }
    }
  }

  bool poll_truth() {
    bool any = false;
    wire::PlantTruth t;
    while (truth_reader_->take(t)) {
      any = true;
      record(t);
    }
    return any;
  }

  void record(const wire::PlantTruth& t) {
    if (truth_samples_ > 0 && t.sequence_number > last_truth_sequence_ + 1) {
      lost_truths_ += t.sequence_number - last_truth_sequence_ - 1;
    }
    last_truth_sequence_ = t.sequence_number;
    ++truth_samples_;
    sim_time_ = t.sim_time;
    // At the step the controllers hand over (the first at or after the scheduled time, as they
    // reckon it), before this truth's owner is looked at.
    while (next_scheduled_swap_ < scenario_.swaps.size() &&
           t.sim_time + 0.5 * desired_.step() >= scenario_.swaps[next_scheduled_swap_].at_s) {
      const auto& sw = scenario_.swaps[next_scheduled_swap_++];
      swap_to(sw.to, false, sw.strength);
    }
    // Events and counters from every truth; errors only where the desired sample is known (a
    // truth can come before the chunk that holds its sample).
    const wire::TrajectorySample* d = desired_.at(t.sequence_number);
    double cart = 0.0;
    if (d != nullptr) {
      const Eigen::VectorXd pose_err = d->pose - t.pose;
      const Eigen::VectorXd joint_err = d->q - t.joint_positions;
      metrics_.add(pose_err, joint_err);
      cart = pose_err.head(3).norm();
      add_encoder_errors(t, *d);
      recent_errors_.emplace_back(t.sim_time, cart);
      while (!recent_errors_.empty() && recent_errors_.front().first < t.sim_time - kSwapWindowS) {
        recent_errors_.pop_front();
      }
    } else {
      ++truths_without_desired_;
    }
    track_failover(t, cart);
    // Only a fresh command applied as the owner's can show a new owner: a held step holds
    // whoever's command came last (a standby's, after a failover step).
    if (t.applied_owner != owner_ && !(t.flags & (wire::kFlagFailover | wire::kFlagCommandHeld))) {
      if (!owner_.empty()) events_.push_back({t.sim_time, "owner " + owner_ + " -> " + t.applied_owner});
      // Asked for: a swap (scheduled, requested, or a forced retirement's hand-over) to it.
      const bool asked = owner_.empty() || std::any_of(swaps_.begin(), swaps_.end(), [&](const SwapRecord& sw) {
                           return !sw.effective && sw.to == t.applied_owner;
                         });
      if (!asked) {
        ++unrequested_owner_changes_;
        if (unrequested_owner_changes_ <= 20) {
          unrequested_changes_.push_back(owner_ + " -> " + t.applied_owner + " at t = " + std::to_string(t.sim_time) + " s");
        }
      }
      owner_ = t.applied_owner;
      // The hand-over is measured from the step the plant first applies the new owner: the
      // window before it is the old owner's, the window after it the transient.
      for (auto& sw : swaps_) {
        if (!sw.effective && sw.to == owner_) {
          sw.effective = t.sim_time;
          for (const auto& [when, e] : recent_errors_) {
            if (when < t.sim_time) sw.peak_cartesian_error_before = std::max(sw.peak_cartesian_error_before, e);
          }
        }
      }
    }
    for (auto& sw : swaps_) {
      if (sw.effective && t.sim_time >= *sw.effective && t.sim_time <= *sw.effective + kSwapWindowS) {
        sw.peak_cartesian_error = std::max(sw.peak_cartesian_error, cart);
        if (previous_command_.size() == t.applied_command.size()) {
          sw.peak_command_jump =
              std::max(sw.peak_command_jump, (t.applied_command - previous_command_).cwiseAbs().maxCoeff());
        }
      }
    }
    if (t.command_latency_us > 0) latency_us_.push_back(t.command_latency_us);
    if (t.flags & wire::kFlagSaturated) ++saturation_count_;
    if ((t.flags & wire::kFlagSafeStop) && !in_safe_stop_) {
      in_safe_stop_ = true;
      ++safe_stops_;
      events_.push_back({t.sim_time, "plant safe stop"});
      spdlog::warn("t={:.3f} s: plant braked to a safe stop", t.sim_time);
    } else if (!(t.flags & wire::kFlagSafeStop)) {
      in_safe_stop_ = false;
    }
    previous_command_ = t.applied_command;
    if (d == nullptr) return;
    desired_.drop_before(t.sequence_number);
    write_csv(t, *d);
  }

  // The plant's FLAG_FAILOVER steps as episodes; the nominal owner (owner_) does not change in one.
  void track_failover(const wire::PlantTruth& t, double cart) {
    const bool failover = (t.flags & wire::kFlagFailover) != 0;
    if (failover) {
      ++failover_steps_;
      if (!in_failover_) {
        in_failover_ = true;
        FailoverRecord f;
        f.at_s = t.sim_time;
        f.owner = owner_;
        f.standby = t.applied_owner;
        f.held_before = held_run_;
        f.silent_from_s = held_run_ > 0 ? held_from_s_ : t.sim_time;
        f.peak_cartesian_error = held_peak_;
        failovers_.push_back(f);
        events_.push_back({t.sim_time, "failover: " + owner_ + " missed " + std::to_string(held_run_ + 1) +
                                           " answer(s) in a row; " + t.applied_owner + "'s answers applied"});
      }
      failovers_.back().steps++;
    } else if (in_failover_ && (!(t.flags & wire::kFlagCommandHeld) || (t.flags & wire::kFlagSafeStop))) {
      // Held steps inside the episode (nobody answered in time) belong to it; it ends at the
      // first fresh command applied as an owner's, or at a safe stop.
      in_failover_ = false;
      FailoverRecord& f = failovers_.back();
      f.until_s = t.sim_time;
      if (t.flags & wire::kFlagSafeStop) {
        f.ended = "safe stop";
      } else if (f.owner.empty()) {
        f.ended = "the first owner answered";  // before step 0's owner was ever applied
      } else if (t.applied_owner == f.owner) {
        f.ended = "the owner answered again";
      } else {
        f.ended = t.applied_owner + " became the owner";
      }
      failover_peak_until_ = t.sim_time + kSwapWindowS;
    }
    if (!failovers_.empty() && (in_failover_ || t.sim_time <= failover_peak_until_)) {
      failovers_.back().peak_cartesian_error = std::max(failovers_.back().peak_cartesian_error, cart);
    }
    // The error from the first missing answer on belongs to the episode that may follow.
    if (t.flags & wire::kFlagCommandHeld) {
      held_peak_ = held_run_ == 0 ? cart : std::max(held_peak_, cart);
      if (held_run_ == 0) held_from_s_ = t.sim_time;
      ++held_run_;
    } else {
      held_run_ = 0;
      held_peak_ = 0;
    }
  }

  void add_encoder_errors(const wire::PlantTruth& t, const wire::TrajectorySample& d) {
    if (t.encoder_positions.size() != d.q.size()) {
      ++encoder_kinematics_failures_;
      return;
    }
    if (!encoder_pose_valid_) encoder_pose_ = d.pose;
    const robots::ForwardKinematicsResult r = robots::forward_kinematics(*nominal_, t.encoder_positions, encoder_pose_);
    encoder_kinematics_iterations_ = std::max(encoder_kinematics_iterations_, r.iterations);
    encoder_pose_valid_ = r.converged;
    if (!r.converged) {
      if (encoder_kinematics_failures_++ == 0) {
        spdlog::warn("t={:.4f} s: the nominal kinematics found no pose for the encoder readings (residual {:.3g}); "
                     "the step is left out of the encoder-based criteria",
                     t.sim_time, r.residual);
      }
      return;
    }
    encoder_metrics_.add(d.pose - encoder_pose_, d.q - t.encoder_positions);
  }

  void write_csv(const wire::PlantTruth& t, const wire::TrajectorySample& d) {
    // At most 1 kHz in the file unless the scenario asks for every step; metrics use every sample.
    const auto every = scenario_.record.every_step
                           ? std::uint64_t{1}
                           : std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-3 / desired_.step())));
    if (t.sequence_number % every != 0) return;
    if (!csv_header_) {
      csv_header_ = true;
      csv_ << "t,owner";
      for (Eigen::Index i = 0; i < d.pose.size(); ++i) csv_ << ",x" << i << "_des,x" << i << "_act";
      for (Eigen::Index i = 0; i < d.q.size(); ++i) csv_ << ",q" << i << "_des,q" << i << "_act";
      for (Eigen::Index i = 0; i < t.encoder_positions.size(); ++i) csv_ << ",q" << i << "_enc";
      for (Eigen::Index i = 0; i < t.applied_command.size(); ++i) csv_ << ",u" << i;
      csv_ << ",fx,fy,fz,mx,my,mz,latency_us,flags";
      for (int i = 0; i < wire::kMaxDiagnostics; ++i) csv_ << ",diag" << i;
      csv_ << "\n";
      csv_.precision(scenario_.record.every_step ? std::numeric_limits<double>::max_digits10 : 10);
    }
    csv_ << t.sim_time << "," << t.applied_owner;
    for (Eigen::Index i = 0; i < d.pose.size(); ++i) csv_ << "," << d.pose[i] << "," << t.pose[i];
    for (Eigen::Index i = 0; i < d.q.size(); ++i) csv_ << "," << d.q[i] << "," << t.joint_positions[i];
    for (Eigen::Index i = 0; i < t.encoder_positions.size(); ++i) csv_ << "," << t.encoder_positions[i];
    for (Eigen::Index i = 0; i < t.applied_command.size(); ++i) csv_ << "," << t.applied_command[i];
    for (int i = 0; i < 6; ++i) csv_ << "," << t.contact_wrench[i];
    csv_ << "," << t.command_latency_us << "," << t.flags;
    // The internals of the law whose command this step applied (the plant says which).
    for (int i = 0; i < wire::kMaxDiagnostics; ++i) {
      csv_ << ",";
      if (i < t.applied_diagnostics.size()) csv_ << t.applied_diagnostics[i];
    }
    csv_ << "\n";
  }

  // ---------------------------------------------------------------- results
  [[nodiscard]] json criteria(const supervisor::TrackingMetrics& m) const {
    json c;
    c["rmse_cartesian_m"] = m.rmse_cartesian();
    c["mse_cartesian_m"] = m.mse_cartesian();
    c["rmse_joint"] = m.rmse_joint();
    c["mse_joint"] = m.mse_joint();
    if (scenario_.robot == "arrow") {
      c["rmse_rotational_deg"] = m.rmse_rotational() * 180.0 / std::numbers::pi;
      c["rmse_turntable_joint_rad"] = m.rmse_secondary_joint();
    }
    c["max_cartesian_error_m"] = m.max_cartesian();
    return c;
  }

  int finish(bool completed) {
    send(wire::RunCommandKind::shutdown, "", 0);
    node_.status().state = completed ? wire::NodeState::done : wire::NodeState::failed;
    node_.status().message = failure_;
    node_.publish_status(true);
    csv_.close();

    json summary;
    summary["scenario"] = scenario_.file;
    summary["run_id"] = options_.node.run_id;
    summary["domain"] = options_.node.domain_id;
    summary["robot"] = scenario_.robot;
    summary["program"] = scenario_.program;
    summary["feed_mm_min"] = scenario_.feed_mm_min ? json(*scenario_.feed_mm_min) : json(nullptr);
    summary["timing"] = scenario_.timing;
    summary["seed"] = scenario_.seed;
    json controllers = json::array();
    for (const auto& c : scenario_.controllers) {
      controllers.push_back({{"name", c.name}, {"law", c.law}, {"strength", c.strength}, {"dds", c.dds}});
    }
    summary["controllers"] = controllers;
    summary["vendors"] = {{"plant", scenario_.plant_dds},
                          {"planner", scenario_.planner_dds},
                          {"supervisor", scenario_.supervisor_dds}};
    summary["samples"] = truth_samples_;
    summary["expected_samples"] = expected_steps_;
    summary["samples_without_desired"] = truths_without_desired_;
    summary["duration_s"] = sim_time_;
    summary["wall_time_s"] = std::chrono::duration<double>(Clock::now() - started_).count();
    summary.update(criteria(metrics_));
    json from_encoders = criteria(encoder_metrics_);
    from_encoders["samples"] = encoder_metrics_.samples();
    from_encoders["kinematics_failures"] = encoder_kinematics_failures_;
    from_encoders["kinematics_max_iterations"] = encoder_kinematics_iterations_;
    summary["measured_from_encoders"] = from_encoders;
    std::uint64_t deadline_misses = 0, rejected = 0, late = 0;
    json nodes = json::object();
    for (const auto& [name, rec] : nodes_) {
      deadline_misses += rec.last.offered_deadline_missed + rec.last.requested_deadline_missed;
      if (rec.last.role == wire::NodeRole::plant) {
        rejected += rec.last.rejected_commands;
        late += rec.last.late_commands;
      }
      nodes[name] = {{"state", dds::state_name(rec.last.state)},
                     {"vendor", rec.last.vendor},
                     {"offered_deadline_missed", rec.last.offered_deadline_missed},
                     {"requested_deadline_missed", rec.last.requested_deadline_missed},
                     {"rejected_commands", rec.last.rejected_commands},
                     {"late_commands", rec.last.late_commands},
                     {"saturated_commands", rec.last.saturated_commands},
                     {"message", rec.last.message}};
    }
    summary["nodes"] = nodes;
    summary["deadline_misses"] = deadline_misses;
    summary["rejected_commands"] = rejected;
    summary["late_commands"] = late;
    summary["safe_stops"] = safe_stops_;
    json swaps = json::array();
    for (const auto& s : swaps_) {
      swaps.push_back({{"time_s", s.time},
                       {"effective_time_s", s.effective ? json(*s.effective) : json(nullptr)},
                       {"from", s.from},
                       {"to", s.to},
                       {"requested", s.requested},
                       {"peak_cartesian_error_m", s.peak_cartesian_error},
                       {"peak_cartesian_error_before_m", s.peak_cartesian_error_before},
                       {"peak_command_jump", s.peak_command_jump}});
    }
    summary["swaps"] = swaps;
    const auto lat = supervisor::percentiles(latency_us_);
    summary["latency_us"] = {{"p50", lat.p50}, {"p99", lat.p99}, {"p999", lat.p999}, {"max", lat.max},
                             {"samples", lat.count}};
    summary["saturation_count"] = saturation_count_;
    summary["milling_segments"] = milling_segments_;
    summary["injected_wrenches"] = injected_.size();
    const auto event_list = [](const std::vector<EventRecord>& list) {
      json out = json::array();
      for (const auto& e : list) out.push_back({{"time_s", e.time}, {"event", e.what}});
      return out;
    };
    summary["events"] = event_list(events_);
    summary["observed_events"] = event_list(observed_events_);
    json foreign = json::array();
    for (const auto& [key, f] : foreign_) {
      foreign.push_back({{"node", f.first.node},
                         {"role", dds::role_name(f.first.role)},
                         {"vendor", f.first.vendor},
                         {"run_id", f.first.run_id},
                         {"state", dds::state_name(f.first.state)},
                         {"seen_at_sim_time_s", f.seen_at_sim_time}});
    }
    summary["foreign_participants"] = foreign;
    json joined = json::array();
    for (const auto& [name, j] : joined_) {
      const auto it = nodes_.find(name);
      joined.push_back({{"name", name},
                        {"vendor", j.first.vendor},
                        {"joined_at_sim_time_s", j.seen_at_sim_time},
                        {"law", laws_.count(name) ? json(laws_.at(name)) : json(nullptr)},
                        {"announced", j.first.message},
                        {"retired", retired_.count(name) > 0},
                        {"state", it == nodes_.end() ? "?" : dds::state_name(it->second.last.state)}});
    }
    summary["joined_controllers"] = joined;
    summary["scheduling"] = options_.scheduling.empty() ? json(nullptr) : json::parse(options_.scheduling, nullptr, false);
    summary["wall_clock_keys"] = json::array();
    for (const auto k : supervisor::kWallClockSummaryKeys) summary["wall_clock_keys"].push_back(std::string(k));
    summary["wall_clock_csv_columns"] = json::array();
    for (const auto c : supervisor::kWallClockCsvColumns) summary["wall_clock_csv_columns"].push_back(std::string(c));
    const bool finite = std::isfinite(metrics_.rmse_cartesian()) && std::isfinite(metrics_.rmse_joint());
    // A run that completed can still have been degraded (thresholds: the scenario's `verdict`).
    std::vector<std::string> reasons;
    if (!completed || !failure_.empty()) reasons.push_back(failure_.empty() ? "the run did not complete" : failure_);
    if (!finite) reasons.push_back("the tracking error is not finite");
    if (metrics_.samples() == 0) reasons.push_back("no sample had a desired value to compare with");
    if (safe_stops_ > 0) reasons.push_back(std::to_string(safe_stops_) + " safe stop(s) of the plant");
    const auto& v = scenario_.verdict;
    const double late_share = expected_steps_ > 0 ? static_cast<double>(late) / static_cast<double>(expected_steps_) : 0.0;
    if (late_share > v.max_late_share) {
      char text[160];
      std::snprintf(text, sizeof text, "%llu late step(s), %.2f %% of %llu, over verdict.max_late_share %.2f %%",
                    static_cast<unsigned long long>(late), 100.0 * late_share,
                    static_cast<unsigned long long>(expected_steps_), 100.0 * v.max_late_share);
      reasons.push_back(text);
    }
    if (unrequested_owner_changes_ > 0 && !v.allow_unrequested_owner_changes) {
      std::string list;
      for (const auto& c : unrequested_changes_) list += (list.empty() ? "" : "; ") + c;
      reasons.push_back(std::to_string(unrequested_owner_changes_) +
                        " ownership change(s) no swap or retirement asked for (" + list +
                        (unrequested_owner_changes_ > unrequested_changes_.size() ? "; ..." : "") + ")");
    }
    if (lost_truths_ > v.max_lost_samples) {
      reasons.push_back(std::to_string(lost_truths_) + " plant record(s) never reached the supervisor, over verdict.max_lost_samples " +
                        std::to_string(v.max_lost_samples));
    }
    const bool ok = reasons.empty();
    summary["unrequested_owner_changes"] = unrequested_owner_changes_;
    // Every episode in which the standby became the owner (a dead, stopped or retired owner);
    // of the others (a late owner that answered again), the first few.
    json first_list = json::array(), takeover_list = json::array();
    std::uint64_t worst_periods = 0;
    for (const auto& f : failovers_) {
      worst_periods = std::max(worst_periods, f.held_before + 1);
      const json e = {{"time_s", f.at_s},
                      {"until_s", f.until_s ? json(*f.until_s) : json(nullptr)},
                      {"owner_silent_from_s", f.silent_from_s},
                      {"owner", f.owner},
                      {"standby", f.standby},
                      {"periods_to_standby", f.held_before + 1},
                      {"steps", f.steps},
                      {"ended", f.ended.empty() ? json("the run ended") : json(f.ended)},
                      {"peak_cartesian_error_m", f.peak_cartesian_error}};
      const bool takeover = !f.ended.empty() && f.ended != "the owner answered again" && f.ended != "safe stop" &&
                            f.ended != "the first owner answered";
      if (takeover && takeover_list.size() < 100) takeover_list.push_back(e);
      if (first_list.size() < 20) first_list.push_back(e);
    }
    summary["failover"] = {{"steps", failover_steps_},
                           {"episodes", failovers_.size()},
                           {"worst_periods_to_standby", worst_periods},
                           {"takeovers", takeover_list},
                           {"first", first_list}};
    summary["lost_samples"] = lost_truths_;
    summary["late_share"] = late_share;
    summary["verdict"] = {{"max_late_share", v.max_late_share},
                          {"allow_unrequested_owner_changes", v.allow_unrequested_owner_changes},
                          {"max_lost_samples", v.max_lost_samples},
                          {"reasons", reasons}};
    summary["ok"] = ok;
    summary["failure"] = failure_;
    std::ofstream(fs::path(options_.out) / "summary.json") << summary.dump(2) << "\n";

    std::string why;
    for (const auto& r : reasons) why += (why.empty() ? "" : "; ") + r;
    std::printf("\n%s: %s\n", scenario_.name.c_str(), ok ? "ok" : ("FAILED: " + why).c_str());
    std::printf("  robot %s, law %s, %s, %llu samples, %.3f s simulated\n", scenario_.robot.c_str(),
                scenario_.controllers.front().law.c_str(), scenario_.timing.c_str(),
                static_cast<unsigned long long>(truth_samples_), sim_time_);
    std::printf("  RMSE Cartesian %.3f um (eq. 55/57), joint %.6g (eq. 57/58), max Cartesian %.3f um\n",
                metrics_.rmse_cartesian() * 1e6, metrics_.rmse_joint(), metrics_.max_cartesian() * 1e6);
    std::printf("  deadline misses %llu, rejected %llu, late %llu, safe stops %d, saturations %llu\n",
                static_cast<unsigned long long>(deadline_misses), static_cast<unsigned long long>(rejected),
                static_cast<unsigned long long>(late), safe_stops_, static_cast<unsigned long long>(saturation_count_));
    std::printf("  command round trip p50 %.1f us, p99 %.1f us, max %.1f us\n", lat.p50, lat.p99, lat.max);
    if (!failovers_.empty()) {
      const auto& f = failovers_.front();
      std::printf("  failover: %zu episode(s), %llu step(s); first at t = %.4f s, %s -> %s after %llu missing answer(s), "
                  "peak error %.3f um\n",
                  failovers_.size(), static_cast<unsigned long long>(failover_steps_), f.at_s, f.owner.c_str(),
                  f.standby.c_str(), static_cast<unsigned long long>(f.held_before + 1), f.peak_cartesian_error * 1e6);
    }
    if (!foreign_.empty()) {
      std::string names;
      for (const auto& [key, f] : foreign_) names += (names.empty() ? "" : ", ") + key;
      std::printf("  participants of other runs were on domain %d (run/node): %s\n", options_.node.domain_id,
                  names.c_str());
    }
    std::printf("  results in %s\n", options_.out.c_str());
    std::fflush(stdout);
    return ok ? 0 : 1;
  }

  Options options_;
  supervisor::Scenario scenario_;
  dds::Node node_;
  std::unique_ptr<dds::Reader<wire::NodeStatus>> status_reader_;
  std::unique_ptr<dds::Reader<wire::PlantTruth>> truth_reader_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_reader_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> command_reader_;
  std::unique_ptr<dds::Reader<wire::ContactWrench>> injected_reader_;
  std::unique_ptr<dds::Writer<wire::RunControl>> control_writer_;
  std::unique_ptr<dds::Writer<wire::ContactWrench>> wrench_writer_;
  std::map<std::string, NodeRecord> nodes_;
  std::map<std::string, int> strengths_;
  std::map<std::string, std::string> laws_;
  std::set<std::string> reported_failures_;
  std::set<std::string> idle_from_;  // controllers whose idle commands our reader delivered
  std::set<std::uint64_t> handled_requests_;
  std::optional<std::string> owner_candidate_;
  DesiredBuffer desired_;
  supervisor::TrackingMetrics metrics_;
  // The papers' way (ARROW eq. 55-58, SPIDER4 eq. 57-60 from the encoders): desired against
  // the encoder readings, and against the pose the nominal kinematics (the controllers' model)
  // make of them; the true-state metrics above are what only a simulation can know.
  supervisor::TrackingMetrics encoder_metrics_;
  std::unique_ptr<robots::Robot> nominal_;
  robots::PoseVector encoder_pose_;  // last estimate: the next step's start
  bool encoder_pose_valid_ = false;
  std::uint64_t encoder_kinematics_failures_ = 0;
  int encoder_kinematics_iterations_ = 0;  // the most any step needed
  std::optional<supervisor::MillingModel> milling_;
  std::optional<supervisor::MillingSchedule> milling_schedule_;
  std::vector<supervisor::PathSample> path_;
  std::vector<supervisor::WrenchSegment> segments_;
  std::size_t milling_segments_ = 0;
  std::uint64_t milling_next_sample_ = 0;
  bool milling_finished_ = false;
  std::map<int, std::pair<double, supervisor::SpindleDirection>> spindle_by_line_;
  std::optional<Eigen::Vector3d> program_origin_;
  Eigen::Vector3d first_program_point_ = Eigen::Vector3d::Zero();
  bool first_chunk_ = true;
  std::vector<wire::ContactWrench> injected_;
  std::vector<SwapRecord> swaps_;
  std::size_t next_scheduled_swap_ = 0;
  std::uint64_t truths_without_desired_ = 0;  // not in the metrics: reported
  std::uint64_t last_truth_sequence_ = 0;
  std::uint64_t lost_truths_ = 0;             // gaps in the plant's record as it arrived
  std::uint64_t unrequested_owner_changes_ = 0;
  std::vector<FailoverRecord> failovers_;
  std::uint64_t failover_steps_ = 0;
  bool in_failover_ = false;
  std::uint64_t held_run_ = 0;  // consecutive held steps up to the current truth
  double held_peak_ = 0;
  double held_from_s_ = 0;
  double failover_peak_until_ = -1;
  std::vector<std::string> unrequested_changes_;  // the first few, for the summary
  std::vector<EventRecord> events_;           // from the plant's record: the same on every lockstep run
  std::vector<EventRecord> observed_events_;  // as the wall clock brought them: node states, requests
  std::map<std::string, Sighting> foreign_;
  std::map<std::string, Sighting> joined_;  // controllers that joined the run, by name
  std::set<std::string> retired_;
  struct PendingSwap {
    std::string to;
    std::uint64_t id;
    Clock::time_point first_sent, last_sent;
  };
  std::optional<PendingSwap> pending_swap_;
  std::optional<std::string> retire_after_swap_;  // a forced retirement waiting for its hand-over
  std::vector<double> latency_us_;
  std::deque<std::pair<double, double>> recent_errors_;  // (time, Cartesian error) of the last swap window
  wire::ActuatorValues previous_command_;
  std::ofstream csv_;
  bool csv_header_ = false;
  std::string owner_;
  std::string failure_;
  double sim_time_ = 0.0;
  double duration_ = 0.0;
  std::uint64_t expected_steps_ = 0;
  std::uint64_t truth_samples_ = 0;
  std::uint64_t saturation_count_ = 0;
  int safe_stops_ = 0;
  bool in_safe_stop_ = false;
  std::uint64_t wrench_id_ = 0;
  bool resend_wrenches_ = true;                  // until the plant's first record
  std::vector<wire::ContactWrench> sent_wrenches_;
  Clock::time_point last_wrench_resend_ = Clock::now();
  std::uint64_t command_id_ = 0;
  Clock::time_point started_ = Clock::now();
  Clock::time_point last_start_sent_ = Clock::now();
  std::uint64_t start_id_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-supervisor: drives a HIL run, injects disturbances, records and reports"};
  Options options;
  dds::add_node_options(app, options.node, "supervisor");
  app.add_option("--scenario", options.scenario, "scenario YAML")->required();
  app.add_option("--out", options.out, "results folder")->capture_default_str();
  app.add_option("--discovery-timeout", options.discovery_timeout_s, "seconds to wait for every node")
      ->capture_default_str();
  app.add_option("--expect", options.expect, "nodes that must be ready (default: plant, planner, controllers)");
  app.add_option("--scheduling", options.scheduling,
                 "JSON: the real-time scheduling the launcher got for the plant and controllers (kept in summary.json)");
  CLI11_PARSE(app, argc, argv);
  dds::setup_logging(options.node);
  dds::install_stop_handlers();
  try {
    auto scenario = supervisor::load_scenario(options.scenario);
    if (options.expect.empty()) {
      options.expect = {"plant", "planner"};
      for (const auto& c : scenario.controllers) options.expect.push_back(c.name);
    }
    // The supervisor object is never destroyed: every result is on disk once run() returns, and
    // tearing a DDS participant down was seen to hang now and then (twice in many runs), which
    // kept the launcher waiting. The process leaves without running destructors.
    auto* sup = new Supervisor(options, std::move(scenario));
    const int code = sup->run();
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(code);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
