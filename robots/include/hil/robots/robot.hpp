#pragma once
// The one interface through which plant, controller and planner see a robot.
//
// A robot is described in its operational coordinates x (ARROW: x, y, z, θz, θx;
// SPIDER4: plate x, y, z, wrist φ, ψ) and its actuator coordinates q (ARROW: 6 linear
// motors + 2 turntable motors; SPIDER4: 4 rotary motors + 2 wrist motors).
// Every quantity is analytic: nothing here is evaluated by finite differences.
//
// Vectors have a fixed capacity so that a step never touches the heap.

#include <Eigen/Core>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace hil::robots {

inline constexpr int kMaxActuators = 8;
inline constexpr int kMaxDof = 6;

using ActuatorVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxActuators, 1>;
using PoseVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
// q̇ = J ẋ: the inverse Jacobian, actuators × dof.
using InverseJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxActuators, kMaxDof>;
using OperationalMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
using ActuatorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxActuators, kMaxActuators>;
// Force (N) then torque (N·m) at the tool centre point, in the base frame.
using Wrench = Eigen::Matrix<double, 6, 1>;
// The largest contact wrench a plant takes (Euclidean norms of force and torque) and the longest
// segment: far beyond what these machines can hold while cutting (the papers' milling forces are
// tens of N; a test pushes with 800 N), so anything above is a broken or hostile sender. The plant
// refuses such a message; a scenario that asks for one is refused at load.
inline constexpr double kMaxContactForceN = 2.0e4;
inline constexpr double kMaxContactTorqueNm = 2.0e3;
inline constexpr double kMaxContactDurationS = 86'400.0;

// Bounds of one coordinate, in SI units (m, rad).
struct Interval {
  double min = 0.0;
  double max = 0.0;
  [[nodiscard]] bool contains(double v) const { return v >= min && v <= max; }
};

// What the rest of the system needs to know about a robot without knowing which one.
struct RobotInfo {
  std::string name;                        // "arrow" or "spider4"
  int dof = 0;                             // operational coordinates
  int actuators = 0;                       // actuator coordinates
  double period_s = 0.0;                   // control period (ARROW 0.2 ms, SPIDER4 0.4 ms)
  std::vector<std::string> pose_names;     // e.g. {"x", "y", "z", "theta_z", "theta_x"}
  std::vector<std::string> actuator_names; // e.g. {"q1", ..., "turntable_2"}
  std::vector<bool> pose_is_angle;         // rad rather than m
  std::vector<bool> actuator_is_angle;     // rotary (N·m) rather than linear (N)
  ActuatorVector force_limit;              // |Γ_i| <= force_limit_i (N or N·m)
  PoseVector home;                         // pose the plant starts at unless told otherwise
  std::vector<Interval> workspace;         // box the planner and plant check, per pose coordinate
  int cartesian_dims = 3;                  // leading pose coordinates that are positions (RMSE)
};

// Operational-space dynamics  M(x) ẍ + h(x, ẋ) = J(x)ᵀ Γ + τ_ext  (τ_ext from a tool wrench).
struct OperationalDynamics {
  OperationalMatrix mass;  // M(x), symmetric positive definite
  PoseVector bias;         // h(x, ẋ): Coriolis/centrifugal and gravity terms
};

class Robot {
 public:
  virtual ~Robot() = default;

  [[nodiscard]] virtual const RobotInfo& info() const = 0;

  // Empty when x is inside the workspace; otherwise says which coordinate is out and why.
  [[nodiscard]] virtual std::string workspace_violation(const PoseVector& x) const;

  virtual void inverse_kinematics(const PoseVector& x, ActuatorVector& q) const = 0;
  virtual void inverse_jacobian(const PoseVector& x, InverseJacobian& J) const = 0;
  virtual void inverse_jacobian_derivative(const PoseVector& x, const PoseVector& xd,
                                           InverseJacobian& Jd) const = 0;
  virtual void dynamics(const PoseVector& x, const PoseVector& xd, OperationalDynamics& out) const = 0;
  // inverse_jacobian and dynamics at one state, as the plant needs them at every evaluation: a
  // robot overrides it to share their work (the same numbers, bit for bit, as the two calls).
  virtual void jacobian_and_dynamics(const PoseVector& x, const PoseVector& xd, InverseJacobian& J,
                                     OperationalDynamics& out) const;
  // Generalized operational force of a wrench applied at the tool.
  virtual void wrench_to_operational(const PoseVector& x, const Wrench& w, PoseVector& tau_ext) const = 0;

  // Tool centre point in the base frame, and the operational pose that puts it at p with the
  // robot's two orientation coordinates set to `angles` (ARROW θz, θx; SPIDER4 φ, ψ).
  [[nodiscard]] virtual Eigen::Vector3d tool_position(const PoseVector& x) const = 0;
  virtual void pose_for_tool(const Eigen::Vector3d& p, const Eigen::Vector2d& angles, PoseVector& x) const = 0;

  [[nodiscard]] virtual double kinetic_energy(const PoseVector& x, const PoseVector& xd) const = 0;
  [[nodiscard]] virtual double potential_energy(const PoseVector& x) const = 0;

  // Inertia of each actuator's rotor behind a gearhead, reflected to q (I_rotor·ratio²): the part
  // of M(x) = … + Jᵀ diag(rotor) J that turns at the motor's speed, not the link's. A plant with
  // a compliant gearhead (plant/integrator.hpp) puts it on the motor side of the spring. Zero for
  // a direct drive or where the model has none (the default).
  virtual void rotor_inertia(ActuatorVector& rotor) const;
};

// Forward dynamics: ẍ = M⁻¹ (Jᵀ Γ + τ_ext − h).
void forward_dynamics(const Robot& robot, const PoseVector& x, const PoseVector& xd, const ActuatorVector& force,
                      const PoseVector& tau_ext, PoseVector& xdd);

// Inverse dynamics with the minimum-norm force distribution over redundant actuators:
// Γ = (Jᵀ)⁺ (M ẍ + h − τ_ext). For ARROW this is eq. 22 of Saied et al.
void inverse_dynamics(const Robot& robot, const PoseVector& x, const PoseVector& xd, const PoseVector& xdd,
                      const PoseVector& tau_ext, ActuatorVector& force);

// Actuator velocities and accelerations along an operational motion: q̇ = J ẋ, q̈ = J ẍ + J̇ ẋ.
void actuator_motion(const Robot& robot, const PoseVector& x, const PoseVector& xd, const PoseVector& xdd,
                     ActuatorVector& q, ActuatorVector& qd, ActuatorVector& qdd);

// How far the simulated machine departs from the nominal model the controller uses.
struct ParameterMismatch {
  double mass_scale = 1.0;        // every moving mass × this
  double inertia_scale = 1.0;     // every rotational inertia × this
  double geometry_offset_m = 0.0; // standard deviation of random offsets on attachment points
  unsigned long seed = 0;         // for the geometry offsets
};

// Builds a robot by name ("arrow" or "spider4") from its parameter file.
// An empty parameter_file means the shipped robots/<name>/<name>.yaml.
std::unique_ptr<Robot> make_robot(std::string_view name, const ParameterMismatch& mismatch = {},
                                  const std::string& parameter_file = {});

// Directory holding the shipped robot parameter files.
std::string default_parameter_dir();

}  // namespace hil::robots
