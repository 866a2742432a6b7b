#include "hil/supervisor/milling.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace hil::supervisor {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kMmPerM = 1e3;
constexpr int kMaxTeeth = 64;
constexpr int kMaxSegmentsPerToothPass = 10000;
constexpr int kMaxQuadraturePoints = 8;

[[noreturn]] void fail(std::string_view origin, std::string_view field, double value, std::string_view expected) {
  std::ostringstream msg;
  msg.precision(17);
  msg << origin << ": " << field << " = " << value << " is invalid: expected " << expected;
  throw MillingError(msg.str());
}

void require_finite(std::string_view origin, std::string_view field, double value) {
  if (!std::isfinite(value)) fail(origin, field, value, "a finite number");
}

void require_non_negative(std::string_view origin, std::string_view field, double value, std::string_view unit) {
  if (!std::isfinite(value) || value < 0.0) fail(origin, field, value, std::string("a finite value >= 0 ") += unit);
}

void require_positive(std::string_view origin, std::string_view field, double value, std::string_view unit) {
  if (!std::isfinite(value) || value <= 0.0) fail(origin, field, value, std::string("a finite value > 0 ") += unit);
}

double spindle_omega(double rpm, SpindleDirection spindle) noexcept {
  return (spindle != SpindleDirection::off && rpm > 0.0) ? kTwoPi * rpm / 60.0 : 0.0;
}

// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n from the Chebyshev guesses).
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(static_cast<std::size_t>(n), 0.0);
  weights.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    nodes[static_cast<std::size_t>(i)] = 0.5 * (1.0 - x);
    weights[static_cast<std::size_t>(i)] = 1.0 / ((1.0 - x * x) * dp * dp);  // 2/((1−x²)P'²) halved for [0, 1]
  }
}

}  // namespace

// ----------------------------------------------------------------------------------- presets

CuttingCoefficients CuttingCoefficients::aluminium_7075() {
  // Altintas, Manufacturing Automation, 2nd ed. (2012), sec. 2.4: coefficients identified from
  // average slotting forces for Al 7075-T6 with a carbide end mill. The book also identifies an
  // axial pair for its 30° helix cutter; a straight-flute model has no consistent place for it,
  // so the axial coefficients stay zero here.
  CuttingCoefficients c;
  c.k_tc_n_per_mm2 = 796.0;
  c.k_rc_n_per_mm2 = 168.8;
  c.k_te_n_per_mm = 27.7;
  c.k_re_n_per_mm = 30.8;
  return c;
}

CuttingCoefficients CuttingCoefficients::styrofoam() {
  // ESTIMATE (no published mechanistic coefficients were found for expanded polystyrene).
  // EPS of 25-35 kg/m³ has a shear strength τ_s ≈ 0.15-0.25 MPa and a compressive stress at 10 %
  // strain ≈ 0.1-0.2 MPa (manufacturers' EN 13163 data). Merchant's orthogonal-cutting relations
  // (Altintas eq. 2.8-2.11) with rake α_r = 10°, friction angle β_a = 25° and the Merchant shear
  // angle φ_c = 45° + (α_r − β_a)/2 = 37.5° give
  //   K_tc = τ_s cos(β_a − α_r) / (sin φ_c cos(φ_c + β_a − α_r)) ≈ 2.6 τ_s ≈ 0.5 N/mm²,
  //   K_rc = τ_s sin(β_a − α_r) / (sin φ_c cos(φ_c + β_a − α_r)) ≈ 0.7 τ_s ≈ 0.15 N/mm².
  // Edge (ploughing) coefficients: compressive strength × an edge contact band of ~0.05 mm
  // (hone radius plus the foam's spring-back) ≈ 0.01 N/mm for both. The resulting slot forces at
  // SPIDER4's case study (5 mm depth, S = 7000 rpm, F = 1200 mm/min, 2 teeth) are ≈ 0.1 N: the
  // paper's point that styrofoam barely loads the machine.
  CuttingCoefficients c;
  c.k_tc_n_per_mm2 = 0.5;
  c.k_rc_n_per_mm2 = 0.15;
  c.k_te_n_per_mm = 0.01;
  c.k_re_n_per_mm = 0.01;
  return c;
}

