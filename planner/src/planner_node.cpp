#include "planner_node.hpp"

#include "hil/dds/participant.hpp"
#include "hil/dds/run_protocol.hpp"
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/planner/wire_chunk.hpp"
#include "hil/robots/robot.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace hil::planner {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kChunkSamples = wire::kMaxChunkSamples;

std::size_t div_ceil(std::size_t a, std::size_t b) { return (a + b - 1) / b; }

// FNV-1a, 64 bit: a plan id that changes whenever the program or the options change.
std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = 1469598103934665603ull) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string default_plan_id(const PlannerNodeOptions& o) {
  std::ifstream in(o.program, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ostringstream settings;
  settings.precision(17);
  settings << o.robot << '|' << o.robot_parameters << '|' << o.feed_override << '|' << o.rotate_z_deg << '|'
           << o.force_margin;
  for (const double v : o.origin) settings << '|' << v;
  for (const double v : o.tool_angles_deg) settings << '|' << v;
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx",
                static_cast<unsigned long long>(fnv1a(settings.str(), fnv1a(text))));
  const std::string suffix = "-" + o.robot + "-" + hash;
  std::string stem = std::filesystem::path(o.program).stem().string();
  if (stem.size() + suffix.size() > wire::kPlanIdLength) stem.resize(wire::kPlanIdLength - suffix.size());
  return stem + suffix;
}

Placement make_placement(const hil::robots::Robot& robot, const PlannerNodeOptions& o) {
  Placement p = default_placement(robot);
  if (!o.origin.empty()) p.origin = Eigen::Vector3d(o.origin[0], o.origin[1], o.origin[2]);
  p.rotation = Eigen::AngleAxisd(o.rotate_z_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (!o.tool_angles_deg.empty())
    p.tool_angles = Eigen::Vector2d(o.tool_angles_deg[0], o.tool_angles_deg[1]) * std::numbers::pi / 180.0;
  return p;
}

// A planner answers only RUN_SHUTDOWN.
struct PlannerVerbs final : hil::dds::RunComponent {
  void shutdown() override { spdlog::info("shutdown requested"); }
};

// Publishes FAILED (and logs) until the linger ends, a shutdown arrives or a signal stops us.
int fail(hil::dds::Node& node, hil::dds::RunProtocol& protocol, const std::string& why, double linger_s,
         hil::dds::ExitCode code) {
  spdlog::error("{}", why);
  node.status().state = wire::NodeState::failed;
  node.status().message = why;
  node.publish_status(true);
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(linger_s));
  while (Clock::now() < end && protocol.poll()) {
    std::this_thread::sleep_for(20ms);
    node.publish_status(false);
  }
  return code;
}

}  // namespace

void add_planner_options(CLI::App& app, PlannerNodeOptions& o) {
  app.add_option("--robot", o.robot, "robot the program runs on")
      ->required()
      ->check(CLI::IsMember({"arrow", "spider4"}));
  app.add_option("--robot-parameters", o.robot_parameters,
                 "robot parameter YAML (default: the shipped robots/<robot>/<robot>.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--program", o.program, "G-code program to plan and stream")->required();
  app.add_option("--feed-override", o.feed_override,
                 "multiplies every programmed F, as a CNC's feed-override knob; G0 rapids keep the machine's "
                 "rapid speed; a feed above the machine's maximum after the override is refused naming the line")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--feed-mm-min", o.feed_mm_min,
                 "the forward speed F of the program's cutting moves, mm/min, as the papers state it: its first "
                 "programmed F becomes this feed and the others scale with it (sets the feed override)")
      ->check(CLI::PositiveNumber)
      ->excludes("--feed-override");
  app.add_option("--origin", o.origin,
                 "X Y Z in m, robot base frame: where the program origin goes (default: the tool position of "
                 "the robot's home pose, the workspace centre)")
      ->expected(3);
  app.add_option("--rotate-z", o.rotate_z_deg, "program axes turned about the base z axis, degrees")
      ->capture_default_str();
  app.add_option("--tool-angles", o.tool_angles_deg,
                 "A B in degrees, held for the whole program: ARROW theta_z theta_x, SPIDER4 phi psi "
                 "(default: the home pose's)")
      ->expected(2);
  app.add_option("--force-margin", o.force_margin,
                 "share of each actuator's limit the plan may not use (left for the feedback)")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  app.add_option("--horizon", o.horizon_s,
                 "simulated seconds of trajectory published ahead of the plant's time")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--plan-id", o.plan_id,
                 "id carried by every chunk (default: <program stem>-<robot>-<hash of program and options>)");
  app.add_option("--failure-linger", o.failure_linger_s,
                 "seconds FAILED is republished before the process exits with code 2")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

std::size_t horizon_samples(double horizon_s, double period_s) {
  return static_cast<std::size_t>(std::ceil(horizon_s / period_s - 1e-9));
}

std::size_t plant_sample_index(double sim_time, double period_s) {
  if (!(sim_time > 0.0)) return 0;
  return static_cast<std::size_t>(std::floor(sim_time / period_s + 1e-6));
}

std::size_t samples_to_publish(std::size_t plant_sample, std::size_t horizon, std::size_t total) {
  return std::min(total, kChunkSamples * div_ceil(plant_sample + horizon, kChunkSamples));
}

