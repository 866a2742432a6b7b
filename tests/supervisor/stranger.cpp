// A stranger on a running run's domain (no DDS Security), for the fault matrix: it watches the
// plant's joint states and, from step --from on, writes on the command, trajectory and wrench
// topics what no process of the run may send, --rounds times, each at the newest step it saw:
//   commands: NaN and inf forces and the wrong number of them at strength 1000; an answer to a step
//             not yet published at 1000; no controller_id; one answer twice; the run's controller's
//             controller_id (a forgery) answering the current step with other forces; an answer to a
//             past step (strength 1);
//   chunks:   the plan's plan_id, starting where the planner's next chunk will (a wild trajectory
//             the controllers would track), another plan_id, one going back to sample 0 (all from a
//             writer that is not the planner);
//   wrenches: 10^9 N, 10^8 N·m, NaN, a 10^9 s duration, a negative duration.
// Prints one JSON line with what it sent, by kind, and exits 0 (2 if the run never reached --from).

#include "hil/dds/participant.hpp"
#include "hil/dds/qos.hpp"
#include "hil/dds/topics.hpp"
#include "hil/dds/wire.hpp"
#include "hil/robots/robot.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <thread>

namespace {

using namespace hil;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string vendor = "fastdds";
  int domain = 0;
  std::string robot = "spider4";
  std::string controller = "ctl-main";  // the run's controller, whose name it forges
  std::uint64_t from = 200;
  int rounds = 5;
  double step_timeout_s = 2.0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"hil test stranger: malformed messages on a running run's topics"};
  app.add_option("--dds", o.vendor)->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  app.add_option("--domain", o.domain)->required();
  app.add_option("--robot", o.robot)->check(CLI::IsMember({"arrow", "spider4"}));
  app.add_option("--controller", o.controller);
  app.add_option("--from", o.from, "the first step to act at");
  app.add_option("--rounds", o.rounds);
  app.add_option("--step-timeout", o.step_timeout_s, "the run's (lockstep QoS must match)");
  CLI11_PARSE(app, argc, argv);

  const auto robot = robots::make_robot(o.robot);
  const int n = robot->info().actuators;
  const dds::LoopTiming timing = dds::loop_timing("lockstep", robot->info().period_s, o.step_timeout_s);
  auto participant = dds::Participant::create(dds::parse_vendor(o.vendor), dds::ParticipantOptions(o.domain, "stranger"));
  auto states = participant->create_reader(dds::topics::joint_state, dds::profiles::joint_state(timing));
  auto plan = participant->create_reader(dds::topics::trajectory, dds::profiles::trajectory());
  auto commands = participant->create_writer(dds::topics::torque_command, dds::profiles::torque_command(timing));
  auto chunks = participant->create_writer(dds::topics::trajectory, dds::profiles::trajectory());
  auto wrenches = participant->create_writer(dds::topics::contact_wrench, dds::profiles::contact_wrench());

  std::map<std::string, int> sent;
  wire::JointState js;
  wire::TrajectoryChunk seen;
  std::string plan_id;
  std::uint64_t next_sample = 0;
  std::uint64_t newest = 0;
  bool any_state = false;
  const auto end = Clock::now() + 120s;
  const auto command = [&](const std::string& id, std::uint32_t strength, std::uint64_t k, double force, int size) {
    wire::TorqueCommand c;
    c.controller_id = id;
    c.law = "stranger";
    c.strength = strength;
    c.answers_sequence = k;
    c.forces.setConstant(size, force);
    return c;
  };
  const auto send_command = [&](const char* kind, const wire::TorqueCommand& c) {
    if (commands->write(c)) ++sent[kind];
  };
  int round = 0;
  bool settled = false;
  std::uint64_t last_round_step = 0;
  std::uint64_t wrench_id = 9'000'000;
  while (round < o.rounds && Clock::now() < end) {
    states->wait(5ms);
    while (states->take(js)) {
      if (js.sequence_number == wire::kNoStep) continue;
      newest = std::max(newest, js.sequence_number);
      any_state = true;
    }
    while (plan->take(seen)) {  // the planner's newest chunk: the stranger's continues it
      plan_id = seen.plan_id;
      next_sample = std::max(next_sample, seen.first_sample + seen.samples.size());
    }
    // Each round at a step 50 past the last one's: no two rounds answer the same steps.
    if (!any_state || newest < o.from || (round > 0 && newest < last_round_step + 50) || plan_id.empty()) continue;
    // Reliable writers deliver what they write once matched: the plant and the supervisor read
    // commands, the controller and the supervisor the plan, the plant and the supervisor wrenches.
    if (commands->status().matched_readers < 2 || chunks->status().matched_readers < 2 ||
        wrenches->status().matched_readers < 2) {
      continue;
    }
    // Matched on the writer's side is not yet on the reader's: on Fast DDS the first samples of a
    // writer that keeps acknowledged ones (commands) were then lost now and then, under load.
    if (!settled) {
      std::this_thread::sleep_for(1s);
      settled = true;
      continue;
    }
    const std::uint64_t k = newest;
    last_round_step = k;
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    send_command("nan", command("stranger", 1000, k, nan, n));
    send_command("inf", command("stranger", 1000, k, inf, n));
    send_command("wrong_size", command("stranger", 1000, k, 1.0, n - 1));
    send_command("future", command("stranger", 1000, k + 1000, 1.0, n));
    send_command("no_id", command("", 1000, k, 1.0, n));
    send_command("past", command("stranger-past", 1, k - 50, 1.0, n));
    // The first is a weak controller's answer, taken (never applied: it does not own); the second a duplicate.
    send_command("duplicate_first", command("stranger-dup", 1, k, 1.0, n));
    send_command("duplicate", command("stranger-dup", 1, k, 2.0, n));
    send_command("forged", command(o.controller, 20, k, 50.0, n));
    send_command("forged", command(o.controller, 20, k + 1, 50.0, n));

    wire::TrajectoryChunk c = seen;
    c.plan_id = plan_id;
    c.first_sample = next_sample;  // where the planner's next chunk will start
    c.start_time = static_cast<double>(c.first_sample) * c.step;
    for (auto& s : c.samples) s.q.setConstant(n, 0.3);  // a wild trajectory, if anybody tracked it
    if (chunks->write(c)) ++sent["chunk_foreign"];
    c.plan_id = "stranger";
    if (chunks->write(c)) ++sent["chunk_other_plan"];
    c.plan_id = plan_id;
    c.first_sample = 0;
    c.start_time = 0;
    if (chunks->write(c)) ++sent["chunk_backwards"];

    const auto wrench = [&](const char* kind, double force, double torque, double duration) {
      wire::ContactWrench w;
      w.id = ++wrench_id;
      w.apply_time = -1.0;  // now
      w.duration = duration;
      w.force = {force, 0.0, 0.0};
      w.torque = {0.0, 0.0, torque};
      w.source = "stranger";
      if (wrenches->write(w)) ++sent[kind];
    };
    wrench("wrench_force", 1e9, 0.0, 0.1);
    wrench("wrench_torque", 0.0, 1e8, 0.1);
    wrench("wrench_nan", nan, 0.0, 0.1);
    wrench("wrench_duration", 10.0, 0.0, 1e9);
    wrench("wrench_negative_duration", 10.0, 0.0, -1.0);
    ++round;
  }
  std::this_thread::sleep_for(500ms);  // reliable writers: let the last samples reach their readers
  nlohmann::json out = sent;
  out["rounds"] = round;
  out["last_step"] = newest;
  std::printf("%s\n", out.dump().c_str());
  return round == o.rounds ? 0 : 2;
}