CuttingCoefficients CuttingCoefficients::by_name(std::string_view material) {
  if (material == "aluminium_7075") return aluminium_7075();
  if (material == "styrofoam") return styrofoam();
  throw MillingError("unknown milling material '" + std::string(material) +
                     "': expected one of aluminium_7075, styrofoam");
}

// -------------------------------------------------------------------------------- validation

void validate(const MillingParameters& p, std::string_view origin) {
  const auto& c = p.coefficients;
  require_non_negative(origin, "coefficients.k_tc_n_per_mm2", c.k_tc_n_per_mm2, "(N/mm²)");
  require_non_negative(origin, "coefficients.k_rc_n_per_mm2", c.k_rc_n_per_mm2, "(N/mm²)");
  require_finite(origin, "coefficients.k_ac_n_per_mm2", c.k_ac_n_per_mm2);
  require_non_negative(origin, "coefficients.k_te_n_per_mm", c.k_te_n_per_mm, "(N/mm)");
  require_non_negative(origin, "coefficients.k_re_n_per_mm", c.k_re_n_per_mm, "(N/mm)");
  require_finite(origin, "coefficients.k_ae_n_per_mm", c.k_ae_n_per_mm);
  if (p.tool.teeth < 1 || p.tool.teeth > kMaxTeeth) {
    fail(origin, "tool.teeth", p.tool.teeth, "an integer in [1, 64]");
  }
  require_positive(origin, "tool.diameter_m", p.tool.diameter_m, "(m)");
  require_positive(origin, "tool.flute_length_m", p.tool.flute_length_m, "(m)");
  static constexpr std::array<const char*, 3> kAxis{"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string min_field = std::string("stock.min_m.") + kAxis[static_cast<std::size_t>(i)];
    const std::string max_field = std::string("stock.max_m.") + kAxis[static_cast<std::size_t>(i)];
    require_finite(origin, min_field, p.stock.min_m[i]);
    require_finite(origin, max_field, p.stock.max_m[i]);
    if (!(p.stock.max_m[i] > p.stock.min_m[i])) {
      fail(origin, max_field, p.stock.max_m[i], "a value > " + min_field + " = " + std::to_string(p.stock.min_m[i]));
    }
  }
}

// ------------------------------------------------------------------------------------- model

MillingModel::MillingModel(MillingParameters params, std::string_view origin) : params_(std::move(params)) {
  validate(params_, origin);
}

double MillingModel::tooth_passing_hz(double spindle_rpm, SpindleDirection spindle) const noexcept {
  return spindle_omega(spindle_rpm, spindle) / kTwoPi * params_.tool.teeth;
}

namespace {

// Material top of the raw box: its top face over the footprint, nothing elsewhere.
struct BoxTop {
  const MillingStock& stock;
  double operator()(double x, double y) const noexcept {
    const bool inside = x >= stock.min_m.x() && x <= stock.max_m.x() && y >= stock.min_m.y() && y <= stock.max_m.y();
    return inside ? stock.max_m.z() : -std::numeric_limits<double>::infinity();
  }
};

struct RemainingTop {
  const StockMaterial& material;
  double operator()(double x, double y) const noexcept { return material.top_at(x, y); }
};

}  // namespace

MillingResult MillingModel::evaluate(const MillingInput& in) const noexcept {
  return evaluate_with(in, BoxTop{params_.stock});
}

MillingResult MillingModel::evaluate(const MillingInput& in, const StockMaterial& material) const noexcept {
  return evaluate_with(in, RemainingTop{material});
}

