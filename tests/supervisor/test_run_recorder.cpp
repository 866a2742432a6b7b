// What a run records must not depend on the order in which the plan's chunks and the plant's
// records arrive: the supervisor reads them on two topics from two processes, and a loaded
// machine delivers them in either order (issue 13: one lockstep run of the two-host test gave
// another RMSE under load). The same records, fed chunk-first and record-first, give the same
// summary and the same signals.csv, byte for byte.

#include "hil/robots/robot.hpp"
#include "hil/supervisor/run_recorder.hpp"
#include "hil/supervisor/scenario.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hil::supervisor {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kSamples = 400;
constexpr int kChunk = 50;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Records {
  std::vector<wire::TrajectoryChunk> chunks;
  std::vector<wire::PlantTruth> truths;
};

// A plan around SPIDER4's home and a plant that follows it with a small, varying error.
Records make_records(const robots::Robot& robot, double step) {
  Records r;
  const auto& info = robot.info();
  for (int c = 0; c < kSamples / kChunk; ++c) {
    wire::TrajectoryChunk chunk;
    chunk.index = static_cast<std::uint32_t>(c);
    chunk.step = step;
    chunk.start_time = c * kChunk * step;
    chunk.first_sample = static_cast<std::uint64_t>(c * kChunk);
    chunk.last = c == kSamples / kChunk - 1;
    chunk.plan_id = "test";
    for (int i = 0; i < kChunk; ++i) {
      const int k = c * kChunk + i;
      wire::TrajectorySample s;
      robots::PoseVector x = info.home;
      x[0] += 0.01 * std::sin(0.01 * k);
      robots::ActuatorVector q;
      robot.inverse_kinematics(x, q);
      s.pose = x;
      s.pose_velocity = robots::PoseVector::Zero(info.dof);
      s.pose_acceleration = robots::PoseVector::Zero(info.dof);
      s.q = q;
      s.qd = robots::ActuatorVector::Zero(info.actuators);
      s.qdd = s.qd;
      chunk.samples.push_back(s);
    }
    r.chunks.push_back(chunk);
  }
  for (int k = 0; k < kSamples; ++k) {
    const auto& d = r.chunks[static_cast<std::size_t>(k / kChunk)].samples[static_cast<std::size_t>(k % kChunk)];
    wire::PlantTruth t;
    t.sequence_number = static_cast<std::uint64_t>(k);
    t.sim_time = k * step;
    robots::PoseVector x = d.pose;
    x[1] += 2e-5 * std::cos(0.037 * k);
    robots::ActuatorVector q;
    robot.inverse_kinematics(x, q);
    t.pose = x;
    t.pose_velocity = robots::PoseVector::Zero(info.dof);
    t.pose_acceleration = t.pose_velocity;
    t.joint_positions = q;
    t.encoder_positions = q;
    t.joint_velocities = robots::ActuatorVector::Zero(info.actuators);
    t.applied_command = robots::ActuatorVector::Constant(info.actuators, 100.0 + k);
    t.applied_owner = "ctl-main";
    r.truths.push_back(t);
  }
  return r;
}

json record_run(const Scenario& scenario, const Records& r, bool records_first, const fs::path& out) {
  fs::create_directories(out);
  RunRecorder recorder(scenario, out.string());
  recorder.add_chunk(r.chunks.front());  // a run starts once a trajectory is known
  recorder.start(kSamples * r.chunks.front().step);
  for (std::size_t c = 0; c < r.chunks.size(); ++c) {
    // Chunk c before its records (a quiet machine) or after them (the planner's writer late).
    if (c > 0 && !records_first) recorder.add_chunk(r.chunks[c]);
    for (int i = 0; i < kChunk; ++i) recorder.record(r.truths[c * kChunk + static_cast<std::size_t>(i)]);
    if (c > 0 && records_first) recorder.add_chunk(r.chunks[c]);
  }
  RunFacts facts;
  facts.run_id = "test";
  recorder.finish(true, "", facts);
  return json::parse(slurp(out / "summary.json"));
}

