// The planner process (hil-planner) against the transport-free core: a planner on one vendor and
// a reader on the other get, chunk by chunk and field by field, exactly what
// hil::planner::TrajectoryStream gives in this process; a reader that joins late still gets every
// chunk from the plant's current time on; with the plant's time standing still the planner
// publishes its horizon and no more; a program that leaves the workspace or does not parse makes
// the process publish FAILED naming the line and exit with code 2, with nothing streamed.

#include "hil/dds/participant.hpp"
#include "hil/planner/gcode.hpp"
#include "hil/planner/plan.hpp"
#include "hil/planner/trajectory_stream.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/subprocess.hpp"
#include "process_harness.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hil::test {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using dds::Vendor;
using planner::TrajectoryStream;

constexpr std::size_t kChunk = wire::kMaxChunkSamples;
constexpr double kHorizonS = 2.0;  // the planner's default, stated here independently

Vendor other(Vendor v) { return v == Vendor::fastdds ? Vendor::cyclonedds : Vendor::fastdds; }

// About 9.5 s for SPIDER4 (F2400 = 40 mm/s over 360 mm, stops at every corner).
constexpr const char* kSpiderProgram =
    "(planner node test: a square around the workspace centre)\n"
    "G17 G21 G90\n"
    "G1 X40 F2400\n"
    "G1 Y40\n"
    "G1 X-40\n"
    "G1 Y-40\n"
    "G1 X40\n"
    "G1 Y0\n"
    "G0 X0 Y0\n"
    "M2\n";

// About 3 s for ARROW at F2400 × 1.5.
constexpr const char* kArrowProgram =
    "(planner node test: a triangle in the workspace)\n"
    "G21 G90\n"
    "G1 X30 F2400\n"
    "G1 Y30\n"
    "G1 X-30 Y-30\n"
    "G1 X0 Y0\n"
    "M2\n";

