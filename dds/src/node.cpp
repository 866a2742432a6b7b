#include "hil/dds/node.hpp"

#include "hil/dds/cpu_affinity.hpp"
#include "hil/dds/run_dispatcher.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <csignal>

namespace hil::dds {

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
}  // namespace

void add_node_options(CLI::App& app, NodeOptions& options, const std::string& default_name) {
  options.name = default_name;
  app.add_option("--dds", options.vendor, "DDS vendor: fastdds or cyclonedds")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}))
      ->capture_default_str();
  app.add_option("--domain", options.domain_id, "DDS domain id (default: HIL_DOMAIN_ID or 42)")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--name", options.name, "node name on the wire (at most 32 characters)")->capture_default_str();
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  app.add_option("--run-id", options.run_id,
                 "the run this node belongs to (hil run sets it; a supervisor names nodes of other runs by it)");
  app.add_option("--security", options.security_dir,
                 "DDS Security folder (hil security init DIR): authenticate, encrypt, and publish only what "
                 "this node's role may")
      ->check(CLI::ExistingDirectory);
  app.add_option("--security-identity", options.security_identity,
                 "the identity of the security folder to use (default: the node's role)")
      ->needs("--security");
}

ParticipantOptions participant_options(const NodeOptions& options, wire::NodeRole role) {
  ParticipantOptions p{options.domain_id, options.name};
  if (!options.security_dir.empty()) {
    p.security = security_files(options.security_dir, options.security_identity.empty()
                                                          ? default_security_identity(role)
                                                          : std::string_view(options.security_identity));
  }
  return p;
}

void setup_logging(const NodeOptions& options) {
  auto logger = spdlog::stderr_color_mt(options.name.empty() ? "hil" : options.name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::set_level(spdlog::level::from_str(options.log_level));
}

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_stop.load(); }

Node::Node(const NodeOptions& options, wire::NodeRole role) {
  if (options.name.size() > wire::kNameLength) {
    throw std::invalid_argument("--name '" + options.name + "' is longer than " +
                                std::to_string(wire::kNameLength) + " characters");
  }
  if (options.run_id.size() > wire::kRunIdLength) {
    throw std::invalid_argument("--run-id '" + options.run_id + "' is longer than " +
                                std::to_string(wire::kRunIdLength) + " characters");
  }
  participant_ = Participant::create(parse_vendor(options.vendor), participant_options(options, role));
  status_writer_ = participant_->create_writer(topics::node_status, profiles::node_status());
  control_reader_ = participant_->create_reader(topics::run_control, profiles::run_control());
  status_.node = options.name;
  status_.role = role;
  status_.vendor = std::string(to_string(participant_->vendor()));
  status_.run_id = options.run_id;
  spdlog::info("{} on {} (domain {}, {} transport{}){}; CPUs {}", options.name, status_.vendor, participant_->domain_id(),
               participant_->config_source() == ConfigSource::loopback_default ? "loopback" : "user-configured",
               options.security_dir.empty()
                   ? std::string()
                   : ", secured as " + (options.security_identity.empty() ? std::string(wire::role_name(role))
                                                                          : options.security_identity),
               options.run_id.empty() ? std::string() : ", run " + options.run_id, cpu_list_text(allowed_cpus()));
}

Node::~Node() {
  if (status_writer_) status_writer_->wait_for_acknowledgments(kFinalStatusWait);
}

void Node::publish_status(bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && status_.state == last_published_state_ && now - last_publish_ < std::chrono::milliseconds(100)) {
    return;
  }
  if (status_.message.size() > wire::kMessageLength) status_.message.resize(wire::kMessageLength);
  status_writer_->write(status_);
  last_publish_ = now;
  last_published_state_ = status_.state;
}

bool Node::next_command(wire::RunControl& out) {
  while (control_reader_->take(out)) {
    if (addressed_to(out, status_.node)) return true;
  }
  return false;
}

}  // namespace hil::dds
