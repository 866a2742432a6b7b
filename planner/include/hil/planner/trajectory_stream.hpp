#pragma once
// The plan mapped onto a robot and streamed in chunks.
//
// Placement (stated): program point p_prog maps to the tool position
//   p_robot = origin + rotation · p_prog,
// default origin = the tool position of the robot's home pose (the workspace centre), default
// rotation = identity (program X, Y, Z along the robot's base axes), default tool angles = the
// home pose's two orientation coordinates (ARROW θz, θx; SPIDER4 φ, ψ), held for the whole program.
// The pose is Robot::pose_for_tool(p_robot, angles); with the angles fixed it moves with the tool
// (checked when the stream is built), so ẋ = (ṗ, 0), ẍ = (p̈, 0); then q from the IKM and
// q̇ = J ẋ, q̈ = J ẍ + J̇ ẋ (hil::robots::actuator_motion).
//
// Before a single chunk is produced, every sample of the whole trajectory is checked against the
// workspace (Robot::workspace_violation) and the actuator limits (inverse dynamics with no tool
// wrench, |Γ_i| ≤ (1 - force_margin) · force_limit_i); the first violation throws PlanError naming
// the G-code line. Samples are then regenerated lazily, chunk by chunk.

#include "hil/planner/plan.hpp"
#include "hil/robots/robot.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <vector>

namespace hil::planner {

struct Placement {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();        // m, robot base frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // program axes in the base frame
  Eigen::Vector2d tool_angles = Eigen::Vector2d::Zero();   // rad
};

// Program origin at the home tool position, axes aligned, home orientation.
[[nodiscard]] Placement default_placement(const hil::robots::Robot& robot);

struct StreamOptions {
  double force_margin = 0.2;  // share of each actuator's limit kept for the feedback
};

struct TrajectorySample {
  std::size_t index = 0;
  double time = 0.0;
  int line = 0;        // G-code line
  bool rapid = false;
  bool cutting = false;
  Eigen::Vector3d tool_position = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector3d tool_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d tool_acceleration = Eigen::Vector3d::Zero();
  hil::robots::PoseVector x, xd, xdd;
  hil::robots::ActuatorVector q, qd, qdd;
};

struct TrajectoryChunk {
  std::size_t first_index = 0;  // index of samples[0] in the whole trajectory
  double start_time = 0.0;      // s
  double step = 0.0;            // s, the robot's period
  std::vector<TrajectorySample> samples;
  bool last = false;
};

class TrajectoryStream {
 public:
  // Validates the plan against the robot (throws PlanError naming the line) before returning.
  TrajectoryStream(std::shared_ptr<const Plan> plan, std::shared_ptr<const hil::robots::Robot> robot,
                   const Placement& placement, const StreamOptions& options = {});

  [[nodiscard]] std::size_t total_samples() const { return sampler_.size(); }
  [[nodiscard]] double duration() const { return sampler_.plan().duration(); }
  [[nodiscard]] double step() const { return sampler_.plan().period(); }
  [[nodiscard]] std::size_t next_index() const { return next_; }
  [[nodiscard]] const Plan& plan() const { return sampler_.plan(); }
  // Largest |Γ_i| / force_limit_i met during validation.
  [[nodiscard]] double peak_force_ratio() const { return peak_force_ratio_; }

  // Fills `out` with up to max_samples (> 0) further samples; false once everything was given.
  // Reuses out.samples' storage: after the first chunk of a given size it does not allocate.
  bool next_chunk(TrajectoryChunk& out, std::size_t max_samples);
  void rewind() { next_ = 0; }
  // Sample k of the whole trajectory.
  void sample(std::size_t k, TrajectorySample& out);

 private:
  void validate();

  PathSampler sampler_;
  std::shared_ptr<const hil::robots::Robot> robot_;
  Placement placement_;
  StreamOptions options_;
  std::size_t next_ = 0;
  double peak_force_ratio_ = 0.0;
  PathSample scratch_;
};

}  // namespace hil::planner