std::string write_program(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "hil_planner_node";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The same program planned in this process, with the placement the options describe.
std::unique_ptr<TrajectoryStream> reference_stream(const std::string& robot_name, const std::string& program,
                                                   double feed_override, double rotate_z_deg) {
  std::shared_ptr<const robots::Robot> robot = robots::make_robot(robot_name);
  planner::PlanParameters params;
  params.limits = planner::limits_for(robot_name);
  params.period_s = robot->info().period_s;
  params.path.feed_override = feed_override;
  const auto plan = planner::plan_program(planner::read_gcode_file(program), params);
  planner::Placement placement = planner::default_placement(*robot);
  placement.rotation =
      Eigen::AngleAxisd(rotate_z_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return std::make_unique<TrajectoryStream>(plan, robot, placement);
}

// Number of samples the streaming rule allows with the plant at sample k (planner_node.hpp).
std::size_t allowed_samples(std::size_t k, double period, std::size_t total) {
  const auto horizon = static_cast<std::size_t>(std::llround(kHorizonS / period));
  return std::min(total, kChunk * ((k + horizon + kChunk - 1) / kChunk));
}

template <class V>
std::string diff_vector(const char* name, const V& got, const V& expected) {
  if (got.size() != expected.size())
    return std::string(name) + " has " + std::to_string(got.size()) + " values, expected " +
           std::to_string(expected.size());
  for (Eigen::Index i = 0; i < got.size(); ++i) {
    if (got[i] != expected[i]) {
      std::ostringstream os;
      os.precision(17);
      os << name << "[" << i << "] = " << got[i] << ", expected " << expected[i];
      return os.str();
    }
  }
  return {};
}

// Field by field, exact: the same code on the same inputs, and doubles cross the wire unchanged.
std::string diff_sample(const wire::TrajectorySample& w, const planner::TrajectorySample& c) {
  for (const std::string& d :
       {diff_vector("q", w.q, c.q), diff_vector("qd", w.qd, c.qd), diff_vector("qdd", w.qdd, c.qdd),
        diff_vector("pose", w.pose, c.x), diff_vector("pose_velocity", w.pose_velocity, c.xd),
        diff_vector("pose_acceleration", w.pose_acceleration, c.xdd)}) {
    if (!d.empty()) return d;
  }
  if (w.gcode_line != static_cast<std::uint32_t>(c.line))
    return "gcode_line " + std::to_string(w.gcode_line) + ", expected " + std::to_string(c.line);
  return {};
}

// A received chunk against samples [first_sample, ...) of the reference.
std::string diff_chunk(const wire::TrajectoryChunk& got, TrajectoryStream& ref, const std::string& plan_id) {
  const std::size_t total = ref.total_samples();
  const std::string where = "chunk " + std::to_string(got.index) + ": ";
  if (got.first_sample != kChunk * got.index)
    return where + "first_sample " + std::to_string(got.first_sample) + ", expected " +
           std::to_string(kChunk * got.index);
  if (got.first_sample >= total) return where + "beyond the trajectory";
  const std::size_t n = std::min(kChunk, total - got.first_sample);
  if (got.samples.size() != n)
    return where + std::to_string(got.samples.size()) + " samples, expected " + std::to_string(n);
  if (got.step != ref.step()) return where + "step " + std::to_string(got.step);
  if (got.plan_id != plan_id) return where + "plan_id '" + got.plan_id + "', expected '" + plan_id + "'";
  if (got.last != (got.first_sample + n == total)) return where + "last flag " + std::to_string(got.last);
  planner::TrajectorySample expected;
  for (std::size_t i = 0; i < n; ++i) {
    ref.sample(got.first_sample + i, expected);
    if (i == 0 && got.start_time != expected.time) return where + "start_time " + std::to_string(got.start_time);
    if (const std::string d = diff_sample(got.samples[i], expected); !d.empty())
      return where + "sample " + std::to_string(i) + ": " + d;
  }
  return {};
}

// The test's side of the bus: a stand-in plant (its status carrying sim_time), the
// supervisor's view of the planner's status, run control, and optionally a trajectory reader.
class Bench {
 public:
  Bench(Vendor vendor, int domain) : domain_(domain) {
    participant_ = dds::Participant::create(vendor, {domain, "planner-test"});
    plant_ = participant_->create_writer(dds::topics::node_status, dds::profiles::node_status());
    status_ = participant_->create_reader(dds::topics::node_status, dds::profiles::node_status());
    control_ = participant_->create_writer(dds::topics::run_control, dds::profiles::run_control());
  }

  void open_trajectory_reader() {
    trajectory_ = participant_->create_reader(dds::topics::trajectory, dds::profiles::trajectory());
  }
  dds::Reader<wire::TrajectoryChunk>& trajectory() { return *trajectory_; }

  // The plant "is at" sim_time, as its status says; sent again while waiting, as a plant does.
  void set_plant_time(double t) {
    plant_time_ = t;
    publish_plant_time();
  }
  void publish_plant_time() {
    if (!plant_time_) return;
    wire::NodeStatus s;
    s.node = "plant";
    s.role = wire::NodeRole::plant;
    s.state = wire::NodeState::running;
    s.sim_time = *plant_time_;
    s.samples = ++sequence_;
    plant_->write(s);
  }
  // A status of another run's plant, or of another role, that the planner must not follow.
  void publish_foreign_time(double t, wire::NodeRole role, const std::string& run_id) {
    wire::NodeStatus s;
    s.node = role == wire::NodeRole::plant ? "plant" : "other";
    s.role = role;
    s.state = wire::NodeState::running;
    s.sim_time = t;
    s.run_id = run_id;
    plant_->write(s);
  }

  // Latest status of the node named "planner" and every state it passed through.
  void poll_status() {
    wire::NodeStatus s;
    while (status_->take(s)) {
      if (s.node != "planner") continue;
      latest_ = s;
      if (states_.empty() || states_.back() != s.state) states_.push_back(s.state);
    }
  }
  bool wait_status(const std::function<bool(const wire::NodeStatus&)>& done, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll_status();
      if (latest_ && done(*latest_)) return true;
      publish_plant_time();
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  const std::optional<wire::NodeStatus>& latest() const { return latest_; }
  const std::vector<wire::NodeState>& states() const { return states_; }

  // Asks every node to shut down until the planner is gone; its exit code.
  std::optional<int> shut_down(supervisor::Subprocess& planner) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      wire::RunControl c;
      c.id = static_cast<std::uint64_t>(attempt + 1);
      c.command = wire::RunCommandKind::shutdown;
      control_->write(c);
      if (auto code = planner.wait(200ms)) return code;
    }
    return std::nullopt;
  }

  int domain() const { return domain_; }

 private:
  int domain_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::NodeStatus>> plant_;
  std::unique_ptr<dds::Reader<wire::NodeStatus>> status_;
  std::unique_ptr<dds::Writer<wire::RunControl>> control_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_;
  std::optional<double> plant_time_;
  std::uint64_t sequence_ = 0;
  std::optional<wire::NodeStatus> latest_;
  std::vector<wire::NodeState> states_;
};

struct Planner {
  std::string stderr_file;
  std::unique_ptr<supervisor::Subprocess> process;
  std::string log() const { return read_text(stderr_file); }
};

Planner start_planner(Vendor vendor, int domain, const std::vector<std::string>& args) {
  Planner p;
  p.stderr_file = (std::filesystem::path(::testing::TempDir()) / ("hil_planner_node_" + std::to_string(domain) + ".log"))
                      .string();
  std::filesystem::remove(p.stderr_file);
  std::vector<std::string> argv{HIL_PLANNER_EXE, "--dds", vendor_name(vendor), "--domain", std::to_string(domain)};
  argv.insert(argv.end(), args.begin(), args.end());
  supervisor::Subprocess::Options options;
  options.env = {"HIL_DOMAIN_ID=" + std::to_string(domain)};
  options.capture_stdout = false;
  options.stderr_file = p.stderr_file;
  p.process = std::make_unique<supervisor::Subprocess>(argv, options);
  return p;
}

bool is_state(const wire::NodeStatus& s, wire::NodeState state) { return s.state == state; }

// ---------------------------------------------------------------------------------------------

struct Case {
  Vendor planner;
  const char* robot;
  const char* program;
  double feed_override;
  double rotate_z_deg;
};

class PlannerAcrossVendors : public ::testing::TestWithParam<Case> {};

TEST_P(PlannerAcrossVendors, ChunksArriveInOrderAndEqualTheCoreStream) {
  const Case c = GetParam();
  const int domain = 2 + static_cast<int>(c.planner);
  const std::string program =
      write_program(std::string(c.robot) + "-" + std::to_string(domain) + ".gcode", c.program);
  auto ref = reference_stream(c.robot, program, c.feed_override, c.rotate_z_deg);
  const std::size_t total = ref->total_samples();
  const std::size_t chunks = (total + kChunk - 1) / kChunk;
  ASSERT_GT(ref->duration(), kHorizonS + 0.5) << "the program must outlast the horizon";

  Bench bench(other(c.planner), domain);
  bench.open_trajectory_reader();
  const std::string plan_id = std::string("test-") + c.robot;
  std::ostringstream feed, rotation;
  feed << c.feed_override;
  rotation << c.rotate_z_deg;
  Planner planner = start_planner(c.planner, domain,
                                  {"--robot", c.robot, "--program", program, "--feed-override", feed.str(),
                                   "--rotate-z", rotation.str(), "--plan-id", plan_id});

  ASSERT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::ready); }, 20s))
      << planner.log();
  EXPECT_DOUBLE_EQ(bench.latest()->sim_time, ref->duration());
  EXPECT_NE(bench.latest()->message.find(plan_id), std::string::npos) << bench.latest()->message;
  EXPECT_NE(bench.latest()->message.find(std::to_string(total) + " samples"), std::string::npos)
      << bench.latest()->message;
  EXPECT_EQ(bench.latest()->role, wire::NodeRole::planner);
  EXPECT_EQ(bench.latest()->vendor, vendor_name(c.planner));

  // Follow the plant: after each chunk the stand-in plant moves to that chunk's start.
  planner::TrajectoryChunk expected;
  ref->rewind();
  std::size_t received = 0;
  int last_flags = 0;
  const auto end = Clock::now() + 30s;
  while (received < chunks && Clock::now() < end) {
    wire::TrajectoryChunk got;
    if (!bench.trajectory().take(got)) {
      if (!bench.trajectory().wait(100ms)) bench.publish_plant_time();
      continue;
    }
    ASSERT_EQ(got.index, received) << "chunks out of order or missing";
    ASSERT_TRUE(ref->next_chunk(expected, kChunk));
    ASSERT_EQ(got.first_sample, expected.first_index);
    ASSERT_EQ(got.samples.size(), expected.samples.size());
    EXPECT_EQ(got.start_time, expected.start_time);
    EXPECT_EQ(got.step, expected.step);
    EXPECT_EQ(got.last, expected.last);
    EXPECT_EQ(got.plan_id, plan_id);
    for (std::size_t i = 0; i < got.samples.size(); ++i) {
      const std::string d = diff_sample(got.samples[i], expected.samples[i]);
      ASSERT_EQ(d, "") << "chunk " << got.index << " sample " << i;
    }
    last_flags += got.last ? 1 : 0;
    ++received;
    bench.set_plant_time(got.start_time);
  }
  ASSERT_EQ(received, chunks) << planner.log();
  EXPECT_EQ(last_flags, 1);
  // The plant reaches the end; nothing follows the last chunk.
  bench.set_plant_time(ref->duration());
  EXPECT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::done); }, 10s));
  EXPECT_EQ(bench.latest()->samples, total);
  std::this_thread::sleep_for(300ms);
  wire::TrajectoryChunk extra;
  EXPECT_FALSE(bench.trajectory().take(extra)) << "chunk " << extra.index << " after the last";
  EXPECT_EQ(bench.trajectory().status().requested_incompatible_qos, 0u);

  // STARTING → READY → RUNNING → DONE in that order; STARTING may precede discovery and RUNNING
  // may be skipped when one top-up reaches the end.
  const std::vector<wire::NodeState>& seen = bench.states();
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_LT(static_cast<int>(seen[i - 1]), static_cast<int>(seen[i])) << "state went back at " << i;
    EXPECT_NE(seen[i], wire::NodeState::failed);
  }
  EXPECT_NE(std::find(seen.begin(), seen.end(), wire::NodeState::ready), seen.end());
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), wire::NodeState::done);

  const auto code = bench.shut_down(*planner.process);
  ASSERT_TRUE(code.has_value()) << "planner did not exit on RUN_SHUTDOWN";
  EXPECT_EQ(*code, 0) << planner.log();
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(info.param.robot) + "_on_" + vendor_name(info.param.planner) + "_read_by_" +
         vendor_name(other(info.param.planner));
}