template <class MaterialTop>
MillingResult MillingModel::evaluate_with(const MillingInput& in, const MaterialTop& top) const noexcept {
  MillingResult out;
  if (!in.tip_position_m.allFinite() || !in.velocity_m_s.allFinite() || !std::isfinite(in.spindle_rpm) ||
      !std::isfinite(in.spindle_angle_rad)) {
    return out;
  }
  const double omega = spindle_omega(in.spindle_rpm, in.spindle);
  if (omega <= 0.0) return out;

  const MillingTool& tool = params_.tool;
  const double z_tip = in.tip_position_m.z();
  const double z_low = std::max(z_tip, params_.stock.min_m.z());
  const double flute_top = z_tip + tool.flute_length_m;
  out.axial_depth_m =
      std::max(0.0, std::min(top(in.tip_position_m.x(), in.tip_position_m.y()), flute_top) - z_low);
  if (!(flute_top > params_.stock.min_m.z() && z_tip < params_.stock.max_m.z())) return out;

  const Eigen::Vector2d feed_xy = in.velocity_m_s.head<2>();
  const double feed_speed = feed_xy.norm();
  if (feed_speed < kMinFeedSpeed) return out;
  const int teeth = tool.teeth;
  const double feed_per_tooth = feed_speed / (teeth * omega / kTwoPi);  // f_z = |v_xy| / (N_t S/60)
  out.feed_per_tooth_m = feed_per_tooth;

  const Eigen::Vector2d feed_dir = feed_xy / feed_speed;  // x_f
  const double radius = 0.5 * tool.diameter_m;
  const double feed_per_tooth_mm = feed_per_tooth * kMmPerM;
  // Clockwise (M3) seen from above is a negative rotation about +z.
  const double sense = in.spindle == SpindleDirection::clockwise ? -1.0 : 1.0;
  const double pitch = kTwoPi / teeth;
  const CuttingCoefficients& k = params_.coefficients;

  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double torque = 0.0;
  for (int j = 0; j < teeth; ++j) {
    const double theta = sense * (in.spindle_angle_rad + j * pitch);
    const Eigen::Vector2d radial(std::cos(theta), std::sin(theta));  // û_j
    const double sin_immersion = radial.dot(feed_dir);               // sin φ_j
    if (!(sin_immersion > 0.0)) continue;                            // behind the axis: in the kerf
    const Eigen::Vector2d edge = in.tip_position_m.head<2>() + radius * radial;
    const double z_high = std::min(top(edge.x(), edge.y()), flute_top);
    const double depth = z_high - z_low;
    if (!(depth > kMinDepth)) continue;  // the tooth is in air (or in what was cut before)
    ++out.engaged_teeth;
    out.engaged_mask |= std::uint64_t{1} << j;
    const double depth_mm = depth * kMmPerM;
    const double chip_mm = feed_per_tooth_mm * sin_immersion;         // h = f_z sin φ
    const double f_t = depth_mm * (k.k_tc_n_per_mm2 * chip_mm + k.k_te_n_per_mm);  // eq. 2.38
    const double f_r = depth_mm * (k.k_rc_n_per_mm2 * chip_mm + k.k_re_n_per_mm);
    const double f_a = depth_mm * (k.k_ac_n_per_mm2 * chip_mm + k.k_ae_n_per_mm);
    const Eigen::Vector2d cutting_dir = sense * Eigen::Vector2d(-radial.y(), radial.x());  // t̂_j
    const Eigen::Vector2d f_xy = -f_t * cutting_dir - f_r * radial;  // eq. 2.40 in frame-free form
    const Eigen::Vector3d f(f_xy.x(), f_xy.y(), f_a);
    force += f;
    const double load_height = 0.5 * (z_low + z_high) - z_tip;  // the tooth's uniform load acts here
    moment += Eigen::Vector3d(radius * radial.x(), radius * radial.y(), load_height).cross(f);
    torque += f_t * radius;
  }
  out.wrench.head<3>() = force;
  if (params_.moment_about_tip) out.wrench.tail<3>() = moment;
  out.spindle_torque_nm = torque;
  out.spindle_power_w = torque * omega;
  return out;
}

// ---------------------------------------------------------------------------------- material

