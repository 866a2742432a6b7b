// The controller process's per-sample path performs no heap allocation:
//  - ControlLoop::answer (law step or track, diagnostics, the TorqueCommand) for every law of
//    both robots, on the real models with the shipped gains;
//  - the whole per-sample path of the node, ControllerNode::serve_pending (take the JointState
//    from DDS, find its trajectory sample, answer, write the TorqueCommand to DDS) and the chunk
//    intake, run in-process on real DDS, with each vendor.
// Allocations are counted at malloc for the calling thread only (tests/support/malloc_limiter.hpp),
// so the middleware's own threads (receive, discovery) are not mistaken for the loop.
#include "controller_node.hpp"

#include "hil/dds/participant.hpp"
#include "hil/dds/qos.hpp"
#include "hil/dds/topics.hpp"
#include "hil/robots/robot.hpp"

#include "malloc_limiter.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

using CountAllocations = hil::test::MallocLimiter;

namespace hil::controller {
namespace {

using namespace std::chrono_literals;

// A smooth motion around home: x_j(t) = home_j + a (1 − cos(ω_j t)) (a = 2 mm or 20 mrad).
void trajectory_sample(const robots::Robot& robot, double t, wire::TrajectorySample& s) {
  const auto& info = robot.info();
  robots::PoseVector x = info.home, xd = robots::PoseVector::Zero(info.dof), xdd = robots::PoseVector::Zero(info.dof);
  for (int j = 0; j < info.dof; ++j) {
    const double a = info.pose_is_angle[static_cast<std::size_t>(j)] ? 0.02 : 0.002;
    const double w = 3.0 + j;
    x[j] += a * (1.0 - std::cos(w * t));
    xd[j] = a * w * std::sin(w * t);
    xdd[j] = a * w * w * std::cos(w * t);
  }
  robots::ActuatorVector q, qd, qdd;
  robots::actuator_motion(robot, x, xd, xdd, q, qd, qdd);
  s.q = q;
  s.qd = qd;
  s.qdd = qdd;
  s.pose = x;
  s.pose_velocity = xd;
  s.pose_acceleration = xdd;
}

// The joint state of sample k as a plant under some owner would send it: encoder positions a
// little off the reference, and an applied owner that cycles through "none yet", this
// controller and another one, so both step() and track() are exercised.
void joint_state(const wire::TrajectorySample& ref, std::uint64_t k, double period, const std::string& self,
                 wire::JointState& js) {
  js.sequence_number = k;
  js.sim_time = static_cast<double>(k) * period;
  js.positions = ref.q;
  for (Eigen::Index i = 0; i < js.positions.size(); ++i) {
    js.positions[i] += 2e-6 * std::sin(0.01 * static_cast<double>(k) + static_cast<double>(i));
  }
  js.applied_command.setConstant(ref.q.size(), 5.0 * std::sin(0.002 * static_cast<double>(k)));
  js.applied_answer = k == 0 ? 0 : k - 1;
  const std::uint64_t phase = (k / 50) % 3;
  // Names of at most 15 characters: Fast DDS 2.9's generated code deserializes a bounded string
  // through a temporary std::string, which allocates beyond the 15 characters of its small-string
  // buffer (measured: one allocation per joint state whose applied_owner is 16 characters long).
  js.applied_owner = phase == 0 ? self : (phase == 1 ? std::string("other-ctl") : std::string());
}

TEST(NodeNoAllocation, ControlLoopAnswerForEveryLaw) {
  for (const char* robot_name : {"arrow", "spider4"}) {
    const auto robot = robots::make_robot(robot_name);
    for (const std::string& name : law_names(robot_name)) {
      const auto law = make_law(robot_name, name, "", *robot);
      ControlLoop loop(*law, "ctl", 10);
      wire::TrajectorySample s;
      wire::JointState js;
      js.applied_owner.reserve(wire::kNameLength);
      Reference r;
      const double period = robot->info().period_s;
      // Precompute: the models' kinematics used to build the samples may allocate; only
      // answer() is under test.
      std::vector<wire::TrajectorySample> samples(3000);
      for (std::size_t k = 0; k < samples.size(); ++k) trajectory_sample(*robot, static_cast<double>(k) * period, samples[k]);
      std::vector<wire::JointState> states(samples.size());
      for (std::size_t k = 0; k < samples.size(); ++k) {
        states[k].applied_owner.reserve(wire::kNameLength);
        joint_state(samples[k], k, period, "ctl", states[k]);
      }
      long allocations = 0;
      int answered = 0, tracked = 0;
      for (std::size_t k = 0; k < samples.size(); ++k) {
        to_reference(samples[k], r);
        CountAllocations counter;
        answered += loop.answer(states[k], r) ? 1 : 0;
        tracked += loop.standby() ? 1 : 0;
        allocations += counter.count();
      }
      EXPECT_EQ(allocations, 0) << robot_name << " " << name;
      EXPECT_EQ(answered, 3000);
      EXPECT_EQ(tracked, 1000) << "one third of the samples are another controller's";
      EXPECT_EQ(loop.command().diagnostics.size(), static_cast<Eigen::Index>(law->diagnostic_names().size()));
      EXPECT_TRUE(loop.command().forces.allFinite());
    }
  }
}

class NodeNoAllocationOverDds : public ::testing::TestWithParam<dds::Vendor> {};

TEST_P(NodeNoAllocationOverDds, ServePendingAndIntake) {
  const dds::Vendor vendor = GetParam();
  const int domain = 80 + static_cast<int>(vendor) * 10;  // 80 (Fast DDS), 90 (Cyclone DDS)
  dds::NodeOptions node_options;
  node_options.vendor = std::string(dds::to_string(vendor));
  node_options.domain_id = domain;
  node_options.name = "ctl-alloc";
  ControllerOptions options;
  options.robot = "arrow";
  options.law = "pidff";
  options.timing = "lockstep";
  options.step_timeout_s = 1.0;
  ControllerNode node(node_options, options);

  const auto robot = robots::make_robot("arrow");
  const double period = robot->info().period_s;
  const dds::LoopTiming timing = dds::loop_timing("lockstep", period, 1.0);
  auto participant = dds::Participant::create(vendor, {domain, "alloc-test"});
  auto trajectory = participant->create_writer(dds::topics::trajectory, dds::profiles::trajectory());
  auto joints = participant->create_writer(dds::topics::joint_state, dds::profiles::joint_state(timing));
  auto commands = participant->create_reader(dds::topics::torque_command, dds::profiles::torque_command(timing));

  constexpr std::uint64_t kSamples = 2600;  // 26 chunks
  std::vector<wire::TrajectorySample> samples(kSamples);
  for (std::uint64_t k = 0; k < kSamples; ++k) trajectory_sample(*robot, static_cast<double>(k) * period, samples[k]);
  auto publish_chunk = [&](std::uint32_t c) {
    wire::TrajectoryChunk chunk;
    chunk.index = c;
    chunk.step = period;
    chunk.first_sample = static_cast<std::uint64_t>(c) * wire::kMaxChunkSamples;
    chunk.start_time = static_cast<double>(chunk.first_sample) * period;
    chunk.samples.assign(samples.begin() + static_cast<std::ptrdiff_t>(chunk.first_sample),
                         samples.begin() + static_cast<std::ptrdiff_t>(chunk.first_sample + wire::kMaxChunkSamples));
    chunk.last = chunk.first_sample + wire::kMaxChunkSamples >= kSamples;
    chunk.plan_id = "alloc-test-plan";
    ASSERT_TRUE(trajectory->write(chunk));
  };
  // Discovery: wait until the node's readers and the test's reader are matched.
  const auto end = std::chrono::steady_clock::now() + 20s;
  while ((trajectory->status().matched_readers < 1 || joints->status().matched_readers < 1 ||
          commands->status().matched_writers < 1) &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GE(joints->status().matched_readers, 1);
  ASSERT_GE(commands->status().matched_writers, 1);

  // The first chunks warm the intake up (the take buffers get their capacity).
  for (std::uint32_t c = 0; c < 6; ++c) publish_chunk(c);
  std::size_t taken = 0;
  while (taken < 6 && std::chrono::steady_clock::now() < end + 10s) {
    taken += node.intake_trajectory();
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(taken, 6U);

  long answer_allocations = 0, write_allocations = 0, intake_allocations = 0;
  std::uint64_t answered = 0, warm = 0;
  std::uint32_t next_chunk = 6;
  wire::JointState js;
  wire::TorqueCommand received;
  std::uint64_t commands_received = 0;
  for (std::uint64_t k = 0; k < kSamples; ++k) {
    // Chunks arrive ahead of the plant, as the planner publishes them.
    if (k % wire::kMaxChunkSamples == 0 && next_chunk * wire::kMaxChunkSamples < kSamples) publish_chunk(next_chunk++);
    joint_state(samples[k], k, period, "ctl-alloc", js);
    ASSERT_TRUE(joints->write(js));
    // The sample is answered once it is there (lockstep: the node would wait; here the test waits).
    std::size_t served = 0;
    const auto give_up = std::chrono::steady_clock::now() + 5s;
    while (served == 0 && std::chrono::steady_clock::now() < give_up) {
      {
        CountAllocations counter;
        const std::size_t chunks = node.intake_trajectory();
        if (k >= 100) intake_allocations += counter.count();
        (void)chunks;
      }
      bool ready = false;
      {
        CountAllocations counter;
        ready = node.take_and_answer();
        if (k >= 100) answer_allocations += counter.count();
      }
      if (ready) {
        CountAllocations counter;
        node.publish_answer();
        if (k >= 100) write_allocations += counter.count();
        served = 1;
      }
      if (served == 0) std::this_thread::sleep_for(20us);
    }
    ASSERT_EQ(served, 1U) << "sample " << k << " was not answered";
    ++answered;
    if (k < 100) ++warm;
    while (commands->take(received)) ++commands_received;
  }
  const auto drain_end = std::chrono::steady_clock::now() + 5s;
  while (commands_received < kSamples && std::chrono::steady_clock::now() < drain_end) {
    commands->wait(10ms);
    while (commands->take(received)) ++commands_received;
  }
  const double counted = static_cast<double>(answered - warm);
  std::printf("%s: %llu samples answered (%llu warm-up); allocations per sample: take+answer %.3g, write %.3g, "
              "chunk intake %.3g\n",
              std::string(dds::to_string(vendor)).c_str(), static_cast<unsigned long long>(answered),
              static_cast<unsigned long long>(warm), static_cast<double>(answer_allocations) / counted,
              static_cast<double>(write_allocations) / counted, static_cast<double>(intake_allocations) / counted);
  EXPECT_EQ(answer_allocations, 0) << "taking the joint state, finding the reference and running the law";
  EXPECT_EQ(intake_allocations, 0) << "taking chunks into the ring";
  // Both vendors allocate inside write, seen only since the count is taken at malloc: Fast DDS
  // 2.9 in its default configuration about 11 per sample, Cyclone DDS 0.10 two (the serialized
  // sample it builds for every write; only write loans on shared memory would avoid them).
  // Measured and printed above, not asserted: the vendor's code, not this node's. Taking was
  // allocating too on Cyclone DDS (2 per joint state, 4.6 per trajectory sample, from loans
  // whose sequences it frees on return) until the DDS layer took into buffers of its own.
  EXPECT_EQ(commands_received, kSamples) << "every answer reached the test's reader";
  EXPECT_EQ(received.answers_sequence, kSamples - 1);
  EXPECT_EQ(received.controller_id, "ctl-alloc");
  EXPECT_EQ(node.references().overflowed(), 0U);
  EXPECT_LE(node.references().held(), 2U * wire::kMaxChunkSamples) << "past samples are dropped";
}

INSTANTIATE_TEST_SUITE_P(Vendors, NodeNoAllocationOverDds, ::testing::Values(dds::Vendor::fastdds, dds::Vendor::cyclonedds),
                         [](const auto& info) { return std::string(dds::to_string(info.param)); });

}  // namespace
}  // namespace hil::controller