INSTANTIATE_TEST_SUITE_P(Vendors, PlannerAcrossVendors,
                         ::testing::Values(Case{Vendor::fastdds, "spider4", kSpiderProgram, 1.0, 0.0},
                                           Case{Vendor::cyclonedds, "arrow", kArrowProgram, 1.5, 90.0}),
                         case_name);

// ---------------------------------------------------------------------------------------------

class PlannerLateJoiner : public ::testing::TestWithParam<Vendor> {};

TEST_P(PlannerLateJoiner, GetsEveryChunkFromThePlantsTimeOn) {
  const Vendor vendor = GetParam();
  const int domain = 4 + static_cast<int>(vendor);
  const std::string program = write_program("late-" + std::to_string(domain) + ".gcode", kSpiderProgram);
  auto ref = reference_stream("spider4", program, 1.0, 0.0);
  const std::size_t total = ref->total_samples();
  const double period = ref->step();

  Bench bench(other(vendor), domain);
  Planner planner = start_planner(vendor, domain, {"--robot", "spider4", "--program", program, "--plan-id", "late"});
  ASSERT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::ready); }, 20s))
      << planner.log();

  // The plant runs on to 4 s: by then more chunks were published than the QoS keeps.
  const double plant_time = 4.0;
  const auto plant_k = static_cast<std::size_t>(std::llround(plant_time / period));
  const std::size_t published = allowed_samples(plant_k, period, total);
  ASSERT_LT(published, total);
  ASSERT_GT(published / kChunk, static_cast<std::size_t>(dds::profiles::trajectory().depth))
      << "the test must outrun the history depth";
  bench.set_plant_time(plant_time);
  ASSERT_TRUE(bench.wait_status([&](const auto& s) { return s.samples == published; }, 10s))
      << "published " << (bench.latest() ? bench.latest()->samples : 0) << " of the expected " << published;
  EXPECT_EQ(bench.latest()->state, wire::NodeState::running);

  // A controller joins now.
  bench.open_trajectory_reader();
  std::optional<std::uint32_t> first_index;
  std::uint32_t next_index = 0;
  int last_flags = 0;
  const auto end = Clock::now() + 30s;
  bool finished = false;
  double followed = plant_time;
  while (!finished && Clock::now() < end) {
    wire::TrajectoryChunk got;
    if (!bench.trajectory().take(got)) {
      if (!bench.trajectory().wait(100ms)) bench.publish_plant_time();
      continue;
    }
    if (!first_index) {
      first_index = got.index;
      next_index = got.index;
      // The chunk the plant is in must be among those it gets.
      ASSERT_LE(got.first_sample, plant_k)
          << "the late joiner missed the plant's current chunk (first chunk " << got.index
          << "); a Cyclone writer serves late joiners from its durability-service history, not its history";
    }
    ASSERT_EQ(got.index, next_index) << "gap after the late join";
    ASSERT_EQ(diff_chunk(got, *ref, "late"), "");
    ++next_index;
    last_flags += got.last ? 1 : 0;
    finished = got.last;
    // Once the history is through, the plant moves on to what the reader has.
    if (got.start_time > followed) {
      followed = got.start_time;
      bench.set_plant_time(followed);
    }
  }
  ASSERT_TRUE(finished) << "the last chunk did not arrive; " << planner.log();
  EXPECT_EQ(last_flags, 1);
  EXPECT_EQ(next_index, (total + kChunk - 1) / kChunk);
  // History holds the newest `depth` chunks: the join began that far back from the published end.
  const auto depth = static_cast<std::uint32_t>(dds::profiles::trajectory().depth);
  EXPECT_EQ(*first_index, published / kChunk - depth);
  RecordProperty("first_chunk_after_join", static_cast<int>(*first_index));

  const auto code = bench.shut_down(*planner.process);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << planner.log();
}