int run_planner_node(const hil::dds::NodeOptions& node_options, const PlannerNodeOptions& given) {
  hil::dds::Node node(node_options, wire::NodeRole::planner);
  PlannerVerbs verbs;
  hil::dds::RunProtocol protocol(node, verbs);
  PlannerNodeOptions options = given;
  node.status().state = wire::NodeState::starting;
  node.status().message = "planning " + options.program;
  node.publish_status(true);

  // Everything is checked before anything is streamed: the stream's constructor validates
  // every sample against the workspace and the actuators.
  std::unique_ptr<TrajectoryStream> stream;
  std::string plan_id;
  std::size_t horizon = 0;
  try {
    const GcodeProgram program = read_gcode_file(options.program);
    if (options.feed_mm_min > 0) options.feed_override = feed_override_for(program, options.feed_mm_min);
    plan_id = options.plan_id.empty() ? default_plan_id(options) : options.plan_id;
    if (plan_id.size() > wire::kPlanIdLength)
      throw std::invalid_argument("--plan-id '" + plan_id + "' is longer than " +
                                  std::to_string(wire::kPlanIdLength) + " characters");
    std::shared_ptr<const hil::robots::Robot> robot = hil::robots::make_robot(options.robot, {}, options.robot_parameters);
    const double period_s = robot->info().period_s;
    horizon = horizon_samples(options.horizon_s, period_s);
    // The QoS depth must hold every chunk from the plant's one to the horizon's end.
    const std::size_t chunks_ahead = div_ceil(horizon, kChunkSamples) + 1;
    const auto depth = static_cast<std::size_t>(hil::dds::profiles::trajectory().depth);
    if (chunks_ahead > depth) {
      std::ostringstream os;
      os << "--horizon " << options.horizon_s << " s needs " << chunks_ahead << " chunks of " << kChunkSamples
         << " samples at " << period_s * 1e3 << " ms, the trajectory QoS keeps " << depth << ": expected at most "
         << static_cast<double>((depth - 1) * kChunkSamples) * period_s << " s";
      throw std::invalid_argument(os.str());
    }
    PlanParameters params;
    params.limits = limits_for(robot->info().name);
    params.period_s = period_s;
    params.path.feed_override = options.feed_override;
    const auto plan = plan_program(program, params);
    StreamOptions stream_options;
    stream_options.force_margin = options.force_margin;
    stream = std::make_unique<TrajectoryStream>(plan, robot, make_placement(*robot, options), stream_options);

  } catch (const std::exception& e) {
    return fail(node, protocol, e.what(), options.failure_linger_s, hil::dds::exit_bad_input);
  }

  const std::size_t total = stream->total_samples();
  const double period = stream->step();
  std::ostringstream summary;
  summary << "plan " << plan_id << ": " << total << " samples, " << stream->duration() << " s at "
          << period * 1e3 << " ms, " << div_ceil(total, kChunkSamples) << " chunks, peak force "
          << std::lround(100.0 * stream->peak_force_ratio()) << " % of limit";
  node.status().message = summary.str();

  auto writer = node.participant().create_writer(hil::dds::topics::trajectory, hil::dds::profiles::trajectory());
  // The plant's clock comes from its status (about every 100 ms wall), not from its joint states:
  // a joint-state reader here made the plant send every 5 kHz sample once more, a sixth of a
  // lockstep step's datagrams, to a process that reads them every 2 ms. The 2 s horizon covers
  // 100 ms of wall time up to 20x real time; beyond that a controller waits for its chunk.
  auto statuses = node.participant().create_reader(hil::dds::topics::node_status, hil::dds::profiles::node_status());

  TrajectoryChunk core_chunk;
  wire::TrajectoryChunk wire_chunk;
  std::uint32_t chunk_index = 0;
  std::size_t published = 0;
  std::size_t plant_k = 0;
  double plant_time = 0.0;

  auto top_up = [&]() -> bool {
    const std::size_t target = samples_to_publish(plant_k, horizon, total);
    while (published < target) {
      if (!stream->next_chunk(core_chunk, kChunkSamples)) break;
      to_wire(core_chunk, chunk_index, plan_id, wire_chunk);
      if (!writer->write(wire_chunk)) return false;
      ++chunk_index;
      published += core_chunk.samples.size();
      node.status().samples = published;
    }
    return true;
  };

  if (!top_up()) return fail(node, protocol, "the middleware refused trajectory chunk " + std::to_string(chunk_index),
                              options.failure_linger_s, hil::dds::exit_failed);
  node.status().state = wire::NodeState::ready;
  node.status().sim_time = stream->duration();
  node.publish_status(true);
  spdlog::info("{}; {} published ({} s horizon)", summary.str(), published, options.horizon_s);

  wire::NodeStatus status;
  std::uint32_t plants_seen = 0;
  while (protocol.poll()) {
    bool advanced = false;
    while (statuses->take(status)) {
      if (status.role != wire::NodeRole::plant || status.run_id != node.status().run_id) continue;
      plants_seen = 1;
      if (status.sim_time > plant_time) {
        plant_time = status.sim_time;
        plant_k = plant_sample_index(plant_time, period);
        advanced = true;
      }
    }
    if (advanced) {
      if (!top_up()) {
        return fail(node, protocol, "the middleware refused trajectory chunk " + std::to_string(chunk_index),
                    options.failure_linger_s, hil::dds::exit_failed);
      }
      node.status().sim_time = plant_time;
      const auto next = published == total ? wire::NodeState::done : wire::NodeState::running;
      if (next != node.status().state) {
        spdlog::info("{} at plant time {} s, {} of {} samples published",
                     next == wire::NodeState::done ? "last chunk published" : "following the plant", plant_time,
                     published, total);
      }
      node.status().state = next;
    }
    node.status().matched_writers = plants_seen;
    node.publish_status(false);
    std::this_thread::sleep_for(2ms);
  }
  node.publish_status(true);
  return hil::dds::exit_ok;
}

}  // namespace hil::planner