StockMaterial::StockMaterial(const MillingModel& model, double cell_m)
    : stock_(model.parameters().stock), radius_(0.5 * model.parameters().tool.diameter_m), cell_(cell_m) {
  require_positive("stock material", "material_cell_m", cell_m, "(m)");
  const double cells_x = std::ceil((stock_.max_m.x() - stock_.min_m.x()) / cell_m);
  const double cells_y = std::ceil((stock_.max_m.y() - stock_.min_m.y()) / cell_m);
  if (cells_x * cells_y > static_cast<double>(kMaxCells)) {
    fail("stock material", "material_cell_m", cell_m,
         "a cell giving at most 2^24 cells over the stock footprint (" + std::to_string(cells_x) + " x " +
             std::to_string(cells_y) + " asked)");
  }
  nx_ = std::max(1L, static_cast<long>(cells_x));
  ny_ = std::max(1L, static_cast<long>(cells_y));
  top_.assign(static_cast<std::size_t>(nx_ * ny_), stock_.max_m.z());
}

double StockMaterial::top_at(double x, double y) const noexcept {
  if (!(x >= stock_.min_m.x() && x <= stock_.max_m.x() && y >= stock_.min_m.y() && y <= stock_.max_m.y())) {
    return -std::numeric_limits<double>::infinity();
  }
  const long i = std::min(nx_ - 1, static_cast<long>((x - stock_.min_m.x()) / cell_));
  const long j = std::min(ny_ - 1, static_cast<long>((y - stock_.min_m.y()) / cell_));
  return top_[static_cast<std::size_t>(j * nx_ + i)];
}

void StockMaterial::remove_tool_at(const Eigen::Vector3d& tip) noexcept {
  if (!tip.allFinite() || tip.z() >= stock_.max_m.z()) return;
  const double clear = radius_ - 0.5 * std::numbers::sqrt2 * cell_;
  if (clear <= 0.0) return;
  const double x0 = stock_.min_m.x(), y0 = stock_.min_m.y();
  const long j_lo = std::max(0L, static_cast<long>(std::floor((tip.y() - clear - y0) / cell_ - 0.5)));
  const long j_hi = std::min(ny_ - 1, static_cast<long>(std::ceil((tip.y() + clear - y0) / cell_ - 0.5)));
  const long i_lo = std::max(0L, static_cast<long>(std::floor((tip.x() - clear - x0) / cell_ - 0.5)));
  const long i_hi = std::min(nx_ - 1, static_cast<long>(std::ceil((tip.x() + clear - x0) / cell_ - 0.5)));
  const double clear2 = clear * clear;
  for (long j = j_lo; j <= j_hi; ++j) {
    const double dy = y0 + (j + 0.5) * cell_ - tip.y();
    for (long i = i_lo; i <= i_hi; ++i) {
      const double dx = x0 + (i + 0.5) * cell_ - tip.x();
      if (dx * dx + dy * dy < clear2) {
        double& h = top_[static_cast<std::size_t>(j * nx_ + i)];
        h = std::min(h, tip.z());
      }
    }
  }
}

double StockMaterial::removed_volume_m3() const noexcept {
  double depth_sum = 0.0;
  for (double h : top_) depth_sum += stock_.max_m.z() - std::max(h, stock_.min_m.z());
  return depth_sum * cell_ * cell_;
}

// ---------------------------------------------------------------------------------- schedule

MillingSchedule::MillingSchedule(const MillingModel& model, MillingScheduleOptions options)
    : model_(model), options_(options) {
  constexpr std::string_view origin = "milling schedule options";
  if (options_.segments_per_tooth_pass < 4 || options_.segments_per_tooth_pass > kMaxSegmentsPerToothPass) {
    fail(origin, "segments_per_tooth_pass", options_.segments_per_tooth_pass, "an integer in [4, 10000]");
  }
  if (options_.quadrature_points < 1 || options_.quadrature_points > kMaxQuadraturePoints) {
    fail(origin, "quadrature_points", options_.quadrature_points, "an integer in [1, 8]");
  }
  require_positive(origin, "max_segment_s", options_.max_segment_s, "(s)");
  require_finite(origin, "initial_spindle_angle_rad", options_.initial_spindle_angle_rad);
  angle_step_rad_ = kTwoPi / (model_.parameters().tool.teeth * options_.segments_per_tooth_pass);
  if (options_.track_material) material_.emplace(model_, options_.material_cell_m);
  gauss_legendre(options_.quadrature_points, nodes_, weights_);
}

