#pragma once
// G-code reader: turns a machining program into a list of programmed moves with the modal
// state a CNC keeps (RS274/NGC conventions), in SI units and in the program's own frame.
//
// Supported: G0 G1 G2 G3 (I/J/K or R), G17 G18 G19, G20 G21, G90 G91, G91.1, G94, F, S,
// M3 M4 M5, M2 M30, N, comments "( )" and ";", a lone "%" tape delimiter.
// Accepted because they leave the path as it is: G54 (the one work offset, which is the
// planner's placement), G40 / G49 / G80 (cancel modes that are never active here).
// Everything else is refused with a GcodeError that names file, line, column and word:
// in particular every word that would change the path (G41/G42 cutter compensation, G43
// tool length offsets, G55-G59 work offsets, G92, canned cycles, rotary axes).
//
// Modal rules, stated once:
//  - the tool starts at the program origin (0, 0, 0), units mm (G21), G90, G17, no motion mode;
//  - axis words need a motion mode (G0-G3) in effect on this or an earlier line;
//  - G1/G2/G3 need a feed F in effect; F and S are modal, an F on a G0 line sets it for later moves;
//  - on one line the order is: units, F, S, spindle, plane, distance mode, then the motion;
//  - I/J/K are always incremental from the arc start (G91.1); R > 0 is the short arc, R < 0 the long one;
//  - lines after M2/M30 are not read, as on a CNC.

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hil::planner {

enum class MoveKind { rapid, linear, arc };
enum class SpindleState { off, clockwise, counterclockwise };  // M5, M3, M4
enum class ArcPlane { xy, zx, yz };                            // G17, G18, G19

// One programmed move, in metres and metres per second, program frame.
struct ProgramMove {
  MoveKind kind = MoveKind::linear;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  // Arcs: a helix about `axis` (the plane normal: G17 +Z, G18 +Y, G19 +X) through `centre`,
  // radius `radius`, starting at angle `start_angle` in the plane's (u, v) axes
  // (G17: X,Y; G18: Z,X; G19: Y,Z), sweeping `sweep` rad (> 0 counterclockwise about axis = G3),
  // rising `rise` metres along the axis.
  ArcPlane plane = ArcPlane::xy;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;      // at the start
  double end_radius = 0.0;  // at the end: within kArcRadiusMismatchTolerance of radius, blended linearly
  double start_angle = 0.0;
  double sweep = 0.0;
  double rise = 0.0;
  double feed = 0.0;  // m/s; 0 for rapids (they run at the machine's rapid limits)
  SpindleState spindle = SpindleState::off;
  double spindle_rpm = 0.0;
  int line = 0;          // 1-based line in the file
  int block_number = -1; // N word, -1 when absent

  [[nodiscard]] Eigen::Vector3d point_at(double u) const;    // u in [0, 1]
  [[nodiscard]] Eigen::Vector3d tangent_at(double u) const;  // unit
  [[nodiscard]] double length() const;
};

struct GcodeProgram {
  std::string source;              // file name used in messages
  std::vector<ProgramMove> moves;  // zero-length moves are dropped
  int lines_read = 0;
  bool ended = false;              // an M2/M30 was met
};

// A program that does not parse, or uses a word the planner does not support.
class GcodeError : public std::runtime_error {
 public:
  GcodeError(std::string file, int line, int column, std::string word, std::string expected);
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] int column() const { return column_; }
  [[nodiscard]] const std::string& word() const { return word_; }
  [[nodiscard]] const std::string& expected() const { return expected_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string word_;
  std::string expected_;
};

// Arc end points may miss the circle by this much (or 0.1 % of the radius, whichever is larger).
inline constexpr double kArcRadiusMismatchTolerance = 5e-6;  // m

[[nodiscard]] GcodeProgram parse_gcode(std::string_view text, const std::string& source_name = "<string>");
[[nodiscard]] GcodeProgram read_gcode_file(const std::string& path);

// The feed override that makes the program's first programmed feed `feed_mm_min`: the forward
// speed F of its cutting moves, as the papers state it; the program's other feeds scale with it.
// Throws std::invalid_argument when the program has no feed to scale.
[[nodiscard]] double feed_override_for(const GcodeProgram& program, double feed_mm_min);

}  // namespace hil::planner
