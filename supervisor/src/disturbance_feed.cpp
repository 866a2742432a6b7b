#include "hil/supervisor/disturbance_feed.hpp"

#include "hil/planner/gcode.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hil::supervisor {

DisturbanceFeed::DisturbanceFeed(const Scenario& scenario, Sink sink) : scenario_(scenario), sink_(std::move(sink)) {
  if (!scenario_.milling.enabled) return;
  const auto program = planner::read_gcode_file(scenario_.program);
  for (const auto& move : program.moves) {
    const auto dir = move.spindle == planner::SpindleState::clockwise          ? SpindleDirection::clockwise
                     : move.spindle == planner::SpindleState::counterclockwise ? SpindleDirection::counterclockwise
                                                                              : SpindleDirection::off;
    spindle_by_line_[move.line] = {move.spindle_rpm, dir};
  }
  MillingParameters params;
  try {
    params.coefficients = CuttingCoefficients::by_name(scenario_.milling.material);
  } catch (const std::exception& e) {
    throw std::runtime_error(scenario_.file + ": 'disturbances.milling.material': " + e.what());
  }
  params.tool.teeth = scenario_.milling.teeth;
  params.tool.diameter_m = scenario_.milling.tool_diameter_mm * 1e-3;
  params.tool.flute_length_m = scenario_.milling.max_axial_depth_mm * 1e-3;
  for (int i = 0; i < 3; ++i) {
    params.stock.min_m[i] = scenario_.milling.stock_min_mm[static_cast<std::size_t>(i)] * 1e-3;
    params.stock.max_m[i] = scenario_.milling.stock_max_mm[static_cast<std::size_t>(i)] * 1e-3;
  }
  milling_.emplace(params, scenario_.file + ": disturbances.milling");
  milling_schedule_.emplace(*milling_);
}

void DisturbanceFeed::emit(double start, double duration, const Eigen::Matrix<double, 6, 1>& w,
                           const std::string& source) {
  wire::ContactWrench msg;
  msg.id = ++wrench_id_;
  msg.apply_time = start;
  msg.duration = duration;
  for (std::size_t i = 0; i < 3; ++i) {
    msg.force[i] = w[static_cast<Eigen::Index>(i)];
    msg.torque[i] = w[static_cast<Eigen::Index>(i + 3)];
  }
  msg.source = source;
  sink_(msg);
}

void DisturbanceFeed::emit_horizon(double until) {
  wire::ContactWrench msg;
  msg.id = ++wrench_id_;
  msg.apply_time = until;
  msg.source = "horizon";
  sink_(msg);
}

void DisturbanceFeed::emit_scripted() {
  for (const auto& e : scenario_.wrenches) {
    Eigen::Matrix<double, 6, 1> w;
    w << e.force_n[0], e.force_n[1], e.force_n[2], e.torque_nm[0], e.torque_nm[1], e.torque_nm[2];
    switch (e.kind) {
      case WrenchKind::step:
        emit(e.at_s, e.duration_s, w, "step");
        break;
      case WrenchKind::impulse:
        emit(e.at_s, e.duration_s, w, "impulse");
        break;
      case WrenchKind::ramp: {
        constexpr int kSegments = 50;
        const double dt = e.duration_s / kSegments;
        for (int i = 0; i < kSegments; ++i) emit(e.at_s + i * dt, dt, w * ((i + 0.5) / kSegments), "ramp");
        break;
      }
      case WrenchKind::sine: {
        const double dt = 1.0 / (e.frequency_hz * 20.0);  // 20 segments per period
        const int n = static_cast<int>(std::ceil(e.duration_s / dt));
        for (int i = 0; i < n; ++i) {
          const double t = (i + 0.5) * dt;
          emit(e.at_s + i * dt, dt, w * std::sin(2 * std::numbers::pi * e.frequency_hz * t), "sine");
        }
        break;
      }
    }
  }
  if (!milling_) emit_horizon(1e18);
}

void DisturbanceFeed::add_chunk(const wire::TrajectoryChunk& chunk) {
  if (!milling_ || milling_finished_) return;
  path_.clear();
  for (std::size_t i = 0; i < chunk.samples.size(); ++i) {
    // Only samples not fed before: a chunk may come again (transient-local redelivery).
    if (chunk.first_sample + i < milling_next_sample_) continue;
    milling_next_sample_ = chunk.first_sample + i + 1;
    const auto& s = chunk.samples[i];
    PathSample ps;
    ps.time_s = chunk.start_time + static_cast<double>(i) * chunk.step;
    ps.position_m = tool_position(s);
    ps.velocity_m_s = {s.pose_velocity[0], s.pose_velocity[1], s.pose_velocity[2]};
    if (auto it = spindle_by_line_.find(static_cast<int>(s.gcode_line)); it != spindle_by_line_.end()) {
      ps.spindle_rpm = it->second.first;
      ps.spindle = it->second.second;
    }
    path_.push_back(ps);
  }
  segments_.clear();
  milling_schedule_->feed(path_, segments_);
  if (chunk.last) {
    milling_schedule_->finish(segments_);
    milling_finished_ = true;
  }
  for (const auto& seg : segments_) {
    emit(seg.start_time_s, seg.duration_s, seg.wrench, "milling");
    ++milling_segments_;
  }
  emit_horizon(chunk.last ? 1e18 : milling_schedule_->emitted_until());
}

Eigen::Vector3d DisturbanceFeed::tool_position(const wire::TrajectorySample& s) {
  const Eigen::Vector3d p(s.pose[0], s.pose[1], s.pose[2]);
  // The program starts at its origin (0, 0, 0), where the first sample is.
  if (!program_origin_) program_origin_ = p;
  return p - *program_origin_;
}

}  // namespace hil::supervisor
