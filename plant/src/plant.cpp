#include "hil/plant/plant.hpp"

#include <Eigen/Eigenvalues>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::plant {

using hil::robots::ActuatorVector;
using hil::robots::InverseJacobian;
using hil::robots::OperationalDynamics;
using hil::robots::PoseVector;
using hil::robots::Robot;
using hil::robots::RobotInfo;
using hil::robots::Wrench;

const char* to_string(PlantMode mode) noexcept {
  switch (mode) {
    case PlantMode::Holding: return "holding";
    case PlantMode::Commanded: return "commanded";
    case PlantMode::SafeStop: return "safe_stop";
  }
  return "unknown";
}

const char* to_string(SafeStopReason reason) noexcept {
  switch (reason) {
    case SafeStopReason::None: return "none";
    case SafeStopReason::Watchdog: return "watchdog: no command for the configured number of periods";
    case SafeStopReason::Requested: return "requested";
    case SafeStopReason::WorkspaceLimit: return "workspace limit: the pose left the workspace";
    case SafeStopReason::NumericalFailure: return "numerical failure: non-finite state, step undone";
  }
  return "unknown";
}

const char* to_string(CommandStatus status) noexcept {
  switch (status) {
    case CommandStatus::Applied: return "applied";
    case CommandStatus::Saturated: return "saturated";
    case CommandStatus::RejectedNonFinite: return "rejected: non-finite component";
    case CommandStatus::RejectedSize: return "rejected: wrong number of components";
    case CommandStatus::IgnoredSafeStop: return "ignored: safe stop latched";
  }
  return "unknown";
}

namespace {

ActuatorVector to_actuator_vector(const std::vector<double>& v) {
  ActuatorVector out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[i];
  return out;
}

bool inside_box(const RobotInfo& info, const PoseVector& x) noexcept {
  for (int i = 0; i < info.dof; ++i) {
    if (!(x[i] >= info.workspace[i].min && x[i] <= info.workspace[i].max)) return false;
  }
  return true;
}

void check_info(const RobotInfo& info) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument("plant: robot '" + info.name + "' info: " + what);
  };
  if (info.dof < 1 || info.dof > hil::robots::kMaxDof) fail("dof = " + std::to_string(info.dof) + ", expected 1..6");
  if (info.actuators < info.dof || info.actuators > hil::robots::kMaxActuators) {
    fail("actuators = " + std::to_string(info.actuators) + ", expected dof..8");
  }
  if (!(std::isfinite(info.period_s) && info.period_s > 0.0)) fail("period_s must be > 0");
  if (info.force_limit.size() != info.actuators) fail("force_limit has the wrong size");
  for (int i = 0; i < info.actuators; ++i) {
    if (!(std::isfinite(info.force_limit[i]) && info.force_limit[i] > 0.0)) fail("force_limit must be > 0");
  }
  if (static_cast<int>(info.workspace.size()) != info.dof) fail("workspace has the wrong size");
  if (info.home.size() != info.dof) fail("home has the wrong size");
}

}  // namespace

PlantSimulator::PlantSimulator(const PlantConfig& config)
    : PlantSimulator(std::shared_ptr<const Robot>(
                         hil::robots::make_robot(config.robot, config.mismatch, config.parameter_file)),
                     config) {}

