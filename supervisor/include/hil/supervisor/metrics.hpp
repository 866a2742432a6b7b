#pragma once
// Tracking-error criteria of the papers, accumulated sample by sample (transport-free).
//   ARROW (Saied et al.): eq. 55 Cartesian RMSE (x, y, z), eq. 56 rotational RMSE (θz, θx),
//     eq. 57 joint RMSE over the 6 linear actuators, eq. 58 over the 2 turntable motors.
//   SPIDER4 (Escorcia-Hernández et al.): eq. 57 Cartesian RMSE, eq. 58 joint RMSE over the 4
//     parallel motors, eq. 59-60 their "MSE" (the mean of summed absolute errors).

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace hil::supervisor {

struct ErrorDefinition {
  int cartesian = 3;            // leading pose coordinates that are positions
  std::vector<int> rotational;  // pose indices of the rotations the paper counts (ARROW θz, θx)
  int joints = 4;               // leading actuators the joint criteria count
  std::vector<int> secondary;   // ARROW turntable motors (eq. 58)
};
ErrorDefinition error_definition_for(const std::string& robot);

class TrackingMetrics {
 public:
  explicit TrackingMetrics(ErrorDefinition def) : def_(std::move(def)) {}
  // Pose and actuator errors (desired − actual) of one sample.
  void add(const Eigen::VectorXd& pose_error, const Eigen::VectorXd& joint_error);

  [[nodiscard]] std::size_t samples() const { return n_; }
  [[nodiscard]] double rmse_cartesian() const;
  [[nodiscard]] double mse_cartesian() const;
  [[nodiscard]] double rmse_rotational() const;  // rad
  [[nodiscard]] double rmse_joint() const;
  [[nodiscard]] double mse_joint() const;
  [[nodiscard]] double rmse_secondary_joint() const;
  [[nodiscard]] double max_cartesian() const { return max_cartesian_; }
  [[nodiscard]] const ErrorDefinition& definition() const { return def_; }

 private:
  ErrorDefinition def_;
  std::size_t n_ = 0;
  double sum_sq_cart_ = 0, sum_abs_cart_ = 0, sum_sq_rot_ = 0, sum_sq_joint_ = 0, sum_abs_joint_ = 0,
         sum_sq_secondary_ = 0, max_cartesian_ = 0;
};

struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  std::size_t count = 0;
};
Percentiles percentiles(std::vector<double> values);

// The same percentiles of a stream in constant memory, for runs of any length (a 30-minute soak
// kept 4.5 million round trips in a vector: 36 MB). Logarithmic bins of 0.1 % width from 0.1 µs
// to 100 s; each percentile is its bin's centre, clamped to the exact minimum and maximum, so it is
// within 0.05 % of the nearest-rank value percentiles() gives.
class LatencyHistogram {
 public:
  LatencyHistogram();
  void add(double us);
  [[nodiscard]] Percentiles percentiles() const;

 private:
  [[nodiscard]] std::size_t bin_of(double us) const;
  std::vector<std::uint32_t> bins_;
  std::size_t count_ = 0;
  double min_ = 0.0, max_ = 0.0;
};

}  // namespace hil::supervisor
