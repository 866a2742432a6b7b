#include "hil/planner/plan.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

namespace hil::planner {

MachineLimits limits_for(std::string_view robot_name) {
  MachineLimits m;
  if (robot_name == "arrow") {
    // ILM12-060 linear motors reach 15 m/s and 2500 N; the path limits keep the IDM forces of
    // the ~100 kg moving parts well inside that, leaving the rest to the feedback.
    m.rapid_speed = 0.5;
    m.max_feed = 0.5;
    m.path_acceleration = 5.0;
    m.path_jerk = 200.0;
    m.normal_acceleration = 5.0;
    return m;
  }
  if (robot_name == "spider4") {
    // The fastest forward speed of the SPIDER4 paper is 24000 mm/min = 0.4 m/s (case study 2).
    m.rapid_speed = 0.4;
    m.max_feed = 0.4;
    m.path_acceleration = 2.0;
    m.path_jerk = 40.0;
    m.normal_acceleration = 2.0;
    return m;
  }
  throw std::invalid_argument("machine limits: unknown robot '" + std::string(robot_name) +
                              "': expected 'arrow' or 'spider4'");
}

PlanError::PlanError(std::string file, int line, std::string what)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + what), file_(std::move(file)), line_(line) {}

Plan::Plan(std::string source, PlanParameters params, std::vector<PlannedSegment> segments)
    : source_(std::move(source)), params_(params), segments_(std::move(segments)) {
  if (!(params_.period_s > 0.0)) throw std::invalid_argument("plan: expected a positive period_s");
  double t = 0.0;
  for (PlannedSegment& s : segments_) {
    s.start_time = t;
    t += s.profile.duration();
  }
  duration_ = t;
  const double steps = duration_ / params_.period_s;
  const auto whole = static_cast<std::size_t>(std::floor(steps + 1e-9));
  sample_count_ = whole + 1 + ((steps - static_cast<double>(whole)) > 1e-9 ? 1 : 0);
}

double Plan::max_deviation() const {
  double m = 0.0;
  for (const PlannedSegment& s : segments_) m = std::max(m, s.max_deviation);
  return m;
}

double Plan::path_length() const {
  double l = 0.0;
  for (const PlannedSegment& s : segments_) l += s.length;
  return l;
}

namespace {

constexpr int kCheckGrid = 16;      // deviation/curvature checks per span
constexpr int kMaxRefinements = 40;
constexpr double kMinSpan = 1e-7;   // m: spans are not split below this
constexpr double kMinMoveLength = 1e-9;
constexpr double kMaxMoveLength = 10.0;  // m; both robots' workspaces are under 1 m

struct PointRef {
  int move;
  double u;
};

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Distance from p to the programmed move for parameters in [u0, u1].
double distance_to_move(const ProgramMove& mv, const Eigen::Vector3d& p, double u0, double u1) {
  if (mv.kind != MoveKind::arc) {
    const Eigen::Vector3d d = mv.end - mv.start;
    const double u = std::clamp((p - mv.start).dot(d) / d.squaredNorm(), u0, u1);
    return (mv.start + u * d - p).norm();
  }
  // Golden-section search: the squared distance to a short piece of helix is unimodal.
  constexpr double g = 0.6180339887498949;
  double a = u0, b = u1;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = (mv.point_at(c) - p).squaredNorm(), fd = (mv.point_at(d) - p).squaredNorm();
  for (int k = 0; k < 40 && (b - a) > 1e-12; ++k) {
    if (fc < fd) {
      b = d; d = c; fd = fc; c = b - g * (b - a); fc = (mv.point_at(c) - p).squaredNorm();
    } else {
      a = c; c = d; fc = fd; d = a + g * (b - a); fd = (mv.point_at(d) - p).squaredNorm();
    }
  }
  return std::sqrt(std::min({fc, fd, (mv.point_at(u0) - p).squaredNorm(), (mv.point_at(u1) - p).squaredNorm()}));
}

double programmed_curvature(const ProgramMove& mv) {
  if (mv.kind != MoveKind::arc) return 0.0;
  const double r = std::max(mv.radius, mv.end_radius);
  const double pitch = mv.sweep != 0.0 ? mv.rise / mv.sweep : 0.0;  // helix: κ = r / (r² + c²)
  return r / (r * r + pitch * pitch);
}

class SegmentBuilder {
 public:
  SegmentBuilder(const GcodeProgram& program, const PlanParameters& params) : prog_(program), par_(params) {}