PlantSimulator::PlantSimulator(std::shared_ptr<const Robot> true_robot, const PlantConfig& config)
    : robot_(std::move(true_robot)) {
  if (!robot_) throw std::invalid_argument("plant: no robot model given");
  const RobotInfo& info = robot_->info();
  check_info(info);
  config_ = resolve_plant_config(config, info);
  period_s_ = info.period_s;

  drive_.friction = config_.friction.enabled;
  drive_.viscous = to_actuator_vector(config_.friction.viscous);
  drive_.coulomb = to_actuator_vector(config_.friction.coulomb);
  drive_.velocity_scale = to_actuator_vector(config_.friction.velocity_scale);
  drive_.brake_damping = to_actuator_vector(config_.brake.damping);
  drive_.force_limit = info.force_limit;
  setup_gearheads();
  encoder_resolution_ = to_actuator_vector(config_.encoder.resolution);
  encoder_noise_ = to_actuator_vector(config_.encoder.noise_counts);
  rest_speed_ = encoder_resolution_ * (config_.rest_counts_per_period / period_s_);

  // Stiffness of the drive terms at home: linearized actuator damping C = b + Γc/v_s (the slope
  // of the smoothed Coulomb term at q̇ = 0) + brake damping, seen in operational space through
  // Jᵀ C J against M. Its largest generalized eigenvalue is the fastest decay rate the RK4 step
  // must resolve (RK4 is stable for h·λ < 2.78 and accurate to ~(hλ)^5/120 per step).
  {
    const PoseVector& home = info.home;
    InverseJacobian J;
    OperationalDynamics dyn;
    robot_->inverse_jacobian(home, J);
    robot_->dynamics(home, PoseVector::Zero(info.dof), dyn);
    ActuatorVector c = drive_.brake_damping;
    if (drive_.friction) c += drive_.viscous + drive_.coulomb.cwiseQuotient(drive_.velocity_scale);
    const Eigen::MatrixXd D = J.transpose() * c.asDiagonal() * J;
    const Eigen::MatrixXd M = dyn.mass;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(D, M, Eigen::EigenvaluesOnly);
    if (eig.info() != Eigen::Success) {
      throw std::runtime_error("plant: " + info.name + ": cannot estimate the drive stiffness at home (M not SPD?)");
    }
    stiffness_rate_ = eig.eigenvalues().maxCoeff();
  }
  if (drive_.compliant) stiffness_rate_ = compliant_stiffness_rate();
  if (config_.substeps > 0) {
    substeps_ = config_.substeps;
  } else {
    substeps_ = std::max(1, static_cast<int>(std::ceil(period_s_ * stiffness_rate_ / config_.rk4_stiffness_target)));
  }
  // RK4 diverges on a decaying mode with h·λ beyond 2.78: a plant that would blow up is refused.
  if (const double h_lambda = period_s_ / substeps_ * stiffness_rate_; h_lambda > 2.5) {
    const int needed = static_cast<int>(std::ceil(period_s_ * stiffness_rate_ / 2.5));
    throw std::invalid_argument(fmt::format(
        "plant config: field 'integrator.substeps': {} RK4 sub-step(s) of {}'s {:g} ms period give h·λ = {:.2f} for its "
        "fastest drive mode (λ = {:.0f}/s); RK4 is unstable beyond 2.78: give at least {}, or 0 (automatic)",
        substeps_, info.name, period_s_ * 1e3, h_lambda, stiffness_rate_, needed));
  }
  if (config_.watchdog_periods < 2) {
    // LinuxCNC hostmot2: a timeout shorter than 1.5 write periods trips on one late sample.
    spdlog::warn("plant {}: watchdog of {} period(s) ({:.3g} ms) is shorter than 1.5 control periods; "
                 "a single late command will trip the safe stop",
                 info.name, config_.watchdog_periods, config_.watchdog_periods * period_s_ * 1e3);
  }
  spdlog::debug("plant {}: period {} ms, {} RK4 sub-steps (fastest drive mode {:.0f}/s)", info.name,
                period_s_ * 1e3, substeps_, stiffness_rate_);
}

void PlantSimulator::setup_gearheads() {
  const int n = robot_->info().actuators;
  const GearheadConfig& g = config_.gearhead;
  drive_.compliant = g.compliant();
  if (!drive_.compliant) return;
  ActuatorVector rotor;
  robot_->rotor_inertia(rotor);
  drive_.rotor_inertia = ActuatorVector::Zero(n);
  drive_.gear_stiffness = ActuatorVector::Zero(n);
  drive_.gear_half_play = ActuatorVector::Zero(n);
  drive_.gear_damping = ActuatorVector::Zero(n);
  for (int i = 0; i < n; ++i) {
    const double k = g.stiffness[static_cast<std::size_t>(i)];
    if (!(k > 0.0)) continue;
    if (!(rotor.size() == n && rotor[i] > 0.0)) {
      throw std::invalid_argument("plant config: field 'gearhead.stiffness[" + std::to_string(i) + "]': actuator " +
                                  robot_->info().actuator_names[static_cast<std::size_t>(i)] + " of " +
                                  robot_->info().name +
                                  " has no rotor inertia behind a gearhead (Robot::rotor_inertia), so it cannot "
                                  "have a compliant gearhead; give it 0");
    }
    drive_.rotor_inertia[i] = rotor[i];
    drive_.gear_stiffness[i] = k;
    drive_.gear_half_play[i] = 0.5 * g.backlash[static_cast<std::size_t>(i)];
    drive_.gear_damping[i] = 2.0 * g.damping_ratio * std::sqrt(k * rotor[i]);
  }
}

