#include "hil/planner/trajectory_stream.hpp"

#include <Eigen/LU>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hil::planner {

using hil::robots::ActuatorVector;
using hil::robots::PoseVector;

Placement default_placement(const hil::robots::Robot& robot) {
  const auto& info = robot.info();
  if (info.home.size() < 5) throw std::invalid_argument("placement: robot '" + info.name + "' has no 5-dof home pose");
  Placement p;
  p.origin = robot.tool_position(info.home);
  p.tool_angles = Eigen::Vector2d(info.home[3], info.home[4]);
  return p;
}

TrajectoryStream::TrajectoryStream(std::shared_ptr<const Plan> plan, std::shared_ptr<const hil::robots::Robot> robot,
                                   const Placement& placement, const StreamOptions& options)
    : sampler_(std::move(plan)), robot_(std::move(robot)), placement_(placement), options_(options) {
  if (!robot_) throw std::invalid_argument("trajectory stream: expected a robot");
  const auto& info = robot_->info();
  if (std::abs(sampler_.plan().period() - info.period_s) > 1e-12) {
    std::ostringstream os;
    os << "trajectory stream: plan resampled at " << sampler_.plan().period() << " s, robot '" << info.name
       << "' runs at " << info.period_s << " s";
    throw std::invalid_argument(os.str());
  }
  if (!(options_.force_margin >= 0.0 && options_.force_margin < 1.0))
    throw std::invalid_argument("trajectory stream: force_margin must be in [0, 1)");
  if (!placement_.rotation.allFinite() ||
      !(placement_.rotation.transpose() * placement_.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      placement_.rotation.determinant() < 0.0) {
    throw std::invalid_argument("trajectory stream: placement rotation must be a proper rotation matrix");
  }
  // ẋ = (ṗ, 0) needs the pose to translate with the tool while the angles are held.
  PoseVector x0, x1;
  robot_->pose_for_tool(placement_.origin, placement_.tool_angles, x0);
  for (int i = 0; i < 3; ++i) {
    robot_->pose_for_tool(placement_.origin + 1e-3 * Eigen::Vector3d::Unit(i), placement_.tool_angles, x1);
    PoseVector expected = x0;
    expected[i] += 1e-3;
    if (!(x1 - expected).isZero(1e-9))
      throw std::invalid_argument("trajectory stream: robot '" + info.name +
                                  "': pose_for_tool does not translate with the tool at fixed angles");
  }
  validate();
  spdlog::info("planner: {} on {}: {} segments, {:.3f} m of path, {:.3f} s, {} samples at {} ms, peak force {:.0f} % of limit",
               sampler_.plan().source(), info.name, sampler_.plan().segments().size(), sampler_.plan().path_length(),
               duration(), total_samples(), info.period_s * 1e3, 100.0 * peak_force_ratio_);
}

void TrajectoryStream::sample(std::size_t k, TrajectorySample& out) {
  sampler_.sample(k, scratch_);
  out.index = k;
  out.time = scratch_.time;
  out.line = scratch_.line;
  out.rapid = scratch_.rapid;
  out.cutting = scratch_.cutting;
  const Eigen::Matrix3d& R = placement_.rotation;
  out.tool_position = placement_.origin + R * scratch_.position;
  out.tool_velocity = R * scratch_.velocity;
  out.tool_acceleration = R * scratch_.acceleration;
  robot_->pose_for_tool(out.tool_position, placement_.tool_angles, out.x);
  const int dof = robot_->info().dof;
  out.xd.setZero(dof);
  out.xdd.setZero(dof);
  out.xd.head<3>() = out.tool_velocity;
  out.xdd.head<3>() = out.tool_acceleration;
  hil::robots::actuator_motion(*robot_, out.x, out.xd, out.xdd, out.q, out.qd, out.qdd);
}

void TrajectoryStream::validate() {
  const auto& info = robot_->info();
  const std::string& file = sampler_.plan().source();
  TrajectorySample s;
  ActuatorVector force;
  PoseVector no_wrench = PoseVector::Zero(info.dof);
  const std::size_t n = total_samples();
  for (std::size_t k = 0; k < n; ++k) {
    sample(k, s);
    if (const std::string why = robot_->workspace_violation(s.x); !why.empty()) {
      std::ostringstream os;
      os << "at t = " << s.time << " s the tool (" << s.tool_position.transpose() << ") m leaves the workspace: " << why;
      throw PlanError(file, s.line, os.str());
    }
    if (!s.q.allFinite() || !s.qd.allFinite() || !s.qdd.allFinite()) {
      std::ostringstream os;
      os << "at t = " << s.time << " s the inverse kinematics has no solution for pose " << s.x.transpose();
      throw PlanError(file, s.line, os.str());
    }
    hil::robots::inverse_dynamics(*robot_, s.x, s.xd, s.xdd, no_wrench, force);
    for (int i = 0; i < info.actuators; ++i) {
      const double limit = info.force_limit[i];
      const double ratio = std::abs(force[i]) / limit;
      peak_force_ratio_ = std::max(peak_force_ratio_, ratio);
      if (!std::isfinite(force[i]) || ratio > 1.0 - options_.force_margin) {
        std::ostringstream os;
        os << "at t = " << s.time << " s actuator " << info.actuator_names[static_cast<std::size_t>(i)] << " needs "
           << force[i] << (info.actuator_is_angle[static_cast<std::size_t>(i)] ? " N·m" : " N") << ", above "
           << (1.0 - options_.force_margin) * 100.0 << " % of its limit " << limit;
        throw PlanError(file, s.line, os.str());
      }
    }
  }
}

bool TrajectoryStream::next_chunk(TrajectoryChunk& out, std::size_t max_samples) {
  const std::size_t n = total_samples();
  if (next_ >= n || max_samples == 0) return false;
  const std::size_t count = std::min(max_samples, n - next_);
  out.first_index = next_;
  out.step = step();
  out.samples.resize(count);
  for (std::size_t i = 0; i < count; ++i) sample(next_ + i, out.samples[i]);
  out.start_time = out.samples.front().time;
  next_ += count;
  out.last = next_ >= n;
  return true;
}

}  // namespace hil::planner
