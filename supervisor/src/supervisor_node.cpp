// The supervisor node: drives one HIL run (dds/include/hil/dds/run_protocol.hpp), injects contact
// wrenches, performs scheduled and requested controller swaps, records every signal and writes the
// run's results.

#include "supervisor_node.hpp"

#include "hil/dds/plan_intake.hpp"
#include "hil/dds/node.hpp"
#include "hil/dds/run_protocol.hpp"
#include "hil/supervisor/disturbance_feed.hpp"
#include "hil/supervisor/run_recorder.hpp"
#include "hil/supervisor/scenario.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

using Options = supervisor::SupervisorOptions;

struct NodeRecord {
  wire::NodeStatus last;
  Clock::time_point seen;
};

// A node seen on the run's domain, as it first showed itself: one of another run, or a controller
// that joined this one.
struct Sighting {
  wire::NodeStatus first;
  double seen_at_sim_time = 0;
};

class Supervisor final : public dds::RunComponent {
 public:
  Supervisor(const Options& options, supervisor::Scenario scenario)
      : options_(options),
        scenario_(std::move(scenario)),
        node_(options.node, wire::NodeRole::supervisor),
        recorder_(scenario_, options.out),
        feed_(scenario_, [this](const wire::ContactWrench& w) { publish_wrench(w); }) {
    auto& p = node_.participant();
    status_reader_ = p.create_reader(dds::topics::node_status, dds::profiles::node_status());
    truth_reader_ = p.create_reader(dds::topics::plant_truth, dds::profiles::plant_truth());
    trajectory_reader_ = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
    // Every controller's commands (shared): the laws for the record, and who has announced itself.
    // The plant is the one that counts deadlines and liveliness; the supervisor only records.
    command_reader_ = p.create_reader(dds::topics::torque_command, dds::profiles::torque_command_recorder());
    injected_reader_ = p.create_reader(dds::topics::contact_wrench, dds::profiles::contact_wrench());
    control_writer_ = p.create_writer(dds::topics::run_control, dds::profiles::run_control());
    wrench_writer_ = p.create_writer(dds::topics::contact_wrench, dds::profiles::contact_wrench());
  }

  int run() {
    node_.status().state = wire::NodeState::ready;
    node_.publish_status(true);
    if (!wait_for_nodes()) return finish(false);
    feed_.emit_scripted();
    start_run();
    const bool completed = supervise();
    if (completed) await_plant_done();
    return finish(completed);
  }

