#include "hil/planner/gcode.hpp"

#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>

namespace hil::planner {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Axis indices of a plane: (u, v) span it, w is its normal; (u, v, w) is right-handed,
// so "counterclockwise seen from +w" is a positive rotation about w (RS274/NGC).
struct PlaneAxes {
  int u, v, w;
};
PlaneAxes axes_of(ArcPlane plane) {
  switch (plane) {
    case ArcPlane::xy: return {0, 1, 2};
    case ArcPlane::zx: return {2, 0, 1};
    case ArcPlane::yz: return {1, 2, 0};
  }
  return {0, 1, 2};
}

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

struct Word {
  char letter = 0;
  double value = 0.0;
  int column = 0;    // 1-based
  std::string text;  // as written, for messages
};

class LineParser {
 public:
  LineParser(std::string_view line, const std::string& file, int line_no)
      : line_(line), file_(file), line_no_(line_no) {}

  std::vector<Word> words() {
    std::vector<Word> out;
    std::size_t i = 0;
    const auto skip_space = [&] {
      while (i < line_.size() && (line_[i] == ' ' || line_[i] == '\t')) ++i;
    };
    // A lone "%" marks the start or end of a tape.
    {
      std::size_t j = 0;
      while (j < line_.size() && (line_[j] == ' ' || line_[j] == '\t')) ++j;
      if (j < line_.size() && line_[j] == '%') {
        std::size_t k = j + 1;
        while (k < line_.size() && (line_[k] == ' ' || line_[k] == '\t')) ++k;
        if (k == line_.size()) return out;
        throw error(static_cast<int>(j), "%", "'%' alone on its line (tape delimiter)");
      }
    }
    while (true) {
      skip_space();
      if (i >= line_.size()) break;
      const char c = line_[i];
      if (c == ';') break;
      if (c == '(') {
        const std::size_t close = line_.find(')', i + 1);
        if (close == std::string_view::npos) throw error(static_cast<int>(i), "(", "a ')' closing this comment");
        const std::size_t nested = line_.find('(', i + 1);
        if (nested != std::string_view::npos && nested < close)
          throw error(static_cast<int>(nested), "(", "no nested comment inside a '(' comment");
        i = close + 1;
        continue;
      }
      if (c == ')') throw error(static_cast<int>(i), ")", "a ')' only after a '('");
      if (!std::isalpha(static_cast<unsigned char>(c))) {
        throw error(static_cast<int>(i), std::string(1, c), "a word: a letter followed by a number");
      }
      Word w;
      w.letter = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      w.column = static_cast<int>(i) + 1;
      const std::size_t word_start = i;
      ++i;
      skip_space();
      const std::size_t num_start = i;
      if (i < line_.size() && (line_[i] == '+' || line_[i] == '-')) ++i;
      std::size_t digits = 0;
      while (i < line_.size() && std::isdigit(static_cast<unsigned char>(line_[i]))) ++i, ++digits;
      if (i < line_.size() && line_[i] == '.') {
        ++i;
        while (i < line_.size() && std::isdigit(static_cast<unsigned char>(line_[i]))) ++i, ++digits;
      }
      if (digits == 0) {
        const std::string seen = num_start < line_.size() ? std::string(1, line_[num_start]) : "end of line";
        throw error(static_cast<int>(word_start), std::string(1, w.letter),
                    std::string("a number after '") + w.letter + "' (found " + seen + ")");
      }
      std::string number(line_.substr(num_start, i - num_start));
      w.value = std::strtod(number.c_str(), nullptr);
      w.text = std::string(1, w.letter) + number;
      if (!std::isfinite(w.value)) throw error(static_cast<int>(word_start), w.text, "a finite number");
      out.push_back(std::move(w));
    }
    return out;
  }

  [[nodiscard]] GcodeError error(int zero_based_column, std::string word, std::string expected) const {
    return GcodeError(file_, line_no_, zero_based_column + 1, std::move(word), std::move(expected));
  }

