#pragma once
// Milling contact-force model: the wrench the workpiece exerts on the tool while it cuts.
//
// Mechanistic end-milling with the linear edge-force law (Altintas, "Manufacturing Automation",
// 2nd ed., Cambridge UP 2012, sec. 2.4, eq. 2.38-2.45):
//   h_j   = f_z sin φ_j                                       chip thickness of tooth j
//   F_t,j = K_tc a_p h_j + K_te a_p                           tangential (opposes the cutting speed)
//   F_r,j = K_rc a_p h_j + K_re a_p                           radial (pushes the tool off the material)
//   F_a,j = K_ac a_p h_j + K_ae a_p                           axial (+z on the tool)
// projected, for a clockwise (M3) cutter fed along +x_f with y_f = z × x_f, as
//   F_x = −F_t cos φ − F_r sin φ,   F_y = +F_t sin φ − F_r cos φ,   F_z = +F_a
// and summed over the teeth in cut. An M4 (counter-clockwise) cutter is the mirror image: F_y
// changes sign. The code uses the frame-free form of the same projection,
//   F_j = −F_t,j t̂_j − F_r,j û_j + F_a,j ẑ,
// with û_j the unit vector from the tool axis to tooth j and t̂_j the direction tooth j moves in.
//
// Stated simplifications:
//  - The tool axis is the base z axis (a 3-axis cut). The robots' orientation coordinates are
//    not seen here; a tilted tool would need the axis as an input.
//  - Helix angle ignored (straight flutes): each tooth's load is uniform over the engaged flute.
//    The per-revolution average force does not depend on the helix (Altintas sec. 2.4); the
//    instantaneous force of a helical cutter is smoother than this one.
//  - The stock starts as an axis-aligned box. What earlier passes removed is remembered, when
//    asked for, by StockMaterial: the top of the remaining material over the footprint on a
//    square grid (a 2.5D height field, as CAM verification uses), lowered under the tool as it
//    moves. Each tooth then takes its own axial depth, from the material top at its cutting
//    point, so a step-over pass sees its true radial immersion and a second layer its true
//    depth. Without it (evaluate(in) alone) the stock is the raw box: every pass inside it is a
//    slot as deep as the flute reaches. In both cases the tool's own kerf is accounted for: only
//    the half of the cutter ahead of the feed (sin φ > 0, where the chip is positive) can cut.
//    The height field cannot hold overhangs (a 3-axis vertical tool makes none). Its walls are
//    resolved to a cell half-diagonal h: a pass that retraces an earlier pass's wall finds a
//    sliver there (measured: 2.8 % of the slot force at 0.25 mm cells, 0.5 % at 0.05 mm).
//  - Radial immersion at the stock's edges is exact for this geometry: a tooth cuts when its
//    cutting point (on the tool circle) lies inside the stock footprint and in the front half.
//    Entry and exit angles therefore follow from the overlap of the tool disc with the footprint,
//    including partial immersion along an edge and at a corner.
//  - Axial depth a_p of a tooth: the overlap of the flute [z_tip, z_tip + flute length] with the
//    material under its cutting point, [stock bottom, material top]. The shank above the flute
//    does not touch the material. Depths below kMinDepth (0.1 µm) are no cut.
//  - No horizontal feed (|v_xy| below kMinFeedSpeed): the cutter spins in the pocket it has cut,
//    no chip forms and no edge rubs: zero wrench. Vertical motion (plunging) is not modelled.
//    With any horizontal feed the edge forces K_te a_p, K_re a_p act in full on each tooth in
//    cut: the linear edge-force law is discontinuous at f_z = 0, as the literature's is.
//  - Moment: the resultant of each tooth's load acts at its cutting point, half way up the
//    engaged flute; the wrench's torque is the moment of the tooth forces about the tool tip,
//    which includes the cutting torque about the tool axis (reacted by the spindle housing, so
//    the robot feels it). MillingParameters::moment_about_tip = false returns zero torque.
//  - The model is time-invariant: time enters only through the spindle angle (MillingSchedule
//    integrates it from the spindle speed).
//
// Real-time safety: MillingModel's constructor validates and may throw; evaluate() is noexcept
// and does not allocate, nor does StockMaterial::remove_tool_at() (its grid is allocated once). MillingSchedule allocates (it keeps the samples it still needs and
// appends segments to a vector) and is meant for the supervisor's chunk handling, not for a
// control loop.

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hil::supervisor {

// Force (N) then torque (N·m) at the tool tip, base frame: the layout of robots::Wrench.
using MillingWrench = Eigen::Matrix<double, 6, 1>;

enum class SpindleDirection { off, clockwise, counterclockwise };  // M5, M3, M4 (seen from above)

// Bad milling parameters or schedule input; the message names the field and what was expected.
class MillingError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Linear edge-force coefficients of one tool/material pair (Altintas eq. 2.38).
struct CuttingCoefficients {
  double k_tc_n_per_mm2 = 0.0;  // tangential cutting coefficient
  double k_rc_n_per_mm2 = 0.0;  // radial cutting coefficient
  double k_ac_n_per_mm2 = 0.0;  // axial cutting coefficient (may be negative; 0: not modelled)
  double k_te_n_per_mm = 0.0;   // tangential edge coefficient
  double k_re_n_per_mm = 0.0;   // radial edge coefficient
  double k_ae_n_per_mm = 0.0;   // axial edge coefficient (may be negative; 0: not modelled)

  // Al 7075-T6 with a carbide end mill: Altintas, Manufacturing Automation (2nd ed. 2012),
  // sec. 2.4 (mechanistic identification by linear regression of average slotting forces).
  [[nodiscard]] static CuttingCoefficients aluminium_7075();
  // Expanded polystyrene ("styrofoam", ~25-35 kg/m³), the material of SPIDER4's case study 2
  // (Escorcia-Hernández et al., sec. on experimental setup: 1 in plate, 5 mm depth, S = 7000 rpm).
  // AN ESTIMATE, not a measurement: see milling.cpp for the reasoning.
  [[nodiscard]] static CuttingCoefficients styrofoam();
  // "aluminium_7075" or "styrofoam"; throws MillingError listing the known names otherwise.
  [[nodiscard]] static CuttingCoefficients by_name(std::string_view material);
};

struct MillingTool {
  int teeth = 2;                   // N_t, evenly spaced
  double diameter_m = 10e-3;       // cutting diameter
  double flute_length_m = 20e-3;   // longest axial depth the flutes can take
};

// The raw stock: an axis-aligned box in the program/robot (base) frame, corners in m.
struct MillingStock {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};

struct MillingParameters {
  CuttingCoefficients coefficients;
  MillingTool tool;
  MillingStock stock;
  bool moment_about_tip = true;  // false: the wrench's torque is zero
};

// Throws MillingError naming `origin` (e.g. "scenario.yaml: milling"), the field, its value and
// what was expected.
void validate(const MillingParameters& params, std::string_view origin = "milling parameters");

// One instant of the cut.
struct MillingInput {
  Eigen::Vector3d tip_position_m = Eigen::Vector3d::Zero();  // tool tip (centre of the end face)
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();    // of the tool tip: the feed
  double spindle_rpm = 0.0;                                  // S; <= 0 means no cutting
  SpindleDirection spindle = SpindleDirection::off;
  // Angle α the tool has turned through, in its own direction of rotation. Tooth j points at
  // α + j·2π/N_t from base +x, measured in the rotation direction (clockwise seen from above
  // for M3). Its immersion angle (Altintas' φ, from y_f towards x_f for M3) is then
  // φ_j = α + j·2π/N_t + π/2 ± β, + for M3 and − for M4, β the feed heading atan2(v_y, v_x).
  double spindle_angle_rad = 0.0;
};

// What the model found at that instant (for the record and for tests).
struct MillingResult {
  MillingWrench wrench = MillingWrench::Zero();  // on the tool, at the tip, base frame
  double axial_depth_m = 0.0;       // a_p at the tool axis (0 when the flute is out of the material)
  double feed_per_tooth_m = 0.0;    // f_z
  int engaged_teeth = 0;            // teeth in cut
  std::uint64_t engaged_mask = 0;   // bit j set: tooth j in cut (the model is smooth while it holds)
  double spindle_torque_nm = 0.0;   // Σ F_t,j R: what the spindle must supply
  double spindle_power_w = 0.0;     // spindle torque × ω
};

class StockMaterial;

class MillingModel {
 public:
  // Horizontal feed speeds below this are "no feed" (see the header comment).
  static constexpr double kMinFeedSpeed = 1e-9;  // m/s
  static constexpr double kMinDepth = 1e-7;      // m

  // Throws MillingError (see validate()).
  explicit MillingModel(MillingParameters params, std::string_view origin = "milling parameters");

  [[nodiscard]] const MillingParameters& parameters() const noexcept { return params_; }
  // Tooth-passing frequency N_t S / 60 (Hz); 0 when the spindle is off.
  [[nodiscard]] double tooth_passing_hz(double spindle_rpm, SpindleDirection spindle) const noexcept;

  // Against the raw stock box. Does not allocate. Non-finite input gives a zero result.
  [[nodiscard]] MillingResult evaluate(const MillingInput& in) const noexcept;
  [[nodiscard]] MillingWrench wrench(const MillingInput& in) const noexcept { return evaluate(in).wrench; }
  // Against what is left of the stock (`material` must have been made for this model's stock).
  [[nodiscard]] MillingResult evaluate(const MillingInput& in, const StockMaterial& material) const noexcept;
  [[nodiscard]] MillingWrench wrench(const MillingInput& in, const StockMaterial& material) const noexcept {
    return evaluate(in, material).wrench;
  }

 private:
  template <class MaterialTop>
  [[nodiscard]] MillingResult evaluate_with(const MillingInput& in, const MaterialTop& top) const noexcept;

  MillingParameters params_;
};

// The material left of the stock box: its top height on a square grid over the footprint.
// Explicit state, kept outside the model (the model stays immutable and shareable).
class StockMaterial {
 public:
  // Throws MillingError if the cell is not > 0 or the grid would exceed kMaxCells.
  static constexpr std::size_t kMaxCells = std::size_t{1} << 24;
  StockMaterial(const MillingModel& model, double cell_m);

  // Top of the material at (x, y): the box top where nothing was cut, -inf off the footprint.
  [[nodiscard]] double top_at(double x, double y) const noexcept;
  // The tool with its tip at `tip` has passed: no material is left inside its cylinder. Cells
  // whose centres lie within R − (cell half-diagonal) of the axis are lowered to the tip, so the
  // cell under any of the tool's own cutting points is never cleared by the tool standing there.
  // Does not allocate.
  void remove_tool_at(const Eigen::Vector3d& tip) noexcept;
  // Volume cut away so far, m³ (for the record).
  [[nodiscard]] double removed_volume_m3() const noexcept;
  [[nodiscard]] double cell_m() const noexcept { return cell_; }

 private:
  MillingStock stock_;
  double radius_ = 0.0;
  double cell_ = 0.0;
  long nx_ = 0, ny_ = 0;
  std::vector<double> top_;  // row-major, y rows
};

// ---------------------------------------------------------------------------------------------
// Piecewise-constant wrench segments along a sampled tool path, produced as the path streams.
//
// Segment rate: a segment ends each time the spindle has turned 2π/(N_t K) since the last
// boundary (K = segments_per_tooth_pass), i.e. K segments per tooth pass, so at constant speed a
// segment lasts 60/(N_t S K) s. The angle grid starts at the first sample and is kept across
// speed changes. When the spindle is off or slow, a segment also ends after max_segment_s, so
// the wrench stream keeps covering time. The spindle angle is integrated from each sample's
// speed, held until the next sample (G-code S and M3/M4/M5 change in steps).
//
// Segment value: the average of the model over the segment by Gauss-Legendre quadrature with
// quadrature_points nodes, the path between samples being the cubic Hermite interpolant of the
// samples' positions and velocities (its derivative gives the velocity). The model jumps where a
// tooth enters or leaves the cut (edge forces at φ = 0 and π, the chip at a stock edge, the
// spindle switching), which a Gauss rule straddling the jump would smear by a sizeable fraction
// of it. So the segment is first probed at kEngagementProbes + 1 equally spaced instants; where
// the set of teeth in cut changes between two probes, the change is located by bisection, and
// the rule is applied on each piece of constant engagement. (A change and its reversal within
// one probe gap, a tooth grazing a corner, goes unseen.) With track_material, a segment is
// evaluated against the material left at its start, then the tool's path over it is cleared:
// the tool advances by one feed per tooth over K segments, far less than a cell.
//
// Segments are contiguous and cover [first sample time, last sample time] exactly once finish()
// is called; before that, feed() emits only the segments whose interval the samples fed so far
// cover. Chunking does not change the result: feeding samples in pieces gives bit-identical
// segments to feeding them at once.
struct PathSample {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();   // tool tip, base frame
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  double spindle_rpm = 0.0;
  SpindleDirection spindle = SpindleDirection::off;
};

struct WrenchSegment {
  double start_time_s = 0.0;
  double duration_s = 0.0;
  MillingWrench wrench = MillingWrench::Zero();
};

struct MillingScheduleOptions {
  bool track_material = true;         // remember what the cut removed (StockMaterial)
  double material_cell_m = 0.25e-3;   // its grid; the radial immersion is resolved to ~ this
  int segments_per_tooth_pass = 8;    // K >= 4
  int quadrature_points = 3;          // Gauss-Legendre nodes per segment, 1..8
  double max_segment_s = 5e-3;        // longest segment (spindle off or slow); > 0
  double initial_spindle_angle_rad = 0.0;  // spindle angle at the first sample
};

class MillingSchedule {
 public:
  static constexpr int kEngagementProbes = 16;
  static constexpr int kBisections = 24;  // locates a change to 2⁻²⁴ of a probe gap

  // Throws MillingError if the options are out of range.
  MillingSchedule(const MillingModel& model, MillingScheduleOptions options = {});

  // Appends to `out` every segment the samples fed so far fully cover. Sample times must be
  // finite and strictly increasing across calls; values finite. Throws MillingError naming the
  // sample (its index over the whole stream) otherwise, and logic_error after finish().
  void feed(std::span<const PathSample> samples, std::vector<WrenchSegment>& out);
  // Appends the last, partial segment up to the last sample's time; no more samples after this.
  void finish(std::vector<WrenchSegment>& out);

  [[nodiscard]] const MillingScheduleOptions& options() const noexcept { return options_; }
  // End of the last emitted segment (the first sample's time before any).
  [[nodiscard]] double emitted_until() const noexcept { return segment_start_; }
  [[nodiscard]] std::size_t samples_fed() const noexcept { return samples_fed_; }
  // The material left after the emitted segments (null unless track_material).
  [[nodiscard]] const StockMaterial* material() const noexcept { return material_ ? &*material_ : nullptr; }

 private:
  struct Knot {
    PathSample sample;
    double spindle_angle_rad = 0.0;  // integrated up to this sample
    double omega_rad_s = 0.0;        // held until the next sample
  };

  // Interpolated input at time t (t inside the knots kept).
  [[nodiscard]] MillingInput input_at(double t) const;
  [[nodiscard]] std::size_t knot_before(double t) const;
  // End time of the segment starting at segment_start_, or a negative value if the samples fed
  // so far do not reach it. `at_end`: the stream is over, end at the last sample.
  [[nodiscard]] double segment_end(bool at_end, bool& reached_boundary) const;
  [[nodiscard]] MillingResult evaluate_at(double t) const;
  [[nodiscard]] MillingWrench average(double t0, double t1) const;
  void emit_ready(bool at_end, std::vector<WrenchSegment>& out);
  // Clears the material along the path over (t0, t1], in steps of at most half a cell.
  void sweep_material(double t0, double t1);

  MillingModel model_;
  MillingScheduleOptions options_;
  std::optional<StockMaterial> material_;
  double angle_step_rad_ = 0.0;        // 2π / (N_t K)
  std::vector<double> nodes_, weights_;  // Gauss-Legendre on [0, 1]
  std::vector<Knot> knots_;            // from the one at or before segment_start_ on
  std::size_t samples_fed_ = 0;
  double segment_start_ = 0.0;
  long long next_boundary_ = 1;        // index of the next grid angle, initial + n · angle_step
  bool finished_ = false;
};

}  // namespace hil::supervisor
