#include "hil/planner/spline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::planner {

namespace {
// 8-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr std::array<double, 8> kNodes{-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                       -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                       0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kWeights{0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                         0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                         0.2223810344533745, 0.1012285362903763};
}  // namespace

NaturalCubicSpline::NaturalCubicSpline(const std::vector<Eigen::Vector3d>& points) {
  const std::size_t n = points.size();
  if (n < 2) throw std::invalid_argument("natural cubic spline: expected at least 2 points, got " + std::to_string(n));
  std::vector<double> h(n - 1);
  breaks_.assign(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    h[i] = (points[i + 1] - points[i]).norm();  // chord-length parametrization
    if (!(h[i] > 0.0) || !std::isfinite(h[i]))
      throw std::invalid_argument("natural cubic spline: points " + std::to_string(i) + " and " +
                                  std::to_string(i + 1) + " coincide or are not finite");
    breaks_[i + 1] = breaks_[i] + h[i];
  }
  // Second derivatives M_i at the points: tridiagonal system, M_0 = M_{n-1} = 0 (natural), Thomas algorithm.
  std::vector<Eigen::Vector3d> M(n, Eigen::Vector3d::Zero());
  if (n > 2) {
    const std::size_t m = n - 2;
    std::vector<double> diag(m), upper(m);
    std::vector<Eigen::Vector3d> rhs(m);
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t i = k + 1;
      diag[k] = 2.0 * (h[i - 1] + h[i]);
      upper[k] = h[i];
      rhs[k] = 6.0 * ((points[i + 1] - points[i]) / h[i] - (points[i] - points[i - 1]) / h[i - 1]);
    }
    for (std::size_t k = 1; k < m; ++k) {
      const double lower = h[k];  // sub-diagonal of row k is h_{i-1} = h[k]
      const double w = lower / diag[k - 1];
      diag[k] -= w * upper[k - 1];
      rhs[k] -= w * rhs[k - 1];
    }
    M[m] = rhs[m - 1] / diag[m - 1];
    for (std::size_t k = m - 1; k-- > 0;) M[k + 1] = (rhs[k] - upper[k] * M[k + 2]) / diag[k];
  }
  spans_.resize(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    Span& s = spans_[i];
    s.h = h[i];
    s.a = points[i];
    s.b = (points[i + 1] - points[i]) / h[i] - h[i] * (2.0 * M[i] + M[i + 1]) / 6.0;
    s.c = M[i] / 2.0;
    s.d = (M[i + 1] - M[i]) / (6.0 * h[i]);
  }
  // Panels for the arc length: double until the span length settles.
  panels_.resize(n - 1);
  panel_first_.resize(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const int span = static_cast<int>(i);
    int m = 1;
    double coarse = gauss_legendre(span, 0.0, h[i]);
    while (m < 1024) {
      double fine = 0.0;
      for (int k = 0; k < 2 * m; ++k) fine += gauss_legendre(span, h[i] * k / (2 * m), h[i] * (k + 1) / (2 * m));
      const bool settled = std::abs(fine - coarse) <= 1e-14 * fine;
      coarse = fine;
      m *= 2;
      if (settled) break;
    }
    panels_[i] = m;
    panel_first_[i] = panel_start_length_.size();
    double acc = 0.0;
    for (int k = 0; k < m; ++k) {
      panel_start_length_.push_back(acc);
      acc += gauss_legendre(span, h[i] * k / m, h[i] * (k + 1) / m);
    }
  }
}

double NaturalCubicSpline::gauss_legendre(int i, double t0, double t1) const noexcept {
  const double half = 0.5 * (t1 - t0);
  const double mid = 0.5 * (t1 + t0);
  double sum = 0.0;
  for (std::size_t k = 0; k < kNodes.size(); ++k) sum += kWeights[k] * first(i, mid + half * kNodes[k]).norm();
  return half * sum;
}

Eigen::Vector3d NaturalCubicSpline::position(int i, double t) const noexcept {
  const Span& s = spans_[static_cast<std::size_t>(i)];
  return s.a + t * (s.b + t * (s.c + t * s.d));
}
Eigen::Vector3d NaturalCubicSpline::first(int i, double t) const noexcept {
  const Span& s = spans_[static_cast<std::size_t>(i)];
  return s.b + t * (2.0 * s.c + 3.0 * t * s.d);
}
Eigen::Vector3d NaturalCubicSpline::second(int i, double t) const noexcept {
  const Span& s = spans_[static_cast<std::size_t>(i)];
  return 2.0 * s.c + 6.0 * t * s.d;
}
Eigen::Vector3d NaturalCubicSpline::third(int i, double /*t*/) const noexcept {
  return 6.0 * spans_[static_cast<std::size_t>(i)].d;
}

double NaturalCubicSpline::arc_length(int i, double t) const noexcept {
  const auto si = static_cast<std::size_t>(i);
  const int m = panels_[si];
  const double w = spans_[si].h / m;
  const int k = std::clamp(static_cast<int>(t / w), 0, m - 1);
  return panel_start_length_[panel_first_[si] + static_cast<std::size_t>(k)] + gauss_legendre(i, k * w, t);
}

double NaturalCubicSpline::parameter_at_length(int i, double s, double span_length) const noexcept {
  const double h = spans_[static_cast<std::size_t>(i)].h;
  if (s <= 0.0) return 0.0;
  if (s >= span_length) return h;
  // Newton on S(t) - s with S' = |P'| > 0, kept inside a shrinking bracket.
  double lo = 0.0, hi = h;
  double t = std::clamp(s / span_length * h, 0.0, h);
  for (int iter = 0; iter < 50; ++iter) {
    const double f = arc_length(i, t) - s;
    if (std::abs(f) < 1e-14) break;
    if (f > 0.0) hi = t; else lo = t;
    const double speed = first(i, t).norm();
    double next = speed > 0.0 ? t - f / speed : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - t) < 1e-16 * std::max(1.0, h)) { t = next; break; }
    t = next;
  }
  return t;
}

}  // namespace hil::planner