INSTANTIATE_TEST_SUITE_P(Vendors, PlannerLateJoiner, ::testing::Values(Vendor::fastdds, Vendor::cyclonedds),
                         [](const auto& info) { return "planner_on_" + vendor_name(info.param); });

// ---------------------------------------------------------------------------------------------

struct BoundCase {
  Vendor planner;
  const char* robot;
  const char* program;
};

class PlannerStreamingBound : public ::testing::TestWithParam<BoundCase> {};

// Counts what arrives until `expected` chunks did, then that nothing more comes for 0.6 s (the
// planner looks at the plant every 2 ms).
std::size_t receive_until_quiet(dds::Reader<wire::TrajectoryChunk>& reader, std::size_t expected,
                                std::size_t& count, bool& saw_last, std::string* plan_id = nullptr) {
  const auto end = Clock::now() + 8s;
  while (count < expected && Clock::now() < end) {
    wire::TrajectoryChunk got;
    if (reader.take(got)) {
      EXPECT_EQ(got.index, count);
      if (plan_id != nullptr) *plan_id = got.plan_id;
      saw_last |= got.last;
      ++count;
    } else {
      reader.wait(100ms);
    }
  }
  const auto quiet_end = Clock::now() + 600ms;
  while (Clock::now() < quiet_end) {
    wire::TrajectoryChunk got;
    if (reader.take(got)) {
      saw_last |= got.last;
      ++count;
    } else {
      reader.wait(50ms);
    }
  }
  return count;
}