  // Feed moves [first, last] that share feed and spindle and have no sharp corner.
  void build_feed_run(int first, int last, std::vector<PlannedSegment>& out) {
    const ProgramMove& head = prog_.moves[static_cast<std::size_t>(first)];
    double speed = head.feed * par_.path.feed_override;
    std::vector<std::pair<int, int>> todo{{first, last}};
    while (!todo.empty()) {
      const auto [a, b] = todo.back();
      todo.pop_back();
      PlannedSegment seg;
      int split_after = -1;
      build_spline(a, b, speed, seg, split_after);
      if (split_after >= 0) {
        // Process in program order: the later half waits on the stack.
        todo.emplace_back(split_after + 1, b);
        todo.emplace_back(a, split_after);
        continue;
      }
      out.push_back(std::move(seg));
    }
  }

  void build_rapid(int index, std::vector<PlannedSegment>& out) {
    const ProgramMove& mv = prog_.moves[static_cast<std::size_t>(index)];
    PlannedSegment seg;
    seg.spline = NaturalCubicSpline({mv.start, mv.end});
    seg.rapid = true;
    seg.requested_speed = par_.limits.rapid_speed;
    finish(seg, {mv.line}, par_.limits.rapid_speed);
    out.push_back(std::move(seg));
  }

 private:
  void finish(PlannedSegment& seg, const std::vector<int>& lines, double speed) {
    const int n = seg.spline.spans();
    seg.span_start.resize(static_cast<std::size_t>(n));
    seg.span_length.resize(static_cast<std::size_t>(n));
    seg.span_line = lines;
    double s = 0.0;
    for (int i = 0; i < n; ++i) {
      seg.span_start[static_cast<std::size_t>(i)] = s;
      const double l = seg.spline.arc_length(i, seg.spline.span(i).h);
      seg.span_length[static_cast<std::size_t>(i)] = l;
      s += l;
    }
    seg.length = s;
    seg.profile = SCurveProfile(s, speed, par_.limits.path_acceleration, par_.limits.path_jerk);
  }

  void initial_points(int a, int b, std::vector<PointRef>& refs) const {
    refs.clear();
    refs.push_back({a, 0.0});
    for (int m = a; m <= b; ++m) {
      const ProgramMove& mv = prog_.moves[static_cast<std::size_t>(m)];
      double pieces = std::ceil(mv.length() / par_.path.max_point_spacing);
      if (mv.kind == MoveKind::arc) {
        const double r = std::max(mv.radius, mv.end_radius);
        const double ratio = std::clamp(1.0 - par_.path.chord_tolerance / r, -1.0, 1.0);
        const double step = std::min(2.0 * std::acos(ratio), std::numbers::pi / 4.0);  // sagitta ≤ chord_tolerance
        pieces = std::max(pieces, std::ceil(std::abs(mv.sweep) / step));
      }
      const int n = static_cast<int>(std::clamp(pieces, 1.0, 1e6));
      for (int k = 1; k <= n; ++k) refs.push_back({m, static_cast<double>(k) / n});
    }
  }

  [[nodiscard]] Eigen::Vector3d point(const PointRef& r) const {
    const ProgramMove& mv = prog_.moves[static_cast<std::size_t>(r.move)];
    if (r.u >= 1.0) return mv.end;  // junctions are the programmed end points exactly
    if (r.u <= 0.0) return mv.start;
    return mv.point_at(r.u);
  }