 private:
  std::string_view line_;
  const std::string& file_;
  int line_no_;
};

enum class Motion { none, rapid, linear, arc_cw, arc_ccw };

// What a CNC remembers from line to line.
struct ModalState {
  Motion motion = Motion::none;
  ArcPlane plane = ArcPlane::xy;
  double unit_m = 1e-3;  // G21
  bool incremental = false;
  double feed = 0.0;     // m/s, 0 = none yet
  double spindle_rpm = 0.0;
  SpindleState spindle = SpindleState::off;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// G codes refused, with the reason each one would change the path (or is simply not implemented).
std::optional<std::string> refusal_for_g(int code10) {
  switch (code10) {
    case 410: case 411: case 420: case 421:
      return "no cutter radius compensation (G41/G42 offset the path by the tool radius; "
             "program the tool-centre path instead)";
    case 430: case 431: case 432: case 440:
      return "no tool length compensation (G43/G44 shift the path along the tool axis)";
    case 550: case 560: case 570: case 580: case 590: case 591: case 592: case 593:
      return "G54 only: another work offset would move the program, which the planner's placement "
             "does instead";
    case 920: case 921: case 922: case 923: return "no G92 coordinate offsets (they move the program)";
    case 280: case 281: case 300: case 301: return "no G28/G30 home moves (their path goes through stored points)";
    case 530: return "no G53 machine-coordinate moves";
    case 40: return "no G4 dwell";
    case 930: case 950: return "feed in units per minute (G94) only";
    case 610: case 611: case 640: return "no path-control mode words (G61/G64): corners follow the planner's stated rule";
    case 901: return "incremental arc centres (G91.1) only";
    default: break;
  }
  if (code10 >= 730 && code10 <= 890 && code10 != 800) return "no canned cycles (G73-G89)";
  return std::nullopt;
}

std::string m_refusal(int code) {
  switch (code) {
    case 0: case 1: case 60: return "no program pause (M0/M1/M60)";
    case 6: return "no tool change M6 (one tool; a new length would change the path)";
    case 7: case 8: case 9: return "no coolant control M7/M8/M9";
    case 98: case 99: return "no subprograms M98/M99";
    default: return "one of M2 M3 M4 M5 M30";
  }
}

std::string letter_refusal(char letter) {
  switch (letter) {
    case 'A': case 'B': case 'C': case 'U': case 'V': case 'W':
      return "X/Y/Z only: no rotary or secondary axes (the tool orientation is set by the placement)";
    case 'D': return "no cutter compensation offset D (cutter compensation changes the path)";
    case 'H': return "no tool length offset H (it changes the path)";
    case 'T': return "no tool selection T (one tool; a tool change would change the path)";
    case 'P': case 'Q': case 'L': return "no P/Q/L parameters (their G codes, dwell, cycles, offsets, are not supported)";
    case 'O': return "no O-word subprograms";
    case 'E': return "no E word";
    default: return "a word of G M N F S X Y Z I J K R";
  }
}

}  // namespace

GcodeError::GcodeError(std::string file, int line, int column, std::string word, std::string expected)
    : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": '" + word +
                         "': expected " + expected),
      file_(std::move(file)),
      line_(line),
      column_(column),
      word_(std::move(word)),
      expected_(std::move(expected)) {}

Eigen::Vector3d ProgramMove::point_at(double u) const {
  if (kind != MoveKind::arc) return start + u * (end - start);
  const PlaneAxes ax = axes_of(plane);
  const double theta = start_angle + u * sweep;
  const double r = radius + u * (end_radius - radius);
  Eigen::Vector3d p = centre;
  p[ax.u] += r * std::cos(theta);
  p[ax.v] += r * std::sin(theta);
  p[ax.w] += u * rise;
  return p;
}

Eigen::Vector3d ProgramMove::tangent_at(double u) const {
  if (kind != MoveKind::arc) return (end - start).normalized();
  const PlaneAxes ax = axes_of(plane);
  const double theta = start_angle + u * sweep;
  const double r = radius + u * (end_radius - radius);
  const double dr = end_radius - radius;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  d[ax.u] = dr * std::cos(theta) - r * sweep * std::sin(theta);
  d[ax.v] = dr * std::sin(theta) + r * sweep * std::cos(theta);
  d[ax.w] = rise;
  return d.normalized();
}

double ProgramMove::length() const {
  if (kind != MoveKind::arc) return (end - start).norm();
  return std::hypot(0.5 * (radius + end_radius) * sweep, rise);  // exact for a helix; the radius blend is < 5 um
}