TEST_P(PlannerStreamingBound, PublishesNoMoreThanItsHorizon) {
  const BoundCase c = GetParam();
  const int domain = 6 + static_cast<int>(c.planner);
  const std::string program =
      write_program(std::string("bound-") + c.robot + "-" + std::to_string(domain) + ".gcode", c.program);
  auto ref = reference_stream(c.robot, program, 1.0, 0.0);
  const std::size_t total = ref->total_samples();
  const double period = ref->step();

  Bench bench(other(c.planner), domain);
  bench.open_trajectory_reader();
  Planner planner = start_planner(c.planner, domain, {"--robot", c.robot, "--program", program});
  ASSERT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::ready); }, 20s))
      << planner.log();

  // No plant at all: exactly the horizon (2 s = 5,000 SPIDER4 / 10,000 ARROW samples).
  const std::size_t at_start = allowed_samples(0, period, total);
  ASSERT_LT(at_start, total);
  std::size_t count = 0;
  bool saw_last = false;
  std::string plan_id;
  EXPECT_EQ(receive_until_quiet(bench.trajectory(), at_start / kChunk, count, saw_last, &plan_id), at_start / kChunk);
  EXPECT_FALSE(saw_last);
  // Default id: <program stem>-<robot>-<16 hex digits of the program and options' hash>.
  const std::string stem = std::filesystem::path(program).stem().string() + "-" + c.robot + "-";
  EXPECT_EQ(plan_id.rfind(stem, 0), 0u) << plan_id;
  EXPECT_EQ(plan_id.size(), stem.size() + 16) << plan_id;
  EXPECT_NE(bench.latest()->message.find(plan_id), std::string::npos) << bench.latest()->message;
  bench.poll_status();
  EXPECT_EQ(bench.latest()->samples, at_start);
  EXPECT_EQ(bench.latest()->state, wire::NodeState::ready);

  // Another run's plant on the domain, or a node of another role, does not move it.
  bench.publish_foreign_time(1.5, wire::NodeRole::plant, "another-run");
  bench.publish_foreign_time(1.5, wire::NodeRole::controller, "");
  EXPECT_EQ(receive_until_quiet(bench.trajectory(), at_start / kChunk, count, saw_last), at_start / kChunk);
  bench.poll_status();
  EXPECT_EQ(bench.latest()->state, wire::NodeState::ready);

  // The plant stands at 0.5 s: the horizon moves with it, and no further.
  const double plant_time = 0.5;
  const std::size_t at_half = allowed_samples(static_cast<std::size_t>(std::llround(plant_time / period)), period, total);
  ASSERT_LT(at_half, total);
  bench.set_plant_time(plant_time);
  ASSERT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::running); }, 10s));
  EXPECT_EQ(receive_until_quiet(bench.trajectory(), at_half / kChunk, count, saw_last), at_half / kChunk);
  EXPECT_FALSE(saw_last);
  bench.poll_status();
  EXPECT_EQ(bench.latest()->samples, at_half);
  EXPECT_DOUBLE_EQ(bench.latest()->sim_time, plant_time);
  RecordProperty("chunks_at_start", static_cast<int>(at_start / kChunk));
  RecordProperty("chunks_at_half_second", static_cast<int>(at_half / kChunk));

  // SIGTERM ends it cleanly as well.
  planner.process->signal(SIGTERM);
  const auto code = planner.process->wait(10s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << planner.log();
}