  // Span i goes from refs[i] to refs[i+1] and lies on the move of refs[i+1].
  static std::pair<double, double> span_range(const std::vector<PointRef>& refs, std::size_t i) {
    const double u1 = refs[i + 1].u;
    const double u0 = refs[i].move == refs[i + 1].move ? refs[i].u : 0.0;
    return {u0, u1};
  }

  // Junction (index of the move that ends there) nearest to span i with a real corner, or -1.
  int nearest_corner(const std::vector<PointRef>& refs, std::size_t span, int a, int b) const {
    int best = -1;
    std::size_t best_dist = 0;
    for (std::size_t d = 0; d < refs.size(); ++d) {
      for (const std::size_t idx : {span + 1 + d, span >= d ? span - d : refs.size()}) {
        if (idx >= refs.size()) continue;
        const PointRef& r = refs[idx];
        if (r.u < 1.0 || r.move >= b || r.move < a) continue;
        const ProgramMove& m0 = prog_.moves[static_cast<std::size_t>(r.move)];
        const ProgramMove& m1 = prog_.moves[static_cast<std::size_t>(r.move + 1)];
        if (angle_between(m0.tangent_at(1.0), m1.tangent_at(0.0)) < 1e-9) continue;
        if (best < 0 || d < best_dist) { best = r.move; best_dist = d; }
      }
      if (best >= 0) break;
    }
    return best;
  }

  void build_spline(int a, int b, double& speed, PlannedSegment& seg, int& split_after) {
    std::vector<PointRef> refs;
    initial_points(a, b, refs);
    std::vector<Eigen::Vector3d> pts;
    std::vector<double> dev;
    for (int iter = 0;; ++iter) {
      pts.resize(refs.size());
      for (std::size_t i = 0; i < refs.size(); ++i) pts[i] = point(refs[i]);
      seg.spline = NaturalCubicSpline(pts);
      const std::size_t n = refs.size() - 1;
      dev.assign(n, 0.0);
      std::vector<bool> refine(n, false);
      bool any = false;
      std::size_t worst = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const auto [u0, u1] = span_range(refs, i);
        const double w = u1 - u0;
        const ProgramMove& mv = prog_.moves[static_cast<std::size_t>(refs[i + 1].move)];
        const double h = seg.spline.span(static_cast<int>(i)).h;
        for (int j = 1; j < kCheckGrid; ++j) {
          const Eigen::Vector3d p = seg.spline.position(static_cast<int>(i), h * j / kCheckGrid);
          dev[i] = std::max(dev[i], distance_to_move(mv, p, std::max(0.0, u0 - w), std::min(1.0, u1 + w)));
        }
        if (dev[i] > dev[worst]) worst = i;
        if (dev[i] > par_.path.path_tolerance) {
          any = true;
          for (std::size_t k = (i > 0 ? i - 1 : 0); k <= std::min(n - 1, i + 1); ++k) refine[k] = true;
        }
      }
      if (!any) break;
      const int line = prog_.moves[static_cast<std::size_t>(refs[worst + 1].move)].line;
      if (iter >= kMaxRefinements) {
        const int corner = nearest_corner(refs, worst, a, b);
        if (corner >= 0) { split_after = corner; return; }
        std::ostringstream os;
        os << "the spline cannot follow the programmed path within " << par_.path.path_tolerance * 1e3
           << " mm (deviation " << dev[worst] * 1e3 << " mm)";
        throw PlanError(prog_.source, line, os.str());
      }
      std::vector<PointRef> next;
      next.reserve(refs.size() * 2);
      next.push_back(refs[0]);
      for (std::size_t i = 0; i < n; ++i) {
        if (refine[i] && seg.spline.span(static_cast<int>(i)).h > 2.0 * kMinSpan) {
          const auto [u0, u1] = span_range(refs, i);
          next.push_back({refs[i + 1].move, 0.5 * (u0 + u1)});
        }
        next.push_back(refs[i + 1]);
      }
      if (next.size() == refs.size()) {  // nothing left to split: stop at the nearest corner instead
        const int corner = nearest_corner(refs, worst, a, b);
        if (corner >= 0) { split_after = corner; return; }
        throw PlanError(prog_.source, line, "the spline cannot follow the programmed path within tolerance");
      }
      refs = std::move(next);
    }

