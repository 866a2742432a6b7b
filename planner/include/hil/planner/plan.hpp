#pragma once
// From programmed moves to a timed path (Saied et al. sec. 4), robot-free.
//
// Rules, stated once (defaults in PathOptions / MachineLimits):
//  - Segments. The path is cut into segments that start and end at rest. A segment ends
//    (the tool stops) at: a G0 rapid (each rapid is its own straight segment), a change between
//    rapid and feed, a change of F or of the spindle (M3/M4/M5, S), a program corner whose
//    tangent turns by more than `corner_angle` (sharp corner), and a blended corner whose spline
//    would need more than `normal_acceleration` at the segment's feed. Otherwise successive G1/G2/G3
//    moves are one natural cubic spline (eq. 47-50) through their points, C2 across the junctions.
//  - Points. Lines contribute their end points (and intermediate points every `max_point_spacing`),
//    arcs are discretized with a chord (sagitta) error below `chord_tolerance`; the points lie on the
//    programmed geometry.
//  - Deviation. The spline between points is checked against the programmed line or helix it
//    stands for on a grid of 16 points per span; spans (and their neighbours) above
//    `path_tolerance` are subdivided until none is. Not assumed: measured, and kept in
//    Plan::max_deviation().
//  - Timing. Each segment runs an S-curve (eq. 51-54) with the segment's cruise speed: F × override
//    for feed moves, the rapid speed for G0, lowered only when the programmed curvature κ needs it
//    (v²κ ≤ normal_acceleration; the segment records it) or the segment is too short to reach it.
//  - Arc length. Exact to quadrature precision (8-point Gauss-Legendre per span + Newton): the
//    speed during cruise equals the cruise speed to better than 1e-9 relative.
//  - Resampling. Samples at k · period, k = 0..N-1, the last one at the end of the program.

#include "hil/planner/gcode.hpp"
#include "hil/planner/scurve.hpp"
#include "hil/planner/spline.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hil::planner {

// Cartesian limits of the tool path, per machine (see limits_for()).
struct MachineLimits {
  double rapid_speed = 0.2;          // m/s, G0
  double max_feed = 0.4;             // m/s, highest F accepted (after override)
  double path_acceleration = 2.0;    // m/s², tangential, A of eq. 52
  double path_jerk = 40.0;           // m/s³, J of eq. 51
  double normal_acceleration = 2.0;  // m/s², v²κ bound at cruise
};

// Stated limits for "arrow" and "spider4" (throws std::invalid_argument for other names).
[[nodiscard]] MachineLimits limits_for(std::string_view robot_name);

struct PathOptions {
  double chord_tolerance = 1e-6;     // m, arc discretization sagitta
  double path_tolerance = 5e-6;      // m, spline deviation from the programmed geometry
  double corner_angle_deg = 15.0;    // a junction turning by more than this is a stop
  double max_point_spacing = 5e-3;   // m, between spline points on long lines
  double feed_override = 1.0;        // multiplies every F (a CNC's feed override)
};

struct PlanParameters {
  MachineLimits limits;
  PathOptions path;
  double period_s = 0.2e-3;  // resampling period (ARROW 0.2 ms, SPIDER4 0.4 ms)
};

// A program that parses but cannot be planned or executed; names the G-code line.
class PlanError : public std::runtime_error {
 public:
  PlanError(std::string file, int line, std::string what);
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

struct PlannedSegment {
  NaturalCubicSpline spline;
  std::vector<double> span_start;  // arc length at the start of each span
  std::vector<double> span_length;
  std::vector<int> span_line;      // G-code line each span comes from
  double length = 0.0;
  double start_time = 0.0;
  SCurveProfile profile;
  bool rapid = false;
  bool cutting = false;            // a feed move with the spindle on
  double requested_speed = 0.0;    // F × override, or the rapid speed
  bool speed_lowered_for_curvature = false;
  double max_deviation = 0.0;      // measured, m
  double max_curvature = 0.0;      // 1/m, over the deviation-check grid
};

class Plan {
 public:
  Plan(std::string source, PlanParameters params, std::vector<PlannedSegment> segments);
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] const PlanParameters& parameters() const { return params_; }
  [[nodiscard]] const std::vector<PlannedSegment>& segments() const { return segments_; }
  [[nodiscard]] double duration() const { return duration_; }
  [[nodiscard]] double period() const { return params_.period_s; }
  [[nodiscard]] std::size_t sample_count() const { return sample_count_; }
  [[nodiscard]] double max_deviation() const;
  [[nodiscard]] double path_length() const;

 private:
  std::string source_;
  PlanParameters params_;
  std::vector<PlannedSegment> segments_;
  double duration_ = 0.0;
  std::size_t sample_count_ = 1;
};

// Throws PlanError (line named) when a move cannot be planned, e.g. F above max_feed.
[[nodiscard]] std::shared_ptr<const Plan> plan_program(const GcodeProgram& program, const PlanParameters& params);

// One resampled point of the tool path, program frame.
struct PathSample {
  std::size_t index = 0;
  double time = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  PathState path;       // along the current segment: s, ṡ, s̈, s⃛
  double curvature = 0.0;
  int line = 0;
  int segment = 0;
  bool rapid = false;
  bool cutting = false;
};

// Evaluates samples of a plan; sequential access is cheap (the segment and span are remembered).
class PathSampler {
 public:
  explicit PathSampler(std::shared_ptr<const Plan> plan);
  [[nodiscard]] std::size_t size() const { return plan_->sample_count(); }
  [[nodiscard]] const Plan& plan() const { return *plan_; }
  // Sample k (< size()) at time min(k · period, duration). Does not allocate.
  void sample(std::size_t k, PathSample& out) noexcept;
  // The state at any time t in [0, duration].
  void at_time(double t, PathSample& out) noexcept;

 private:
  std::shared_ptr<const Plan> plan_;
  std::size_t segment_ = 0;
  int span_ = 0;
};

}  // namespace hil::planner
