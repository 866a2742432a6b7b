#pragma once
// The verbs that act on a running run from outside it: `hil swap`, `hil retire`, `hil inject`,
// and a stop. Shared by hil-launch (one short-lived participant per command) and hil-view (its
// own participant, on the page's buttons), so both do exactly the same on the wire.

#include "hil/dds/participant.hpp"

#include <array>
#include <chrono>
#include <optional>
#include <string>

namespace hil::supervisor {

// The domain a tool acts on, and how to name it in messages ("run NAME (domain D)").
struct ToolTarget {
  int domain = -1;
  std::string description;
  std::string security;  // the run's security folder: the tool joins as its "tool" identity
  std::string vendor;    // the run's supervisor's; empty when only a domain is known
};
// The participant a tool makes to act on `target`.
[[nodiscard]] dds::ParticipantOptions tool_participant(const ToolTarget& target, const std::string& name = "hil-tool");
// --domain when given, else that of the run named (or the only one going; find_run's RunError).
ToolTarget tool_target(const std::string& run_arg, std::optional<int> explicit_domain);

// What a verb did: status 0 when done, 1 when refused or unanswered; `message` says which
// (the launcher prints it on stdout when done, on stderr otherwise).
struct ToolResult {
  int status = 1;
  std::string message;
};

// A request to the run's supervisor (RUN_SWAP, RUN_RETIRE addressed to "supervisor"), with an id
// it acts on once however often it is repeated.
wire::RunControl supervisor_request(wire::RunCommandKind kind, const std::string& argument, double value,
                                    double at_time_s);

// Sends the request until the supervisor's status says it was done or refused (run control is
// volatile), for at most `timeout`.
ToolResult send_request(dds::Participant& participant, const ToolTarget& target, const wire::RunControl& request,
                        std::chrono::milliseconds timeout = std::chrono::seconds(15));

// A contact wrench on the running plant from its current time on, for `duration_s` simulated
// seconds (source "inject", which the supervisor counts).
ToolResult inject_wrench(dds::Participant& participant, const ToolTarget& target, const std::array<double, 3>& force,
                         const std::array<double, 3>& torque, double duration_s);

// Ends the run early with its results written (hil stop, the live view's stop): RUN_SHUTDOWN to
// the supervisor, which finishes the run as interrupted (summary.json `outcome`, "shut down by
// request"; hil run exits 5) and tells every node to shut down. Said again until the
// supervisor's status says it finished, for at most `timeout`.
ToolResult stop_run(dds::Participant& participant, const ToolTarget& target,
                    std::chrono::milliseconds timeout = std::chrono::seconds(15));

}  // namespace hil::supervisor
