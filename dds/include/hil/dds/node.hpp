#pragma once
// What every bench process has in common: command-line options for the middleware, logging,
// its status on the wire, the run-control commands addressed to it, and a clean stop on
// SIGINT/SIGTERM. The run protocol the commands belong to is run_protocol.hpp's.

#include "hil/dds/participant.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

namespace hil::dds {

struct NodeOptions {
  std::string vendor = "fastdds";
  int domain_id = default_domain_id();
  std::string name;
  std::string log_level = "info";
  std::string run_id;  // the launcher's name for the run; goes out in every NodeStatus
  std::string security_dir;       // empty: unsecured (security.hpp)
  std::string security_identity;  // empty: the node's role
};

// Lower-case names of node states and roles, for logs, events and summaries.
using wire::role_name;
using wire::state_name;

// Adds --dds, --domain, --name, --log-level, --run-id, --security and --security-identity.
void add_node_options(CLI::App& app, NodeOptions& options, const std::string& default_name);

// The participant a node of `role` with these options makes (its identity when secured).
[[nodiscard]] ParticipantOptions participant_options(const NodeOptions& options, wire::NodeRole role);

// spdlog at the requested level, with the node's name in every line, on stderr.
void setup_logging(const NodeOptions& options);

// Set by SIGINT/SIGTERM once install_stop_handlers() ran.
void install_stop_handlers();
[[nodiscard]] bool stop_requested();

class Node {
 public:
  Node(const NodeOptions& options, wire::NodeRole role);
  // Waits (at most kFinalStatusWait) until the readers have the last status: a process that exits
  // right after writing DONE otherwise loses it now and then, and the run's summary its counts.
  ~Node();
  Node(Node&&) = default;
  Node& operator=(Node&&) = default;
  static constexpr std::chrono::milliseconds kFinalStatusWait{500};

  [[nodiscard]] Participant& participant() { return *participant_; }
  [[nodiscard]] const std::string& name() const { return status_.node; }
  [[nodiscard]] Vendor vendor() const { return participant_->vendor(); }

  // The node's status, filled in by its loop; publish() sends it if 100 ms passed since the
  // last one or the state changed (force: always).
  wire::NodeStatus& status() { return status_; }
  void publish_status(bool force = false);

  // Next run-control command addressed to this node (by name) or to every node (empty target).
  bool next_command(wire::RunControl& out);

 private:
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<Writer<wire::NodeStatus>> status_writer_;
  std::unique_ptr<Reader<wire::RunControl>> control_reader_;
  wire::NodeStatus status_;
  wire::NodeState last_published_state_ = wire::NodeState::starting;
  std::chrono::steady_clock::time_point last_publish_{};
};

}  // namespace hil::dds
