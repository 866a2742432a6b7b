#include "hil/planner/scurve.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::planner {

namespace {
// Distance covered by one ramp from rest to speed v (symmetric profile: v · ramp_time / 2).
double ramp_distance(double v, double a, double j) {
  if (v >= a * a / j) return 0.5 * v * (v / a + a / j);
  return v * std::sqrt(v / j);
}
}  // namespace

SCurveProfile::SCurveProfile(double length, double v_max, double a_max, double j_max) {
  if (!(length >= 0.0) || !std::isfinite(length) || !(v_max > 0.0) || !(a_max > 0.0) || !(j_max > 0.0) ||
      !std::isfinite(v_max) || !std::isfinite(a_max) || !std::isfinite(j_max)) {
    throw std::invalid_argument("S-curve profile: expected length >= 0 and positive finite v, a, j (got L=" +
                                std::to_string(length) + ", v=" + std::to_string(v_max) + ", a=" +
                                std::to_string(a_max) + ", j=" + std::to_string(j_max) + ")");
  }
  length_ = length;
  j_ = j_max;
  double v = v_max;
  if (2.0 * ramp_distance(v, a_max, j_max) > length) {
    reaches_ = false;
    // Highest v whose two ramps fit in L: first with the acceleration limit reached
    // (v²/A + v A/J = L), else with a triangular acceleration (2 v^{3/2}/√J = L).
    const double k = a_max / j_max;
    v = 0.5 * a_max * (-k + std::sqrt(k * k + 4.0 * length / a_max));
    if (v < a_max * a_max / j_max) v = std::cbrt(length * length * j_max / 4.0);
  }
  v_ = v;
  if (v >= a_max * a_max / j_max) {
    a_ = a_max;
    t1_ = a_max / j_max;
    t_const_ = v / a_max - t1_;
  } else {
    a_ = std::sqrt(v * j_max);
    t1_ = a_ / j_max;
    t_const_ = 0.0;
  }
  const double ramps = 2.0 * ramp_distance(v, a_max, j_max);
  t_cruise_ = v > 0.0 ? std::max(0.0, (length - ramps) / v) : 0.0;
}

PathState SCurveProfile::ramp(double t) const noexcept {
  PathState st;
  const double J = j_, A = a_, t1 = t1_, t2 = t1_ + t_const_;
  if (t <= t1) {  // eq. 51-53, first line
    st.j = J;
    st.a = J * t;
    st.v = J * t * t / 2.0;
    st.s = J * t * t * t / 6.0;
    return st;
  }
  const double v1 = J * t1 * t1 / 2.0, s1 = J * t1 * t1 * t1 / 6.0;
  if (t <= t2) {  // second line
    const double tau = t - t1;
    st.j = 0.0;
    st.a = A;
    st.v = v1 + A * tau;
    st.s = s1 + v1 * tau + A * tau * tau / 2.0;
    return st;
  }
  const double v2 = v1 + A * (t2 - t1);
  const double s2 = s1 + v1 * (t2 - t1) + A * (t2 - t1) * (t2 - t1) / 2.0;
  const double tau = std::min(t - t2, t1);  // third line, ends with a = 0 at v = V
  st.j = -J;
  st.a = A - J * tau;
  st.v = v2 + A * tau - J * tau * tau / 2.0;
  st.s = s2 + v2 * tau + A * tau * tau / 2.0 - J * tau * tau * tau / 6.0;
  return st;
}

PathState SCurveProfile::at(double t) const noexcept {
  const double tr = ramp_time();
  const double total = duration();
  t = std::clamp(t, 0.0, total);
  if (t <= tr) return ramp(t);
  const double s_ramp = 0.5 * v_ * tr;
  if (t <= tr + t_cruise_) {
    PathState st;
    st.v = v_;
    st.s = s_ramp + v_ * (t - tr);
    return st;
  }
  // eq. 54: the deceleration mirrors the acceleration in time.
  PathState up = ramp(total - t);
  PathState st;
  st.s = length_ - up.s;
  st.v = up.v;
  st.a = -up.a;
  st.j = up.j;
  if (t >= total) st = PathState{length_, 0.0, 0.0, up.j};
  return st;
}

}  // namespace hil::planner