TEST(RunRecorder, TheRecordDoesNotDependOnWhetherTheChunkOrThePlantsRecordComesFirst) {
  const Scenario scenario = load_scenario(std::string(HIL_SOURCE_DIR) + "/tests/supervisor/scenarios/tools-spider4-rise.yaml");
  const auto robot = robots::make_robot("spider4");
  const Records r = make_records(*robot, robot->info().period_s);
  const fs::path root = fs::temp_directory_path() / ("hil-run-recorder-" + std::to_string(::getpid()));
  fs::remove_all(root);
  const json quiet = record_run(scenario, r, false, root / "quiet");
  const json loaded = record_run(scenario, r, true, root / "loaded");
  EXPECT_EQ(quiet.at("samples"), kSamples);
  EXPECT_EQ(quiet.at("samples_without_desired"), 0);
  EXPECT_EQ(loaded.at("samples_without_desired"), 0);
  EXPECT_GT(quiet.at("rmse_cartesian_m").get<double>(), 1e-6);
  for (const char* key : {"samples", "rmse_cartesian_m", "rmse_joint", "mse_cartesian_m", "max_cartesian_error_m",
                          "measured_from_encoders"}) {
    EXPECT_EQ(loaded.at(key), quiet.at(key)) << key;
  }
  EXPECT_EQ(slurp(root / "loaded" / "signals.csv"), slurp(root / "quiet" / "signals.csv"));
  fs::remove_all(root);
}

// A real-time plant that fell behind its schedule longer than verdict.max_plant_stall_ms degrades
// the run, with the time and size of the stall; the same stall under a wider threshold does not.
TEST(RunRecorder, APlantStallLongerThanTheVerdictAllowsDegradesTheRun) {
  Scenario scenario = load_scenario(std::string(HIL_SOURCE_DIR) + "/tests/supervisor/scenarios/tools-spider4-rise.yaml");
  const auto robot = robots::make_robot("spider4");
  const double step = robot->info().period_s;
  Records r = make_records(*robot, step);
  for (auto& t : r.truths) t.tick_lateness_us = 40.0 + static_cast<double>(t.sequence_number % 7);
  r.truths[200].tick_lateness_us = 40'000.0;  // 40 ms behind: a stalled plant
  const fs::path root = fs::temp_directory_path() / ("hil-run-recorder-stall-" + std::to_string(::getpid()));
  fs::remove_all(root);

  const json stalled = record_run(scenario, r, false, root / "stalled");
  EXPECT_FALSE(stalled.at("ok").get<bool>());
  EXPECT_EQ(stalled.at("outcome"), "degraded");
  const json& tick = stalled.at("plant_tick_lateness_us");
  EXPECT_EQ(tick.at("max"), 40'000.0);
  EXPECT_EQ(tick.at("worst_at_s"), 200 * step);
  EXPECT_EQ(tick.at("samples"), kSamples);
  EXPECT_NEAR(tick.at("p50").get<double>(), 43.0, 0.1);
  const json& reasons = stalled.at("verdict").at("reasons");
  ASSERT_EQ(reasons.size(), 1U) << reasons;
  EXPECT_NE(reasons[0].get<std::string>().find("the plant's loop fell 40.0 ms behind real time at t=0.080 s, over "
                                                "verdict.max_plant_stall_ms 25.0 ms"),
            std::string::npos)
      << reasons;

  scenario.verdict.max_plant_stall_ms = 50.0;
  const json wider = record_run(scenario, r, false, root / "wider");
  EXPECT_TRUE(wider.at("ok").get<bool>()) << wider.at("verdict");

  // In lockstep the plant keeps no schedule: no figure, no reason.
  for (auto& t : r.truths) t.flags |= wire::kFlagLockstep;
  scenario.verdict.max_plant_stall_ms = 25.0;
  const json lockstep = record_run(scenario, r, false, root / "lockstep");
  EXPECT_TRUE(lockstep.at("plant_tick_lateness_us").is_null());
  EXPECT_TRUE(lockstep.at("ok").get<bool>()) << lockstep.at("verdict");
  fs::remove_all(root);
}

}  // namespace
}  // namespace hil::supervisor