INSTANTIATE_TEST_SUITE_P(Vendors, PlannerStreamingBound,
                         ::testing::Values(BoundCase{Vendor::fastdds, "arrow", kArrowProgram},
                                           BoundCase{Vendor::cyclonedds, "spider4", kSpiderProgram}),
                         [](const auto& info) {
                           return std::string(info.param.robot) + "_on_" + vendor_name(info.param.planner);
                         });

// ---------------------------------------------------------------------------------------------

struct BadCase {
  Vendor planner;
  const char* name;
  const char* program;
  const char* expected;  // in the FAILED message and on stderr, after the file name
};

class PlannerRefusal : public ::testing::TestWithParam<BadCase> {};

TEST_P(PlannerRefusal, PublishesFailedNamingTheLineAndExitsWithTwo) {
  const BadCase c = GetParam();
  const int domain = 8 + static_cast<int>(c.planner);
  const std::string file = std::string(c.name) + ".gcode";
  const std::string program = write_program(file, c.program);

  Bench bench(other(c.planner), domain);
  bench.open_trajectory_reader();
  // A long linger, so that slow discovery on a loaded machine cannot hide FAILED; the supervisor's
  // RUN_SHUTDOWN ends it early.
  Planner planner = start_planner(c.planner, domain,
                                  {"--robot", "spider4", "--program", program, "--failure-linger", "15"});
  ASSERT_TRUE(bench.wait_status([](const auto& s) { return is_state(s, wire::NodeState::failed); }, 14s))
      << planner.log();
  const std::string needle = file + c.expected;
  EXPECT_NE(bench.latest()->message.find(needle), std::string::npos) << bench.latest()->message;

  const auto code = bench.shut_down(*planner.process);
  ASSERT_TRUE(code.has_value()) << "the planner did not exit";
  EXPECT_EQ(*code, 2);
  EXPECT_NE(planner.log().find(needle), std::string::npos) << planner.log();
  wire::TrajectoryChunk chunk;
  EXPECT_FALSE(bench.trajectory().take(chunk)) << "a refused program streamed chunk " << chunk.index;
}

INSTANTIATE_TEST_SUITE_P(
    Programs, PlannerRefusal,
    ::testing::Values(
        // x = 0.25 m is past SPIDER4's ±0.20 m plate box: the line that leaves is named.
        BadCase{Vendor::fastdds, "leaves_workspace",
                "G21 G90\nG1 X40 F2400\nG1 Y40\nG1 X250\nG1 X0 Y0\nM2\n", ":4: at t = "},
        // An unsupported word: line and column.
        BadCase{Vendor::cyclonedds, "bad_word", "G21 G90\nG1 X10 F600\nG1 X20 Q5\nM2\n", ":3:8: 'Q5'"}),
    [](const auto& info) { return std::string(info.param.name) + "_on_" + vendor_name(info.param.planner); });

}  // namespace
}  // namespace hil::test