// The fastest rate the RK4 step must resolve with compliant gearheads: the friction and brake
// decay of each rotor alone (its linearized damping against I_r), each gearhead's spring
// frequency (the rotor against the link's inertia seen at that actuator), and the rigid
// actuators' decay against the links.
double PlantSimulator::compliant_stiffness_rate() const {
  const RobotInfo& info = robot_->info();
  InverseJacobian J;
  OperationalDynamics dyn;
  robot_->inverse_jacobian(info.home, J);
  robot_->dynamics(info.home, PoseVector::Zero(info.dof), dyn);
  const Eigen::MatrixXd M = Eigen::MatrixXd(dyn.mass) - Eigen::MatrixXd(J.transpose() * drive_.rotor_inertia.asDiagonal() * J);
  ActuatorVector c = drive_.brake_damping;
  if (drive_.friction) c += drive_.viscous + drive_.coulomb.cwiseQuotient(drive_.velocity_scale);
  const Eigen::MatrixXd M_inverse = M.inverse();
  const Eigen::MatrixXd link_mobility = Eigen::MatrixXd(J) * M_inverse * Eigen::MatrixXd(J.transpose());
  double rate = 0.0;
  ActuatorVector rigid_damping = c;
  for (int i = 0; i < info.actuators; ++i) {
    if (!(drive_.gear_stiffness[i] > 0.0)) continue;
    rigid_damping[i] = 0.0;
    const double I = drive_.rotor_inertia[i];
    rate = std::max(rate, (c[i] + drive_.gear_damping[i]) / I);
    rate = std::max(rate, std::sqrt(drive_.gear_stiffness[i] * (1.0 / I + link_mobility(i, i))));
  }
  const Eigen::MatrixXd D = Eigen::MatrixXd(J.transpose()) * rigid_damping.asDiagonal() * Eigen::MatrixXd(J);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(D, M, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) {
    throw std::runtime_error("plant: " + info.name + ": the links' inertia without the rotors is not positive definite");
  }
  return std::max(rate, eig.eigenvalues().maxCoeff());
}

PlantState PlantSimulator::initial_state() const {
  const RobotInfo& info = robot_->info();
  if (config_.start_pose.empty()) return initial_state(info.home);
  return initial_state(to_actuator_vector(config_.start_pose).head(info.dof));
}

PlantState PlantSimulator::initial_state(const PoseVector& pose) const {
  return initial_state(pose, PoseVector::Zero(robot_->info().dof));
}

PlantState PlantSimulator::initial_state(const PoseVector& pose, const PoseVector& velocity) const {
  const RobotInfo& info = robot_->info();
  if (const std::string why = robot_->workspace_violation(pose); !why.empty()) {
    throw std::invalid_argument("plant: start pose rejected: " + why);
  }
  if (velocity.size() != info.dof || !velocity.allFinite()) {
    throw std::invalid_argument("plant: start velocity must have " + std::to_string(info.dof) +
                                " finite components, got " + std::to_string(velocity.size()));
  }
  PlantState s;
  s.pose = pose;
  s.velocity = velocity;
  s.commanded_force = ActuatorVector::Zero(info.actuators);
  s.noise = robots::RandomSource(config_.encoder.seed);
  if (drive_.compliant) {
    // At rest under the holding law: each gearhead already twisted by the torque it holds, so the
    // machine does not sag into its springs when the run starts.
    ActuatorVector q, hold;
    InverseJacobian J;
    robot_->inverse_kinematics(pose, q);
    robot_->inverse_jacobian(pose, J);
    gravity_hold(*robot_, pose, J, hold);
    s.motor_position = q;
    s.motor_velocity = J * velocity;
    for (int i = 0; i < info.actuators; ++i) {
      if (!(drive_.gear_stiffness[i] > 0.0) || hold[i] == 0.0) continue;
      s.motor_position[i] += hold[i] / drive_.gear_stiffness[i] + std::copysign(drive_.gear_half_play[i], hold[i]);
    }
  }
  refresh_outputs(s);
  return s;
}

