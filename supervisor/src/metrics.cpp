#include "hil/supervisor/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace hil::supervisor {

ErrorDefinition error_definition_for(const std::string& robot) {
  if (robot == "arrow") return {3, {3, 4}, 6, {6, 7}};
  return {3, {}, 4, {}};
}

void TrackingMetrics::add(const Eigen::VectorXd& pose_error, const Eigen::VectorXd& joint_error) {
  ++n_;
  const double cart_sq = pose_error.head(def_.cartesian).squaredNorm();
  sum_sq_cart_ += cart_sq;
  sum_abs_cart_ += pose_error.head(def_.cartesian).cwiseAbs().sum();
  max_cartesian_ = std::max(max_cartesian_, std::sqrt(cart_sq));
  for (int i : def_.rotational) sum_sq_rot_ += pose_error[i] * pose_error[i];
  sum_sq_joint_ += joint_error.head(def_.joints).squaredNorm();
  sum_abs_joint_ += joint_error.head(def_.joints).cwiseAbs().sum();
  for (int i : def_.secondary) sum_sq_secondary_ += joint_error[i] * joint_error[i];
}

namespace {
double safe_div(double a, std::size_t n) { return n == 0 ? 0.0 : a / static_cast<double>(n); }
}  // namespace

double TrackingMetrics::rmse_cartesian() const { return std::sqrt(safe_div(sum_sq_cart_, n_)); }
double TrackingMetrics::mse_cartesian() const { return safe_div(sum_abs_cart_, n_); }
double TrackingMetrics::rmse_rotational() const { return std::sqrt(safe_div(sum_sq_rot_, n_)); }
double TrackingMetrics::rmse_joint() const { return std::sqrt(safe_div(sum_sq_joint_, n_)); }
double TrackingMetrics::mse_joint() const { return safe_div(sum_abs_joint_, n_); }
double TrackingMetrics::rmse_secondary_joint() const { return std::sqrt(safe_div(sum_sq_secondary_, n_)); }

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.count = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5))]; };
  p.p50 = at(0.5);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = v.back();
  return p;
}

namespace {
constexpr double kLowestUs = 0.1;
constexpr double kBinRatio = 1.001;
const double kLogRatio = std::log(kBinRatio);
const std::size_t kBins = static_cast<std::size_t>(std::ceil(std::log(100e6 / kLowestUs) / kLogRatio)) + 1;
}  // namespace

LatencyHistogram::LatencyHistogram() : bins_(kBins, 0) {}

std::size_t LatencyHistogram::bin_of(double us) const {
  if (!(us > kLowestUs)) return 0;
  return std::min(kBins - 1, static_cast<std::size_t>(std::log(us / kLowestUs) / kLogRatio));
}

void LatencyHistogram::add(double us) {
  if (!std::isfinite(us)) return;
  ++bins_[bin_of(us)];
  min_ = count_ == 0 ? us : std::min(min_, us);
  max_ = count_ == 0 ? us : std::max(max_, us);
  ++count_;
}

Percentiles LatencyHistogram::percentiles() const {
  Percentiles p;
  p.count = count_;
  if (count_ == 0) return p;
  // The value of nearest rank round(q (n − 1)), as percentiles() takes it from the sorted list.
  const auto at = [&](double q) {
    const auto rank = std::min(count_ - 1, static_cast<std::size_t>(q * static_cast<double>(count_ - 1) + 0.5));
    std::size_t seen = 0;
    for (std::size_t b = 0; b < bins_.size(); ++b) {
      seen += bins_[b];
      if (seen > rank) return std::clamp(kLowestUs * std::pow(kBinRatio, static_cast<double>(b) + 0.5), min_, max_);
    }
    return max_;
  };
  p.p50 = at(0.5);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = max_;
  return p;
}

}  // namespace hil::supervisor