GcodeProgram parse_gcode(std::string_view text, const std::string& source_name) {
  GcodeProgram program;
  program.source = source_name;
  ModalState st;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size() && !program.ended) {
    if (pos == text.size()) break;
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\0') != std::string_view::npos) {
      throw GcodeError(source_name, line_no, static_cast<int>(line.find('\0')) + 1, "\\0", "text, not a NUL byte");
    }
    LineParser parser(line, source_name, line_no);
    const std::vector<Word> words = parser.words();
    if (words.empty()) continue;

    const auto fail = [&](const Word& w, const std::string& expected) {
      return GcodeError(source_name, line_no, w.column, w.text, expected);
    };

    // Sort the words of this block into what they do, refusing conflicts and unsupported words.
    const Word* motion_word = nullptr;
    Motion motion = Motion::none;
    std::optional<ArcPlane> plane;
    const Word* plane_word = nullptr;
    std::optional<double> units;
    const Word* units_word = nullptr;
    std::optional<bool> incremental;
    const Word* distance_word = nullptr;
    const Word* feed_word = nullptr;
    const Word* speed_word = nullptr;
    const Word* spindle_word = nullptr;
    std::optional<SpindleState> spindle;
    const Word* end_word = nullptr;
    std::array<const Word*, 3> axis{nullptr, nullptr, nullptr};     // X Y Z
    std::array<const Word*, 3> offset{nullptr, nullptr, nullptr};   // I J K
    const Word* radius_word = nullptr;
    int block_number = -1;

    for (std::size_t k = 0; k < words.size(); ++k) {
      const Word& w = words[k];
      switch (w.letter) {
        case 'N': {
          if (k != 0) throw fail(w, "the N line number first on its line");
          if (w.value < 0 || w.value != std::floor(w.value)) throw fail(w, "a non-negative integer line number");
          block_number = static_cast<int>(std::min(w.value, 2.0e9));
          break;
        }
        case 'G': {
          const double scaled = w.value * 10.0;
          const int code10 = static_cast<int>(std::lround(scaled));
          if (w.value < 0 || std::abs(scaled - code10) > 1e-6 || w.value > 1000)
            throw fail(w, "a G code number such as G1 or G91.1");
          if (const auto why = refusal_for_g(code10)) throw fail(w, *why);
          const auto set_once = [&](const Word*& slot, const char* group) {
            if (slot != nullptr) throw fail(w, std::string("one ") + group + " word per line (already " + slot->text + ")");
            slot = &w;
          };
          switch (code10) {
            case 0: set_once(motion_word, "motion"); motion = Motion::rapid; break;
            case 10: set_once(motion_word, "motion"); motion = Motion::linear; break;
            case 20: set_once(motion_word, "motion"); motion = Motion::arc_cw; break;
            case 30: set_once(motion_word, "motion"); motion = Motion::arc_ccw; break;
            case 170: set_once(plane_word, "plane"); plane = ArcPlane::xy; break;
            case 180: set_once(plane_word, "plane"); plane = ArcPlane::zx; break;
            case 190: set_once(plane_word, "plane"); plane = ArcPlane::yz; break;
            case 200: set_once(units_word, "units"); units = 0.0254; break;
            case 210: set_once(units_word, "units"); units = 1e-3; break;
            case 900: set_once(distance_word, "distance mode"); incremental = false; break;
            case 910: set_once(distance_word, "distance mode"); incremental = true; break;
            // Leave the path unchanged: G94 is the only feed mode, G54 the only work offset
            // (= the placement), G91.1 the only arc-centre mode, G40/G49/G80 cancel what is never on.
            case 940: case 540: case 911: case 400: case 490: case 800: break;
            default:
              throw fail(w, "a supported G code (G0 G1 G2 G3 G17 G18 G19 G20 G21 G40 G49 G54 G80 G90 G91 G91.1 G94)");
          }
          break;
        }
        case 'M': {
          if (w.value < 0 || w.value != std::floor(w.value) || w.value > 1000) throw fail(w, "an integer M code");
          const int code = static_cast<int>(w.value);
          if (code == 3 || code == 4 || code == 5) {
            if (spindle_word != nullptr) throw fail(w, "one spindle word per line (already " + spindle_word->text + ")");
            spindle_word = &w;
            spindle = code == 3 ? SpindleState::clockwise : code == 4 ? SpindleState::counterclockwise : SpindleState::off;
          } else if (code == 2 || code == 30) {
            end_word = &w;
          } else {
            throw fail(w, m_refusal(code));
          }
          break;
        }
        case 'F':
          if (feed_word != nullptr) throw fail(w, "one F word per line");
          if (!(w.value > 0.0)) throw fail(w, "a positive feed rate");
          feed_word = &w;
          break;
        case 'S':
          if (speed_word != nullptr) throw fail(w, "one S word per line");
          if (w.value < 0.0) throw fail(w, "a non-negative spindle speed");
          speed_word = &w;
          break;
        case 'X': case 'Y': case 'Z': {
          const Word*& slot = axis[static_cast<std::size_t>(w.letter - 'X')];
          if (slot != nullptr) throw fail(w, std::string("one ") + w.letter + " word per line");
          slot = &w;
          break;
        }
        case 'I': case 'J': case 'K': {
          const Word*& slot = offset[static_cast<std::size_t>(w.letter - 'I')];
          if (slot != nullptr) throw fail(w, std::string("one ") + w.letter + " word per line");
          slot = &w;
          break;
        }
        case 'R':
          if (radius_word != nullptr) throw fail(w, "one R word per line");
          radius_word = &w;
          break;
        default:
          throw fail(w, letter_refusal(w.letter));
      }
    }

    // Execute in a fixed order (see gcode.hpp).
    if (units) st.unit_m = *units;
    if (feed_word) st.feed = feed_word->value * st.unit_m / 60.0;
    if (speed_word) st.spindle_rpm = speed_word->value;
    if (spindle) st.spindle = *spindle;
    if (plane) st.plane = *plane;
    if (incremental) st.incremental = *incremental;
    if (motion_word) st.motion = motion;

    const bool has_axis = axis[0] || axis[1] || axis[2];
    const bool has_arc_words = offset[0] || offset[1] || offset[2] || radius_word;
    const Word* first_axis = nullptr;
    for (const Word* a : axis)
      if (a && (!first_axis || a->column < first_axis->column)) first_axis = a;

    if (has_arc_words && st.motion != Motion::arc_cw && st.motion != Motion::arc_ccw) {
      const Word* w = radius_word;
      for (const Word* o : offset)
        if (o && (!w || o->column < w->column)) w = o;
      throw fail(*w, "I/J/K/R only with G2/G3 in effect");
    }
    if (has_axis && st.motion == Motion::none)
      throw fail(*first_axis, "a motion mode (G0 G1 G2 G3) on this or an earlier line before axis words");

    const bool is_arc = st.motion == Motion::arc_cw || st.motion == Motion::arc_ccw;
    // G2/G3 with only centre words is a full circle; without any word it just sets the mode.
    const bool moves_now = has_axis || (is_arc && has_arc_words);
    if (moves_now) {
      const Word& where = motion_word ? *motion_word : first_axis ? *first_axis : words.front();
      Eigen::Vector3d target = st.position;
      for (int i = 0; i < 3; ++i) {
        if (!axis[static_cast<std::size_t>(i)]) continue;
        const double v = axis[static_cast<std::size_t>(i)]->value * st.unit_m;
        target[i] = st.incremental ? st.position[i] + v : v;
      }
      ProgramMove mv;
      mv.start = st.position;
      mv.end = target;
      mv.line = line_no;
      mv.block_number = block_number;
      mv.spindle = st.spindle;
      mv.spindle_rpm = st.spindle_rpm;
      if (st.motion == Motion::rapid) {
        mv.kind = MoveKind::rapid;
      } else {
        if (st.feed <= 0.0) throw fail(where, "a feed rate F on this or an earlier line for G1/G2/G3");
        mv.feed = st.feed;
        mv.kind = is_arc ? MoveKind::arc : MoveKind::linear;
      }
      if (is_arc) {
        const PlaneAxes ax = axes_of(st.plane);
        const std::array<int, 3> plane_index{ax.u, ax.v, ax.w};
        const char* plane_name = st.plane == ArcPlane::xy ? "G17 (XY)" : st.plane == ArcPlane::zx ? "G18 (ZX)" : "G19 (YZ)";
        const std::array<char, 3> offset_letter{'I', 'J', 'K'};
        // An offset word along the plane normal is not a centre offset.
        if (offset[static_cast<std::size_t>(ax.w)]) {
          throw fail(*offset[static_cast<std::size_t>(ax.w)],
                     std::string("centre offsets ") + offset_letter[static_cast<std::size_t>(ax.u)] + "/" +
                         offset_letter[static_cast<std::size_t>(ax.v)] + " of the " + plane_name + " plane");
        }
        const bool has_offset = offset[static_cast<std::size_t>(ax.u)] || offset[static_cast<std::size_t>(ax.v)];
        if (has_offset && radius_word) throw fail(*radius_word, "either I/J/K centre offsets or R, not both");
        if (!has_offset && !radius_word) throw fail(where, std::string("I/J/K centre offsets or R for an arc in ") + plane_name);
        const double su = mv.start[ax.u], sv = mv.start[ax.v];
        const double eu = mv.end[ax.u], ev = mv.end[ax.v];
        double cu = 0.0, cv = 0.0;
        const bool ccw = st.motion == Motion::arc_ccw;
        if (has_offset) {
          const Word* ou = offset[static_cast<std::size_t>(ax.u)];
          const Word* ov = offset[static_cast<std::size_t>(ax.v)];
          cu = su + (ou ? ou->value * st.unit_m : 0.0);
          cv = sv + (ov ? ov->value * st.unit_m : 0.0);
        } else {
          const double r = radius_word->value * st.unit_m;
          const double du = eu - su, dv = ev - sv;
          const double chord = std::hypot(du, dv);
          if (chord < 1e-12)
            throw fail(*radius_word, "I/J/K for a full circle: R cannot describe an arc that ends where it starts");
          if (std::abs(r) < 1e-12) throw fail(*radius_word, "a non-zero radius");
          const double half = chord / 2.0;
          if (half > std::abs(r) * (1.0 + 1e-6) + kArcRadiusMismatchTolerance) {
            throw fail(*radius_word, "a radius of at least half the chord (" + format_number(half / st.unit_m) + ")");
          }
          const double h = std::sqrt(std::max(r * r - half * half, 0.0));
          // Left of travel for a counterclockwise short arc; R < 0 asks for the long arc.
          const double side = (ccw ? 1.0 : -1.0) * (r > 0 ? 1.0 : -1.0);
          cu = (su + eu) / 2.0 - side * h * dv / chord;
          cv = (sv + ev) / 2.0 + side * h * du / chord;
        }
        const double r_start = std::hypot(su - cu, sv - cv);
        const double r_end = std::hypot(eu - cu, ev - cv);
        if (r_start < 1e-9) throw fail(where, "an arc centre away from the start point");
        if (std::abs(r_end - r_start) > std::max(kArcRadiusMismatchTolerance, 1e-3 * r_start)) {
          throw fail(where, "an end point on the arc's circle: radius " + format_number(r_start / st.unit_m) +
                                " at the start, " + format_number(r_end / st.unit_m) + " at the end");
        }
        const double a0 = std::atan2(sv - cv, su - cu);
        const double a1 = std::atan2(ev - cv, eu - cu);
        const bool closed = std::hypot(eu - su, ev - sv) < 1e-12;
        double sweep = 0.0;
        if (closed) {
          sweep = kTwoPi;
        } else {
          sweep = std::fmod(a1 - a0, kTwoPi);
          if (sweep <= 0.0) sweep += kTwoPi;
        }
        if (!ccw) sweep = -(closed ? kTwoPi : kTwoPi - sweep);
        mv.plane = st.plane;
        mv.centre = mv.start;
        mv.centre[plane_index[0]] = cu;
        mv.centre[plane_index[1]] = cv;
        mv.radius = r_start;
        mv.end_radius = r_end;
        mv.start_angle = a0;
        mv.sweep = sweep;
        mv.rise = mv.end[ax.w] - mv.start[ax.w];
      } else if ((mv.end - mv.start).norm() < 1e-12) {
        st.position = target;
        if (end_word) program.ended = true;
        continue;  // a zero-length move changes nothing
      }
      program.moves.push_back(mv);
      st.position = target;
    }
    if (end_word) program.ended = true;
  }
  program.lines_read = line_no;
  return program;
}

GcodeProgram read_gcode_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw GcodeError(path, 0, 0, "", "a readable G-code file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_gcode(ss.str(), path);
}

double feed_override_for(const GcodeProgram& program, double feed_mm_min) {
  for (const auto& m : program.moves) {
    if (m.feed > 0) return feed_mm_min / (m.feed * 60'000.0);
  }
  throw std::invalid_argument(program.source + ": no programmed feed (F) to scale to " + std::to_string(feed_mm_min) +
                              " mm/min");
}

}  // namespace hil::planner