void MillingSchedule::feed(std::span<const PathSample> samples, std::vector<WrenchSegment>& out) {
  if (finished_) throw std::logic_error("milling schedule: feed() after finish()");
  // Check the whole batch first so that a refused batch leaves the schedule as it was.
  double last_time = knots_.empty() ? -std::numeric_limits<double>::infinity() : knots_.back().sample.time_s;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const PathSample& s = samples[i];
    const std::string where = "milling schedule: sample " + std::to_string(samples_fed_ + i);
    require_finite(where, "time_s", s.time_s);
    if (!(s.time_s > last_time)) {
      fail(where, "time_s", s.time_s, "a time after the previous sample's " + std::to_string(last_time) + " s");
    }
    for (int a = 0; a < 3; ++a) {
      require_finite(where, "position_m[" + std::to_string(a) + "]", s.position_m[a]);
      require_finite(where, "velocity_m_s[" + std::to_string(a) + "]", s.velocity_m_s[a]);
    }
    require_non_negative(where, "spindle_rpm", s.spindle_rpm, "(rpm; the direction is SpindleDirection)");
    last_time = s.time_s;
  }

  for (const PathSample& s : samples) {
    Knot knot;
    knot.sample = s;
    knot.omega_rad_s = spindle_omega(s.spindle_rpm, s.spindle);
    if (knots_.empty()) {
      knot.spindle_angle_rad = options_.initial_spindle_angle_rad;
      segment_start_ = s.time_s;
      if (material_) material_->remove_tool_at(s.position_m);
    } else {
      const Knot& prev = knots_.back();
      knot.spindle_angle_rad = prev.spindle_angle_rad + prev.omega_rad_s * (s.time_s - prev.sample.time_s);
    }
    knots_.push_back(knot);
  }
  samples_fed_ += samples.size();

  emit_ready(false, out);
  // Keep only what the next segment can reach back to: the knot at or before its start.
  const std::size_t first_needed = knot_before(segment_start_);
  if (first_needed > 0) knots_.erase(knots_.begin(), knots_.begin() + static_cast<std::ptrdiff_t>(first_needed));
}

void MillingSchedule::finish(std::vector<WrenchSegment>& out) {
  if (finished_) return;
  emit_ready(true, out);
  finished_ = true;
}

std::size_t MillingSchedule::knot_before(double t) const {
  const auto after = std::upper_bound(knots_.begin(), knots_.end(), t,
                                      [](double time, const Knot& k) { return time < k.sample.time_s; });
  return after == knots_.begin() ? 0 : static_cast<std::size_t>(after - knots_.begin()) - 1;
}

MillingInput MillingSchedule::input_at(double t) const {
  MillingInput in;
  if (knots_.size() == 1) {
    const PathSample& s = knots_.front().sample;
    in.tip_position_m = s.position_m;
    in.velocity_m_s = s.velocity_m_s;
    in.spindle_rpm = s.spindle_rpm;
    in.spindle = s.spindle;
    in.spindle_angle_rad = knots_.front().spindle_angle_rad;
    return in;
  }
  const std::size_t k = std::min(knot_before(t), knots_.size() - 2);
  const Knot& a = knots_[k];
  const Knot& b = knots_[k + 1];
  const double h = b.sample.time_s - a.sample.time_s;
  const double u = std::clamp((t - a.sample.time_s) / h, 0.0, 1.0);
  const double u2 = u * u, u3 = u2 * u;
  // Cubic Hermite through both samples' positions and velocities.
  in.tip_position_m = (2 * u3 - 3 * u2 + 1) * a.sample.position_m + (u3 - 2 * u2 + u) * h * a.sample.velocity_m_s +
                      (-2 * u3 + 3 * u2) * b.sample.position_m + (u3 - u2) * h * b.sample.velocity_m_s;
  in.velocity_m_s = ((6 * u2 - 6 * u) * (a.sample.position_m - b.sample.position_m)) / h +
                    (3 * u2 - 4 * u + 1) * a.sample.velocity_m_s + (3 * u2 - 2 * u) * b.sample.velocity_m_s;
  in.spindle_rpm = a.sample.spindle_rpm;  // held until the next sample
  in.spindle = a.sample.spindle;
  in.spindle_angle_rad = a.spindle_angle_rad + a.omega_rad_s * (t - a.sample.time_s);
  return in;
}