CommandVerdict PlantSimulator::apply_command(PlantState& state, const ActuatorVector& command) const noexcept {
  const RobotInfo& info = robot_->info();
  CommandVerdict v;
  v.received_size = static_cast<int>(command.size());
  ++state.counters.commands_received;
  if (state.mode == PlantMode::SafeStop) {
    v.status = CommandStatus::IgnoredSafeStop;
    ++state.counters.commands_ignored_safe_stop;
    return v;
  }
  // A rejected command does not feed the watchdog: a controller sending only garbage is silent.
  if (command.size() != info.actuators) {
    v.status = CommandStatus::RejectedSize;
    ++state.counters.commands_rejected_size;
    state.last_command_rejected = true;
    return v;
  }
  for (int i = 0; i < info.actuators; ++i) {
    if (!std::isfinite(command[i])) {
      v.status = CommandStatus::RejectedNonFinite;
      v.component = i;
      v.value = command[i];
      ++state.counters.commands_rejected_non_finite;
      state.last_command_rejected = true;
      return v;
    }
  }
  state.commanded_force.resize(info.actuators);
  for (int i = 0; i < info.actuators; ++i) {
    const double limit = info.force_limit[i];
    const double clamped = std::clamp(command[i], -limit, limit);
    if (clamped != command[i]) {
      if (v.saturated_components == 0) {
        v.component = i;
        v.value = command[i];
      }
      ++v.saturated_components;
    }
    state.commanded_force[i] = clamped;
  }
  v.status = v.saturated_components > 0 ? CommandStatus::Saturated : CommandStatus::Applied;
  if (v.saturated_components > 0) ++state.counters.commands_saturated;
  ++state.counters.commands_applied;
  state.last_command_saturated = v.saturated_components > 0;
  state.last_command_rejected = false;
  state.command_this_period = true;
  state.mode = PlantMode::Commanded;
  return v;
}

bool PlantSimulator::set_wrench(PlantState& state, const Wrench& wrench) const noexcept {
  if (!wrench.allFinite()) return false;
  state.wrench = wrench;
  robot_->wrench_to_operational(state.pose, state.wrench, state.wrench_operational);
  return true;
}

void PlantSimulator::latch(PlantState& state, SafeStopReason reason) const noexcept {
  if (state.mode == PlantMode::SafeStop) return;
  state.mode = PlantMode::SafeStop;
  state.safe_stop_reason = reason;
  ++state.counters.safe_stops;
}

void PlantSimulator::request_safe_stop(PlantState& state, SafeStopReason reason) const noexcept {
  latch(state, reason == SafeStopReason::None ? SafeStopReason::Requested : reason);
}

bool PlantSimulator::rearm(PlantState& state) const noexcept {
  if (state.mode != PlantMode::SafeStop) return false;
  state.mode = PlantMode::Holding;
  state.safe_stop_reason = SafeStopReason::None;
  state.command_this_period = false;
  state.counters.silent_periods = 0;
  state.last_command_saturated = false;
  state.last_command_rejected = false;
  ++state.counters.rearms;
  return true;
}

