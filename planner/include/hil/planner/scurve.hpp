#pragma once
// Jerk-limited rest-to-rest motion along a path of known length (Saied et al. sec. 4.3):
// constant-jerk acceleration phase (eq. 51-53), cruise at constant speed, and the mirrored
// deceleration phase (eq. 54). When the path is too short to reach the cruise speed, the peak
// speed is lowered so that the two ramps meet (closed form below), never the jerk or the acceleration.

namespace hil::planner {

struct PathState {
  double s = 0.0;  // distance travelled along the path, m
  double v = 0.0;  // m/s
  double a = 0.0;  // m/s²
  double j = 0.0;  // m/s³
};

class SCurveProfile {
 public:
  SCurveProfile() = default;
  // length ≥ 0, v_max, a_max, j_max > 0 (throws std::invalid_argument otherwise).
  SCurveProfile(double length, double v_max, double a_max, double j_max);

  [[nodiscard]] double length() const { return length_; }
  [[nodiscard]] double cruise_speed() const { return v_; }
  [[nodiscard]] double peak_acceleration() const { return a_; }
  [[nodiscard]] double jerk() const { return j_; }
  [[nodiscard]] double ramp_time() const { return 2.0 * t1_ + t_const_; }  // t3 of eq. 51
  [[nodiscard]] double cruise_time() const { return t_cruise_; }
  [[nodiscard]] double duration() const { return 2.0 * ramp_time() + t_cruise_; }
  [[nodiscard]] bool reaches_requested_speed() const { return reaches_; }

  // State at time t from the start (clamped to [0, duration()]).
  [[nodiscard]] PathState at(double t) const noexcept;

 private:
  [[nodiscard]] PathState ramp(double t) const noexcept;  // eq. 51-53

  double length_ = 0.0;
  double v_ = 0.0;
  double a_ = 0.0;        // peak acceleration actually used (A of eq. 52, or √(vJ) when not reached)
  double j_ = 0.0;
  double t1_ = 0.0;       // jerk phase (eq. 51: 0 < t < t1)
  double t_const_ = 0.0;  // constant-acceleration phase, t2 - t1
  double t_cruise_ = 0.0;
  bool reaches_ = true;
};

}  // namespace hil::planner