 private:
  // The plant's final status carries its whole-run figures (tick lateness, counts frozen at
  // the last step); it comes just after the last truth.
  // The controllers' answers to the last steps are still coming: the record takes them too,
  // until none has come for kAnswersQuiet (a loaded standby was seen 22 steps behind the plant's
  // last record; in lockstep the owner is never behind).
  void await_plant_done() {
    constexpr auto kAnswersQuiet = 250ms;
    const auto end = Clock::now() + 3s;
    auto last_answer = Clock::now();
    bool plant_done = false;
    while (Clock::now() < end) {
      poll_status();
      if (poll_commands() > 0) last_answer = Clock::now();
      const auto plant = nodes_.find("plant");
      plant_done = plant_done || (plant != nodes_.end() && (plant->second.last.state == wire::NodeState::done ||
                                                            plant->second.last.state == wire::NodeState::failed));
      if (plant_done && Clock::now() - last_answer >= kAnswersQuiet) return;
      std::this_thread::sleep_for(10ms);
    }
    if (!plant_done) spdlog::warn("the plant's final status did not come within 3 s; its last one is recorded");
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
      if (missing.empty() && recorder_.step() > 0) return true;
      if (dds::stop_requested()) {
        failure_ = "interrupted before the start";
        interrupted_ = true;
        return false;
      }
      if (Clock::now() > deadline) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        if (recorder_.step() <= 0) list += (list.empty() ? "" : ", ") + std::string("no trajectory yet");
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
  void publish_wrench(const wire::ContactWrench& msg) {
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
    if (recorder_.samples() > 0) {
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

  // ---------------------------------------------------------------- the run
  void start_run() {
    double plan = 0.0;
    if (auto it = nodes_.find("planner"); it != nodes_.end()) plan = it->second.last.sim_time;
    recorder_.start(scenario_.duration_s.value_or(plan + scenario_.settle_s));
    send(wire::RunCommandKind::start, "", recorder_.duration());
    start_id_ = command_id_;
    started_ = Clock::now();
    last_start_sent_ = started_;
    spdlog::info("run started: {:.3f} s simulated ({} steps of {:.1f} us), {} controller(s), timing {}",
                 recorder_.duration(), recorder_.expected_samples(), recorder_.step() * 1e6,
                 scenario_.controllers.size(), scenario_.timing);
  }

  void send(wire::RunCommandKind kind, const std::string& target, double value, const std::string& arg = {},
            std::uint64_t id = 0, double at_time_s = 0.0) {
    wire::RunControl rc;
    rc.id = id != 0 ? id : ++command_id_;
    rc.command = kind;
    rc.target = target;
    rc.value = value;
    rc.argument = arg;
    rc.at_time_s = at_time_s;
    control_writer_->write(rc);
    recorder_.record_run_control(rc, true);
  }

  // A scheduled swap is carried out by the controllers themselves (each has the schedule on its
  // command line: the hand-over step is then the same on every run); the recorder notes it at
  // its step. A requested one is sent, with a strength above the whole schedule's.
  // `at_s` > 0: a timed swap, said to every controller (run_protocol.hpp): at the first step at
  // or after that time `name` raises its strength and the others withhold their answer.
  void send_swap(const std::string& name, int strength, double at_s, std::uint64_t id = 0) {
    if (at_s > 0.0) {
      send(wire::RunCommandKind::swap, "", strength, name, id, at_s);
    } else {
      send(wire::RunCommandKind::swap, name, strength, {}, id);
    }
  }

  void request_swap_to(const std::string& name, double at_s = 0.0) {
    int top = 0;
    for (const auto& [n, s] : recorder_.strengths()) top = std::max(top, s);
    for (const auto& sw : scenario_.swaps) top = std::max(top, sw.strength);
    recorder_.swap_to(name, true, top + 10, at_s);
    send_swap(name, top + 10, at_s);
    // Run control is volatile: a controller that joined late may not have matched our writer
    // yet. Said again until the plant applies the new owner (the controller acts on it once).
    pending_swap_ = PendingSwap{name, command_id_, at_s, Clock::now(), Clock::now()};
  }

  void repeat_pending_swap() {
    if (!pending_swap_) return;
    const auto swap_over = [&] {
      pending_swap_.reset();
      if (retire_after_swap_) send(wire::RunCommandKind::shutdown, *retire_after_swap_, 0);
      retire_after_swap_.reset();
    };
    if (recorder_.swap_effective(pending_swap_->to)) {
      swap_over();
      return;
    }
    const auto now = Clock::now();
    // The 10 s to take effect count from the step it is for.
    if (recorder_.sim_time() < pending_swap_->at_s) pending_swap_->first_sent = now;
    if (now - pending_swap_->first_sent > 10s) {
      spdlog::warn("swap to {}: the plant still applies {} 10 s after the request", pending_swap_->to,
                   recorder_.owner());
      recorder_.observe("swap to " + pending_swap_->to + " did not take effect within 10 s");
      swap_over();
    } else if (now - pending_swap_->last_sent > 200ms) {
      send_swap(pending_swap_->to, recorder_.strengths().at(pending_swap_->to), pending_swap_->at_s, pending_swap_->id);
      pending_swap_->last_sent = now;
    }
  }

  bool supervise() {
    auto last_progress = Clock::now();
    auto last_truth = Clock::now();
    for (;;) {
      poll_status();
      // Silence is judged against when the statuses were last taken, not against the clock after
      // the rest of the loop: a loop held up elsewhere must not take its own delay for the plant's.
      const auto listened = Clock::now();
      poll_trajectory();
      poll_commands();
      poll_requests();
      // hil stop, the live view's stop: the run ends here, its results written, as interrupted.
      if (interrupted_) return false;
      repeat_pending_swap();
      node_.status().state = wire::NodeState::running;
      node_.status().sim_time = recorder_.sim_time();
      node_.status().samples = recorder_.samples();
      node_.publish_status();  // throttled to ~10 Hz; tools wait for it
      const bool got = poll_truth();
      if (got) last_truth = Clock::now();
      resend_wrenches_until_the_plant_steps();
      if (recorder_.samples() >= recorder_.expected_samples()) return true;
      const auto plant = nodes_.find("plant");
      if (plant != nodes_.end()) {
        const auto st = plant->second.last.state;
        // Run control is volatile and a reader may match our writer after we saw it match: until
        // the plant leaves READY, say RUN_START again (the same command; a running plant ignores it).
        if (st == wire::NodeState::ready && recorder_.samples() == 0 && Clock::now() - last_start_sent_ > 500ms) {
          send(wire::RunCommandKind::start, "", recorder_.duration(), {}, start_id_);
          last_start_sent_ = Clock::now();
        }
        if (st == wire::NodeState::failed) {
          failure_ = "plant failed: " + plant->second.last.message;
          return false;
        }
        // The plant stops publishing once done or braking to rest; wait for the last samples.
        if ((st == wire::NodeState::done) && Clock::now() - last_truth > 1s) {
          failure_ = "plant finished after " + std::to_string(recorder_.samples()) + " of " +
                     std::to_string(recorder_.expected_samples()) + " steps";
          return false;
        }
        // A plant whose records still come is stepping: on a starved machine its statuses came
        // 1-3 s late in bursts (a reliable reader holds them behind a lost or late one) while the
        // steps went on. A killed or stopped plant sends neither.
        if (listened - std::max(plant->second.seen, last_truth) > 3s) {
          failure_ = "plant fell silent (no status or record for 3 s)";
          return false;
        }
      }
      for (const auto& [name, rec] : nodes_) {
        if (rec.last.state == wire::NodeState::failed && !reported_failures_.count(name)) {
          reported_failures_.insert(name);
          recorder_.observe(name + " failed: " + rec.last.message);
          spdlog::warn("{} failed: {}", name, rec.last.message);
        }
        // A node that stops saying how it is (killed, stopped, cut off) while the run goes on: in
        // the record when it happened, and named if the run is then stopped.
        const bool watched = rec.last.role == wire::NodeRole::plant || rec.last.role == wire::NodeRole::planner ||
                             rec.last.role == wire::NodeRole::controller;
        const bool silent = watched && rec.last.state != wire::NodeState::done && listened - rec.seen > 3s;
        if (silent && !silent_nodes_.count(name)) {
          silent_nodes_.insert(name);
          recorder_.observe(name + " fell silent (no status for 3 s)");
          spdlog::warn("t={:.3f} s: {} fell silent (no status for 3 s)", recorder_.sim_time(), name);
        } else if (!silent && silent_nodes_.erase(name) > 0) {
          recorder_.observe(name + " heard again");
          spdlog::info("t={:.3f} s: {} heard again", recorder_.sim_time(), name);
        }
      }
      if (dds::stop_requested()) {
        std::string silent;
        for (const auto& name : silent_nodes_) silent.append(silent.empty() ? "" : ", ").append(name);
        failure_ = silent.empty() ? "interrupted" : "interrupted after " + silent + " fell silent";
        interrupted_ = silent.empty();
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
    std::printf("progress t=%.2f/%.2f s sim (%.0f%%), %.1f s wall, owner %s, standby [%s], rmse %.2f um\n", recorder_.sim_time(),
                recorder_.duration(), 100.0 * recorder_.sim_time() / std::max(recorder_.duration(), 1e-9), wall, recorder_.owner().c_str(), standby.c_str(),
                recorder_.rmse_cartesian() * 1e6);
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
    joined_[s.node] = {s, recorder_.sim_time()};
    spdlog::info("controller '{}' joined the run at t = {:.3f} s ({}, {})", s.node, recorder_.sim_time(), s.vendor, s.message);
    recorder_.observe("controller " + s.node + " joined (" + s.vendor + ", " + s.message + ")");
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
  // The run protocol's verbs a supervisor answers: the tools' requests, and a shutdown.
  void swap_request(const wire::RunControl& rc) override {
    recorder_.record_run_control(rc, false);
    request_swap(rc);
  }
  void retire_request(const wire::RunControl& rc) override {
    recorder_.record_run_control(rc, false);
    request_retire(rc);
  }
  void shutdown() override {
    failure_ = "shut down by request";
    interrupted_ = true;
  }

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
    const double at = rc.at_time_s;
    if (!std::isfinite(at) || at < 0.0) {
      answer_request(rc, false, fmt::format("--at {} is not a simulated time (s, > 0)", at));
      return;
    }
    if (at > 0.0 && at <= recorder_.sim_time()) {
      answer_request(rc, false, fmt::format("--at {} s has passed: the run is at t = {:.3f} s", at, recorder_.sim_time()));
      return;
    }
    if (at > 0.0 && at >= recorder_.duration()) {
      answer_request(rc, false, fmt::format("--at {} s is not before the run's end ({} s)", at, recorder_.duration()));
      return;
    }
    // A timed one not yet due stands: its controller raises itself at its step whatever follows.
    if (pending_swap_ && pending_swap_->at_s > recorder_.sim_time()) {
      answer_request(rc, false, fmt::format("the swap to {} at t = {} s is still to come", pending_swap_->to,
                                            pending_swap_->at_s));
      return;
    }
    if (to == recorder_.owner()) {
      answer_request(rc, true, to + " already owns the plant");
      return;
    }
    request_swap_to(to, at);
    answer_request(rc, true, "swap to " + to + (at > 0.0 ? fmt::format(" from the step at t = {} s", at) : std::string()));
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
    const auto& strengths = recorder_.strengths();
    for (const auto& [n, strength] : strengths) {
      if (n == name || retired_.count(n)) continue;
      if (!successor || strength > strengths.at(*successor)) successor = n;
    }
    for (const auto& [n, j] : joined_) {
      if (n != name && !retired_.count(n) && !successor) successor = n;
    }
    const std::string then = successor ? *successor + " takes over" : "no controller is left: the plant's watchdog brakes it to a safe stop";
    if (name == recorder_.owner() && rc.value < 0.5) {
      answer_request(rc, false, name + " owns the plant; retire it with --force (then " + then + ")");
      return;
    }
    retired_.insert(name);
    if (name == recorder_.owner() && successor) {
      // Hand the plant over first, as a requested swap (bumpless, and in lockstep no step waits
      // for an owner that is gone), then stop the old owner once the plant applies the new one.
      request_swap_to(*successor);
      retire_after_swap_ = name;
    } else {
      send(wire::RunCommandKind::shutdown, name, 0);
    }
    recorder_.observe("retire " + name + (name == recorder_.owner() ? " (the owner, forced: " + then + ")" : ""));
    answer_request(rc, true, "retire " + name + (name == recorder_.owner() ? "; " + then : ""));
  }

  void note_foreign(const wire::NodeStatus& s) {
    const std::string key = s.run_id + "/" + s.node;
    if (foreign_.count(key)) return;
    foreign_[key] = {s, recorder_.sim_time()};
    const std::string who = "node '" + s.node + "' (" + std::string(dds::role_name(s.role)) + ", " + s.vendor + ", " +
                            (s.run_id.empty() ? std::string("no run id") : "run " + s.run_id) + ")";
    spdlog::warn("a participant of another run is on domain {}: {}; it is left out of this run's record",
                 options_.node.domain_id, who);
    recorder_.observe("foreign participant on the domain: " + who);
  }

  void poll_status() {
    wire::NodeStatus s;
    while (status_reader_->take(s)) {
      recorder_.record_status(s);
      if (!of_this_run(s)) {
        note_foreign(s);
        continue;
      }
      note_joined(s);
      auto& rec = nodes_[s.node];
      if (rec.last.state != s.state && !rec.last.node.empty()) {
        recorder_.observe(s.node + " " + dds::state_name(rec.last.state) + " -> " + dds::state_name(s.state));
      }
      rec.last = s;
      rec.seen = Clock::now();
    }
  }

  void poll_trajectory() {
    wire::TrajectoryChunk c;
    dds::SampleInfo info;
    while (trajectory_reader_->take(c, &info)) {
      if (const auto v = plan_intake_.check(c, info.writer); v != dds::PlanIntake::Verdict::accepted) {
        spdlog::warn("trajectory chunk {} (samples from {}, plan '{}') refused: {}", c.index, c.first_sample, c.plan_id,
                     dds::PlanIntake::name(v));
        recorder_.observe(fmt::format("trajectory chunk {} refused: {}", c.index, dds::PlanIntake::name(v)));
        continue;
      }
      recorder_.add_chunk(c);
      feed_.add_chunk(c);
    }
  }

  // Returns the answers taken (idle commands not counted).
  std::size_t poll_commands() {
    wire::TorqueCommand c;
    std::size_t answers = 0;
    while (command_reader_->take(c)) {
      recorder_.record_command(c);
      if (c.answers_sequence == wire::kAnswersNothing) {
        idle_from_.insert(c.controller_id);
        continue;
      }
      laws_[c.controller_id] = c.law;
      ++answers;
    }
    return answers;
  }

  // hil swap / hil inject from another terminal.
  void poll_requests() {
    (void)protocol_.poll();
    wire::ContactWrench w;
    while (injected_reader_->take(w)) {
      recorder_.record_wrench(w);
      if (w.source == "inject") {
        recorder_.injected_wrench();
        recorder_.observe("wrench injected: id " + std::to_string(w.id));
      }
    }
  }

  // At most kTruthBatch records a call, so the loop takes the commands in between: a supervisor
  // that fell behind holds up to 100,000 plant records (KEEP_ALL), and draining them all at once
  // can overflow the command recorder's 4,096 answers. 512 steps of answers from up to 8
  // controllers fit. (The record's lost answers seen on a loaded machine were mostly the writers'
  // history: dds/src/qos.cpp, torque_command.)
  static constexpr int kTruthBatch = 512;
  bool poll_truth() {
    bool any = false;
    wire::PlantTruth t;
    for (int n = 0; n < kTruthBatch && truth_reader_->take(t); ++n) {
      any = true;
      recorder_.record(t);
    }
    return any;
  }

  // A node that joined the run (hil node --run) has no launcher to signal it: the shutdown is its
  // only way out. A Cyclone DDS joiner of a Fast DDS run never got the one shutdown the
  // supervisor used to send before writing its results (2 of 2 runs, 2026-12-22; the cause in the
  // middleware was not found) and answered the next run on the domain. The supervisor now waits
  // until every node of the run that is still alive has said it is done, saying it again with a
  // new id every kShutdownRepeat, for at most kShutdownHeardWithin (HilRun.AJoinerThatIsNot...).
  static constexpr auto kShutdownHeardWithin = std::chrono::seconds(2);
  static constexpr auto kShutdownRepeat = std::chrono::milliseconds(200);
  void say_shutdown_until_heard() {
    const auto until = Clock::now() + kShutdownHeardWithin;
    auto said = Clock::now();
    while (Clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      poll_status();
      std::string unheard;
      for (const auto& [name, rec] : nodes_) {
        // Gone: no status for 5 of a controller's status periods (100 ms).
        const bool left = rec.last.state == wire::NodeState::done || rec.last.state == wire::NodeState::failed ||
                          Clock::now() - rec.seen > std::chrono::milliseconds(500);
        if (!left && rec.last.role != wire::NodeRole::supervisor) {
          unheard += (unheard.empty() ? "" : ", ") + name;
        }
      }
      if (unheard.empty()) return;
      if (Clock::now() - said < kShutdownRepeat) continue;
      spdlog::info("shutdown not yet answered by {}: said again", unheard);
      send(wire::RunCommandKind::shutdown, "", 0);
      said = Clock::now();
    }
  }

  // ---------------------------------------------------------------- results
  int finish(bool completed) {
    poll_commands();
    const auto ended = Clock::now();  // the run's wall time leaves out the wait for the nodes to leave
    send(wire::RunCommandKind::shutdown, "", 0);
    say_shutdown_until_heard();
    node_.status().state = completed ? wire::NodeState::done : wire::NodeState::failed;
    node_.status().message = failure_;
    node_.publish_status(true);

    supervisor::RunFacts facts;
    facts.run_id = options_.node.run_id;
    facts.domain = options_.node.domain_id;
    facts.wall_time_s = std::chrono::duration<double>(ended - started_).count();
    facts.interrupted = interrupted_;
    for (const auto& [name, rec] : nodes_) {
      facts.deadline_misses += rec.last.offered_deadline_missed + rec.last.requested_deadline_missed;
      if (rec.last.role == wire::NodeRole::plant) {
        facts.rejected_commands += rec.last.rejected_commands;
        facts.late_commands += rec.last.late_commands;
      }
      facts.nodes[name] = {{"state", dds::state_name(rec.last.state)},
                           {"vendor", rec.last.vendor},
                           {"offered_deadline_missed", rec.last.offered_deadline_missed},
                           {"requested_deadline_missed", rec.last.requested_deadline_missed},
                           {"rejected_commands", rec.last.rejected_commands},
                           {"late_commands", rec.last.late_commands},
                           {"saturated_commands", rec.last.saturated_commands},
                           {"message", rec.last.message}};
    }
    for (const auto& [key, f] : foreign_) {
      facts.foreign_participants.push_back({{"node", f.first.node},
                                            {"role", dds::role_name(f.first.role)},
                                            {"vendor", f.first.vendor},
                                            {"run_id", f.first.run_id},
                                            {"state", dds::state_name(f.first.state)},
                                            {"seen_at_sim_time_s", f.seen_at_sim_time}});
    }
    for (const auto& [name, j] : joined_) {
      const auto it = nodes_.find(name);
      facts.joined_controllers.push_back({{"name", name},
                                          {"vendor", j.first.vendor},
                                          {"joined_at_sim_time_s", j.seen_at_sim_time},
                                          {"law", laws_.count(name) ? json(laws_.at(name)) : json(nullptr)},
                                          {"announced", j.first.message},
                                          {"retired", retired_.count(name) > 0},
                                          {"state", it == nodes_.end() ? "?" : dds::state_name(it->second.last.state)}});
    }
    if (!options_.node.security_dir.empty()) {
      facts.security = {{"folder", std::filesystem::absolute(options_.node.security_dir).string()},
                        {"plugins", "PKI-DH, Access-Permissions, AES-GCM-GMAC"}};
    }
    if (!options_.scheduling.empty()) facts.scheduling = json::parse(options_.scheduling, nullptr, false);
    // Null when none was refused, as in a batch run (the record of a clean run is the same both ways).
    for (const auto v : {dds::PlanIntake::Verdict::foreign_writer, dds::PlanIntake::Verdict::other_plan,
                         dds::PlanIntake::Verdict::hole, dds::PlanIntake::Verdict::backwards}) {
      if (plan_intake_.refused() > 0) facts.refused_chunks[dds::PlanIntake::name(v)] = plan_intake_.count(v);
    }
    recorder_.set_milling_segments(feed_.milling_segments());
    return recorder_.finish(completed, failure_, facts);
  }

  Options options_;
  supervisor::Scenario scenario_;
  dds::PlanIntake plan_intake_;  // only the planner's chunks, in order
  dds::Node node_;
  dds::RunProtocol protocol_{node_, *this};
  supervisor::RunRecorder recorder_;
  supervisor::DisturbanceFeed feed_;
  std::unique_ptr<dds::Reader<wire::NodeStatus>> status_reader_;
  std::unique_ptr<dds::Reader<wire::PlantTruth>> truth_reader_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_reader_;
  std::unique_ptr<dds::Reader<wire::TorqueCommand>> command_reader_;
  std::unique_ptr<dds::Reader<wire::ContactWrench>> injected_reader_;
  std::unique_ptr<dds::Writer<wire::RunControl>> control_writer_;
  std::unique_ptr<dds::Writer<wire::ContactWrench>> wrench_writer_;
  std::map<std::string, NodeRecord> nodes_;
  std::map<std::string, std::string> laws_;
  std::set<std::string> reported_failures_;
  std::set<std::string> silent_nodes_;  // no status for 3 s, until heard again
  std::set<std::string> idle_from_;  // controllers whose idle commands our reader delivered
  std::map<std::string, Sighting> foreign_;
  std::map<std::string, Sighting> joined_;  // controllers that joined the run, by name
  std::set<std::string> retired_;
  struct PendingSwap {
    std::string to;
    std::uint64_t id;
    double at_s;  // hil swap --at, or 0
    Clock::time_point first_sent, last_sent;
  };
  std::optional<PendingSwap> pending_swap_;
  std::optional<std::string> retire_after_swap_;  // a forced retirement waiting for its hand-over
  std::string failure_;
  bool interrupted_ = false;  // failure_ is a stop asked for (Ctrl-C, a signal, a shutdown request), not a fault
  bool resend_wrenches_ = true;                  // until the plant's first record
  std::vector<wire::ContactWrench> sent_wrenches_;
  Clock::time_point last_wrench_resend_ = Clock::now();
  std::uint64_t command_id_ = 0;
  Clock::time_point started_ = Clock::now();
  Clock::time_point last_start_sent_ = Clock::now();
  std::uint64_t start_id_ = 0;
};

}  // namespace

namespace hil::supervisor {

void add_supervisor_options(CLI::App& app, SupervisorOptions& options) {
  dds::add_node_options(app, options.node, "supervisor");
  app.add_option("--scenario", options.scenario, "scenario YAML")->required();
  app.add_option("--set", options.sets, "KEY=VALUE: a scenario key changed for this run (repeatable)");
  app.add_option("--out", options.out, "results folder")->capture_default_str();
  app.add_option("--discovery-timeout", options.discovery_timeout_s, "seconds to wait for every node")
      ->capture_default_str();
  app.add_option("--expect", options.expect, "nodes that must be ready (default: plant, planner, controllers)");
  app.add_option("--scheduling", options.scheduling,
                 "JSON: the real-time scheduling the launcher got for the plant and controllers (kept in summary.json)");
}

int run_supervisor(SupervisorOptions options) {
  try {
    std::vector<ScenarioOverride> overrides;
    for (const auto& text : options.sets) overrides.push_back(parse_override(text));
    auto scenario = load_scenario(options.scenario, overrides);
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
    return dds::exit_bad_input;
  }
}

}  // namespace hil::supervisor