double MillingSchedule::segment_end(bool at_end, bool& reached_boundary) const {
  reached_boundary = false;
  const double target = options_.initial_spindle_angle_rad + static_cast<double>(next_boundary_) * angle_step_rad_;
  const double cap = segment_start_ + options_.max_segment_s;
  for (std::size_t k = knot_before(segment_start_); k + 1 < knots_.size(); ++k) {
    const Knot& a = knots_[k];
    const double t_next = knots_[k + 1].sample.time_s;
    if (a.omega_rad_s > 0.0) {
      const double crossing = a.sample.time_s + (target - a.spindle_angle_rad) / a.omega_rad_s;
      if (crossing <= t_next && crossing <= cap) {
        reached_boundary = true;
        return std::max(crossing, segment_start_);
      }
    }
    if (cap <= t_next) return cap;
  }
  return at_end ? knots_.back().sample.time_s : -1.0;
}

MillingResult MillingSchedule::evaluate_at(double t) const {
  return material_ ? model_.evaluate(input_at(t), *material_) : model_.evaluate(input_at(t));
}

void MillingSchedule::sweep_material(double t0, double t1) {
  if (!material_) return;
  const double travel = (input_at(t1).tip_position_m - input_at(t0).tip_position_m).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(travel / (0.5 * material_->cell_m()))));
  for (int i = 1; i <= steps; ++i) {
    material_->remove_tool_at(input_at(i == steps ? t1 : t0 + (t1 - t0) * i / steps).tip_position_m);
  }
}

MillingWrench MillingSchedule::average(double t0, double t1) const {
  auto mask_at = [this](double t) { return evaluate_at(t).engaged_mask; };
  // Pieces of constant engagement: at most one break per probe gap.
  std::array<double, kEngagementProbes + 1> breaks{};
  std::size_t break_count = 0;
  double left = t0;
  std::uint64_t left_mask = mask_at(t0);
  for (int i = 1; i <= kEngagementProbes; ++i) {
    const double right = i == kEngagementProbes ? t1 : t0 + (t1 - t0) * i / kEngagementProbes;
    const std::uint64_t right_mask = mask_at(right);
    if (right_mask != left_mask) {
      double lo = left, hi = right;
      for (int b = 0; b < kBisections; ++b) {
        const double mid = 0.5 * (lo + hi);
        (mask_at(mid) == left_mask ? lo : hi) = mid;
      }
      breaks[break_count++] = 0.5 * (lo + hi);
    }
    left = right;
    left_mask = right_mask;
  }
  breaks[break_count++] = t1;

  MillingWrench integral = MillingWrench::Zero();
  double piece_start = t0;
  for (std::size_t b = 0; b < break_count; ++b) {
    const double piece = breaks[b] - piece_start;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      integral += (weights_[i] * piece) * evaluate_at(piece_start + nodes_[i] * piece).wrench;
    }
    piece_start = breaks[b];
  }
  return integral / (t1 - t0);
}

void MillingSchedule::emit_ready(bool at_end, std::vector<WrenchSegment>& out) {
  if (knots_.empty()) return;
  for (;;) {
    bool reached = false;
    const double end = segment_end(at_end, reached);
    if (end < segment_start_) break;  // not covered yet (or −1)
    if (end > segment_start_) {
      out.push_back(WrenchSegment{segment_start_, end - segment_start_, average(segment_start_, end)});
      sweep_material(segment_start_, end);
      segment_start_ = end;
    }
    if (reached) {
      ++next_boundary_;
    } else if (end >= knots_.back().sample.time_s) {
      break;  // at_end: the last sample is reached
    }
  }
}

}  // namespace hil::supervisor
