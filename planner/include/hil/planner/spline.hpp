#pragma once
// Natural cubic spline through 3-D points with chord-length parametrization
// (Saied et al. sec. 4.1, eq. 47-50): P_i(t) = a + b t + c t² + d t³ on each span, t the local
// spline abscissa in [0, h_i], h_i the chord between points i and i+1. C0, C1 and C2 at every
// inner point; zero second derivative at both ends (the "natural" end condition).
//
// Arc length (sec. 4.2, done exactly instead of the paper's small-δt chord search): composite
// 8-point Gauss-Legendre quadrature of |P'| on equal panels of a span, the panel count doubled at
// construction until halving the panels changes the span length by less than 1e-14 relative;
// inverted by safeguarded Newton.

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace hil::planner {

class NaturalCubicSpline {
 public:
  struct Span {
    Eigen::Vector3d a, b, c, d;  // eq. 48, coefficients of t⁰..t³
    double h = 0.0;              // span length in t (the chord)
  };

  NaturalCubicSpline() = default;
  // At least two points, consecutive points distinct (throws std::invalid_argument otherwise).
  explicit NaturalCubicSpline(const std::vector<Eigen::Vector3d>& points);

  [[nodiscard]] int spans() const { return static_cast<int>(spans_.size()); }
  [[nodiscard]] const Span& span(int i) const { return spans_[static_cast<std::size_t>(i)]; }
  // eq. 49: break sequence, breaks()[i] = t at point i.
  [[nodiscard]] const std::vector<double>& breaks() const { return breaks_; }

  [[nodiscard]] Eigen::Vector3d position(int i, double t) const noexcept;
  [[nodiscard]] Eigen::Vector3d first(int i, double t) const noexcept;
  [[nodiscard]] Eigen::Vector3d second(int i, double t) const noexcept;
  [[nodiscard]] Eigen::Vector3d third(int i, double t) const noexcept;

  // ∫_0^t |P_i'(τ)| dτ, composite 8-point Gauss-Legendre.
  [[nodiscard]] double arc_length(int i, double t) const noexcept;
  // The t in [0, h_i] whose arc length from the span start is s (|error in s| < 1e-13 m).
  [[nodiscard]] double parameter_at_length(int i, double s, double span_length) const noexcept;

 private:
  [[nodiscard]] double gauss_legendre(int i, double t0, double t1) const noexcept;

  std::vector<Span> spans_;
  std::vector<double> breaks_;
  std::vector<int> panels_;              // per span
  std::vector<std::size_t> panel_first_; // index into panel_start_length_
  std::vector<double> panel_start_length_;  // arc length at the start of each panel
};

}  // namespace hil::planner