void PlantSimulator::step(PlantState& state) const noexcept {
  const RobotInfo& info = robot_->info();

  // Watchdog: counts the periods that ended without an accepted command.
  if (state.command_this_period) {
    state.counters.silent_periods = 0;
  } else {
    ++state.counters.silent_periods;
    state.counters.longest_silence = std::max(state.counters.longest_silence, state.counters.silent_periods);
  }
  state.command_this_period = false;
  if (state.mode == PlantMode::Commanded &&
      state.counters.silent_periods >= static_cast<std::uint64_t>(config_.watchdog_periods)) {
    latch(state, SafeStopReason::Watchdog);
  }

  const bool was_inside = inside_box(info, state.pose);
  MotionState m{state.pose, state.velocity, state.actuator_work, state.friction_work, state.wrench_work};
  if (drive_.compliant) {
    m.motor = state.motor_position;
    m.motor_d = state.motor_velocity;
    m.gear_work = state.gear_work;
  }
  const DriveSource source = state.mode == PlantMode::Commanded ? DriveSource::Command : DriveSource::Brake;
  advance_rk4(*robot_, drive_, source, state.commanded_force, state.wrench, period_s_, substeps_, m,
              &state.model_terms);

  if (!m.x.allFinite() || !m.xd.allFinite() || !std::isfinite(m.actuator_work) || !std::isfinite(m.friction_work) ||
      !std::isfinite(m.wrench_work) || !m.motor.allFinite() || !m.motor_d.allFinite() || !std::isfinite(m.gear_work)) {
    ++state.counters.numerical_failures;
    state.velocity.setZero();
    if (drive_.compliant) state.motor_velocity.setZero();
    latch(state, SafeStopReason::NumericalFailure);
  } else {
    state.pose = m.x;
    state.velocity = m.xd;
    state.actuator_work = m.actuator_work;
    state.friction_work = m.friction_work;
    state.wrench_work = m.wrench_work;
    if (drive_.compliant) {
      state.motor_position = m.motor;
      state.motor_velocity = m.motor_d;
      state.gear_work = m.gear_work;
    }
  }
  state.time_s += period_s_;
  ++state.counters.steps;

  // Limit switches: trip when the pose leaves the workspace, not while it is brought back in.
  if (was_inside && !inside_box(info, state.pose)) {
    ++state.counters.workspace_violations;
    latch(state, SafeStopReason::WorkspaceLimit);
  }
  refresh_outputs(state);
}

void PlantSimulator::refresh_outputs(PlantState& state) const noexcept {
  const int n = robot_->info().actuators;
  robot_->inverse_kinematics(state.pose, state.joint_position);
  Evaluation e;
  const DriveSource source = state.mode == PlantMode::Commanded ? DriveSource::Command : DriveSource::Brake;
  evaluate_motion(*robot_, drive_, source, state.commanded_force, state.wrench, state.pose, state.velocity,
                  state.motor_position, state.motor_velocity, e, &state.model_terms);
  state.joint_velocity = e.qd;
  if (drive_.compliant) {
    for (int i = 0; i < n; ++i) {
      if (drive_.gear_stiffness[i] > 0.0) continue;
      state.motor_position[i] = state.joint_position[i];
      state.motor_velocity[i] = e.qd[i];
    }
  } else {
    state.motor_position = state.joint_position;
    state.motor_velocity = e.qd;
  }
  state.applied_force = e.actuator_force;
  state.friction_force = e.friction_force;
  state.wrench_operational = e.tau_ext;
  state.acceleration = e.xdd;

  state.at_rest = true;
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(e.qd[i]) < rest_speed_[i])) state.at_rest = false;
  }

  state.encoder_count.resize(n);
  state.encoder_position.resize(n);
  for (int i = 0; i < n; ++i) {
    state.encoder_count[i] =
        encoder_count(state.motor_position[i], encoder_resolution_[i], encoder_noise_[i], state.noise);
    state.encoder_position[i] = static_cast<double>(state.encoder_count[i]) * encoder_resolution_[i];
  }
}

double PlantSimulator::mechanical_energy(const PlantState& state) const {
  double e = robot_->kinetic_energy(state.pose, state.velocity) + robot_->potential_energy(state.pose);
  if (!drive_.compliant) return e;
  ActuatorVector q;
  InverseJacobian J;
  robot_->inverse_kinematics(state.pose, q);
  robot_->inverse_jacobian(state.pose, J);
  const ActuatorVector qd = J * state.velocity;
  for (int i = 0; i < robot_->info().actuators; ++i) {
    const double I = drive_.rotor_inertia[i];
    e += 0.5 * I * (state.motor_velocity[i] * state.motor_velocity[i] - qd[i] * qd[i]) +
         gear_spring_energy(drive_, i, state.motor_position[i] - q[i]);
  }
  return e;
}

}  // namespace hil::plant