    // Curvature at cruise: v²κ within the normal-acceleration limit.
    const std::size_t n = refs.size() - 1;
    double kmax = 0.0;
    std::size_t kworst = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double h = seg.spline.span(static_cast<int>(i)).h;
      for (int j = 0; j <= kCheckGrid; ++j) {
        const double t = h * j / kCheckGrid;
        const Eigen::Vector3d d1 = seg.spline.first(static_cast<int>(i), t);
        const Eigen::Vector3d d2 = seg.spline.second(static_cast<int>(i), t);
        const double k = d1.cross(d2).norm() / std::pow(d1.norm(), 3);
        if (k > kmax) { kmax = k; kworst = i; }
      }
    }
    const double a_n = par_.limits.normal_acceleration;
    if (speed * speed * kmax > a_n) {
      const ProgramMove& mv = prog_.moves[static_cast<std::size_t>(refs[kworst + 1].move)];
      const bool blending = kmax > 1.05 * programmed_curvature(mv);
      const int corner = blending ? nearest_corner(refs, kworst, a, b) : -1;
      if (corner >= 0) { split_after = corner; return; }
      seg.speed_lowered_for_curvature = true;
    }
    double v = speed;
    if (seg.speed_lowered_for_curvature) v = std::sqrt(a_n / kmax);
    seg.max_deviation = *std::max_element(dev.begin(), dev.end());
    seg.max_curvature = kmax;
    const ProgramMove& head = prog_.moves[static_cast<std::size_t>(a)];
    seg.requested_speed = speed;
    seg.cutting = head.spindle != SpindleState::off;
    std::vector<int> lines(n);
    for (std::size_t i = 0; i < n; ++i) lines[i] = prog_.moves[static_cast<std::size_t>(refs[i + 1].move)].line;
    finish(seg, lines, v);
  }

  const GcodeProgram& prog_;
  const PlanParameters& par_;
};

}  // namespace

std::shared_ptr<const Plan> plan_program(const GcodeProgram& program, const PlanParameters& params) {
  const PathOptions& o = params.path;
  const MachineLimits& l = params.limits;
  if (!(o.chord_tolerance > 0) || !(o.path_tolerance > 0) || !(o.max_point_spacing > 0) || !(o.feed_override > 0) ||
      !(o.corner_angle_deg >= 0) || !(l.rapid_speed > 0) || !(l.max_feed > 0) || !(l.path_acceleration > 0) ||
      !(l.path_jerk > 0) || !(l.normal_acceleration > 0) || !(params.period_s > 0)) {
    throw std::invalid_argument("plan parameters: every tolerance, limit, the feed override and the period must be positive");
  }
  const double corner = o.corner_angle_deg * std::numbers::pi / 180.0;
  std::vector<ProgramMove> moves;
  for (const ProgramMove& mv : program.moves) {
    if (!(mv.length() <= kMaxMoveLength)) {
      throw PlanError(program.source, mv.line, "a move longer than " + std::to_string(kMaxMoveLength) +
                                                   " m: no machine here reaches that far");
    }
    if (mv.length() < kMinMoveLength) continue;
    if (mv.kind != MoveKind::rapid && mv.feed * o.feed_override > l.max_feed * (1.0 + 1e-12)) {
      std::ostringstream os;
      os << "feed " << mv.feed * 60e3 << " mm/min";
      if (o.feed_override != 1.0) os << " x override " << o.feed_override;
      os << " exceeds the machine's maximum feed " << l.max_feed * 60e3 << " mm/min";
      throw PlanError(program.source, mv.line, os.str());
    }
    moves.push_back(mv);
  }
  GcodeProgram kept{program.source, std::move(moves), program.lines_read, program.ended};
  SegmentBuilder builder(kept, params);
  std::vector<PlannedSegment> segments;
  const int count = static_cast<int>(kept.moves.size());
  for (int i = 0; i < count;) {
    const ProgramMove& mv = kept.moves[static_cast<std::size_t>(i)];
    if (mv.kind == MoveKind::rapid) {
      builder.build_rapid(i, segments);
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < count) {
      const ProgramMove& cur = kept.moves[static_cast<std::size_t>(j)];
      const ProgramMove& nxt = kept.moves[static_cast<std::size_t>(j + 1)];
      if (nxt.kind == MoveKind::rapid || nxt.feed != cur.feed || nxt.spindle != cur.spindle ||
          nxt.spindle_rpm != cur.spindle_rpm || angle_between(cur.tangent_at(1.0), nxt.tangent_at(0.0)) > corner)
        break;
      ++j;
    }
    builder.build_feed_run(i, j, segments);
    i = j + 1;
  }
  return std::make_shared<const Plan>(program.source, params, std::move(segments));
}

