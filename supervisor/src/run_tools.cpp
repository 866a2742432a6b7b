#include "hil/supervisor/run_tools.hpp"

#include "hil/supervisor/run_registry.hpp"

#include <cstdio>
#include <functional>
#include <optional>
#include <thread>

namespace hil::supervisor {

namespace {
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::uint64_t fresh_id() {
  return static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
}
}  // namespace

ToolTarget tool_target(const std::string& run_arg, std::optional<int> explicit_domain) {
  if (explicit_domain) {
    // The run on that domain, if this machine holds it, says whether it is secured.
    for (const auto& r : running_runs()) {
      if (r.domain == *explicit_domain) {
        return {r.domain, "domain " + std::to_string(r.domain), r.security, r.supervisor_dds};
      }
    }
    return {*explicit_domain, "domain " + std::to_string(*explicit_domain), {}, {}};
  }
  const auto r = find_run(run_arg);
  return {r.domain, "run " + r.name + " (domain " + std::to_string(r.domain) + ")", r.security, r.supervisor_dds};
}

dds::ParticipantOptions tool_participant(const ToolTarget& target, const std::string& name) {
  dds::ParticipantOptions o{target.domain, name};
  if (!target.security.empty()) {
    o.security = dds::security_files(target.security, dds::default_security_identity(wire::NodeRole::tool));
  }
  return o;
}

wire::RunControl supervisor_request(wire::RunCommandKind kind, const std::string& argument, double value,
                                    double at_time_s) {
  wire::RunControl rc;
  rc.id = fresh_id();
  rc.command = kind;
  rc.target = "supervisor";
  rc.argument = argument;
  rc.value = value;
  rc.at_time_s = at_time_s;
  return rc;
}

// Run control is volatile: `rc` is said again until the supervisor's status answers it
// (`answer`: a result for that status, or nothing yet; the supervisor acts on each id once).
ToolResult until_the_supervisor_answers(dds::Participant& p, const ToolTarget& target, const wire::RunControl& rc,
                                        const std::function<std::optional<ToolResult>(const wire::NodeStatus&)>& answer,
                                        std::chrono::milliseconds timeout) {
  auto w = p.create_writer(dds::topics::run_control, dds::profiles::run_control());
  auto status = p.create_reader(dds::topics::node_status, dds::profiles::node_status());
  bool supervisor_seen = false;
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    wire::NodeStatus s;
    while (status->take(s)) {
      if (s.role != wire::NodeRole::supervisor) continue;
      supervisor_seen = true;
      if (auto r = answer(s)) return *r;
    }
    if (supervisor_seen) w->write(rc);
    status->wait(200ms);
  }
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(timeout).count();
  return {1, (supervisor_seen ? "the supervisor did not answer within " + std::to_string(seconds) + " s"
                              : std::string("no supervisor answered")) +
                 " (" + target.description + ")"};
}

ToolResult send_request(dds::Participant& p, const ToolTarget& target, const wire::RunControl& rc,
                        std::chrono::milliseconds timeout) {
  const std::string done = "request " + std::to_string(rc.id) + " done";
  const std::string refused = "request " + std::to_string(rc.id) + " refused";
  return until_the_supervisor_answers(
      p, target, rc,
      [&](const wire::NodeStatus& s) -> std::optional<ToolResult> {
        if (s.message.find(done) != std::string::npos) return ToolResult{0, s.message};
        if (s.message.find(refused) != std::string::npos) return ToolResult{1, s.message};
        return std::nullopt;
      },
      timeout);
}

ToolResult inject_wrench(dds::Participant& p, const ToolTarget& target, const std::array<double, 3>& force,
                         const std::array<double, 3>& torque, double duration_s) {
  auto w = p.create_writer(dds::topics::contact_wrench, dds::profiles::contact_wrench());
  const auto end = Clock::now() + 10s;
  while (w->status().matched_readers < 2 && Clock::now() < end) std::this_thread::sleep_for(20ms);  // plant + supervisor
  if (w->status().matched_readers == 0) return {1, "nothing takes contact wrenches (" + target.description + ")"};
  wire::ContactWrench c;
  c.id = fresh_id();
  c.apply_time = -1.0;  // from the plant's current time
  c.duration = duration_s;
  for (std::size_t i = 0; i < 3; ++i) {
    c.force[i] = force[i];
    c.torque[i] = torque[i];
  }
  c.source = "inject";
  w->write(c);
  // Reliable but volatile: the writer must outlive the delivery.
  std::this_thread::sleep_for(500ms);
  char text[160];
  std::snprintf(text, sizeof text, "%.1f %.1f %.1f N for %.3f s sent to ", force[0], force[1], force[2], duration_s);
  return {0, text + target.description};
}

ToolResult stop_run(dds::Participant& p, const ToolTarget& target, std::chrono::milliseconds timeout) {
  wire::RunControl rc;
  rc.id = fresh_id();
  rc.command = wire::RunCommandKind::shutdown;
  rc.target = "supervisor";
  return until_the_supervisor_answers(
      p, target, rc,
      [&](const wire::NodeStatus& s) -> std::optional<ToolResult> {
        // It finishes the run (results written), then tells every node to shut down.
        if (s.state != wire::NodeState::done && s.state != wire::NodeState::failed) return std::nullopt;
        return ToolResult{0, "the run was stopped at t = " + std::to_string(s.sim_time) + " s: " + s.message + " (" +
                                 target.description + ")"};
      },
      timeout);
}

}  // namespace hil::supervisor