PathSampler::PathSampler(std::shared_ptr<const Plan> plan) : plan_(std::move(plan)) {
  if (!plan_) throw std::invalid_argument("path sampler: expected a plan");
}

void PathSampler::sample(std::size_t k, PathSample& out) noexcept {
  at_time(std::min(static_cast<double>(k) * plan_->period(), plan_->duration()), out);
  out.index = k;
}

void PathSampler::at_time(double t, PathSample& out) noexcept {
  const auto& segs = plan_->segments();
  out.time = t;
  if (segs.empty()) {
    out.position.setZero();
    out.velocity.setZero();
    out.acceleration.setZero();
    out.path = PathState{};
    out.curvature = 0.0;
    out.line = 0;
    out.segment = 0;
    return;
  }
  if (segment_ >= segs.size()) segment_ = 0;
  while (segment_ > 0 && t < segs[segment_].start_time) { --segment_; span_ = 0; }
  while (segment_ + 1 < segs.size() && t >= segs[segment_ + 1].start_time) { ++segment_; span_ = 0; }
  const PlannedSegment& seg = segs[segment_];
  const PathState st = seg.profile.at(t - seg.start_time);
  const int n = seg.spline.spans();
  span_ = std::clamp(span_, 0, n - 1);
  const auto start = [&](int i) { return seg.span_start[static_cast<std::size_t>(i)]; };
  while (span_ > 0 && st.s < start(span_)) --span_;
  while (span_ + 1 < n && st.s >= start(span_ + 1)) ++span_;
  const double len = seg.span_length[static_cast<std::size_t>(span_)];
  const double tau = seg.spline.parameter_at_length(span_, st.s - start(span_), len);
  const Eigen::Vector3d d1 = seg.spline.first(span_, tau);
  const Eigen::Vector3d d2 = seg.spline.second(span_, tau);
  const double speed = d1.norm();
  const Eigen::Vector3d tangent = d1 / speed;
  // d²P/ds² from the parametric derivatives: the part of P'' normal to the tangent, / |P'|².
  const Eigen::Vector3d normal = (d2 - d2.dot(tangent) * tangent) / (speed * speed);
  out.position = seg.spline.position(span_, tau);
  out.velocity = st.v * tangent;
  out.acceleration = st.a * tangent + st.v * st.v * normal;
  out.path = st;
  out.curvature = normal.norm();
  out.line = seg.span_line[static_cast<std::size_t>(span_)];
  out.segment = static_cast<int>(segment_);
  out.rapid = seg.rapid;
  out.cutting = seg.cutting;
}

}  // namespace hil::planner
