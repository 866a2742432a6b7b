// own-controller: a controller of one's own for the HIL bench, built outside the bench's source
// tree against the installed package (find_package(hil)). It speaks the wire contract of
// README.md beside this file and does the standby's duty as hil-controller does, with a law of its
// own for SPIDER4 ("pd_ff_bias"), per actuator i, at the plant's joint state k:
//
//   e  = q_ref(k) - q(k)               q from the encoders (positions only)
//   ė  = q̇_ref(k) - v(k)               v: backward difference through a first-order low-pass
//   u  = kp e + kd ė + m q̈_ref(k) + b   m: a guess of the joint inertia (feed-forward)
//   owner:    b += T ki P e             a bias that learns gravity and friction, held within
//                                       ±b_max. P removes, on q1..q4, the antagonistic direction n:
//                                       SPIDER4's four positioning motors move three plate
//                                       coordinates, so one direction of their torques moves
//                                       nothing (internal forces), n, the null space of J_pᵀ
//                                       (q̇ = J_p Ṅ, from the geometry of Table I at the reference's
//                                       plate position; near [1 -1 1 -1]/2 everywhere). Where the
//                                       machine's geometry differs from the plan's, the plan's joint
//                                       targets are not reachable together and the error along n
//                                       never goes away: an integral would wind up on it.
//   standby:  b += w (applied - (kp e + kd ė + m q̈_ref) - b),  w = max(T / τ_s, 1 / n)
//                                       back-calculated: a running mean over the n samples tracked
//                                       so far, then a low-pass (τ_s = 50 ms), so that its output
//                                       follows the command the plant applied: when the
//                                       plant is handed over, the first command continues from
//                                       the old owner's (bumpless). The low-pass matters with an
//                                       owner whose command chatters (RISE FF AG on this bench swings
//                                       by thousands of N·m from one step to the next): one sample
//                                       of it would be a bad starting bias.
//   u  = P (u),  clipped               no torque along n goes out: it moves nothing, only loads the
//                                       structure, and a standby of the bench's own laws follows
//                                       only the part of the applied command that moves the plate
//                                       (it projects its output the same way; along n it winds up
//                                       instead: see README.md). Then u is clipped to the actuators'
//                                       limits (the plant would clip it anyway, and count it); b does
//                                       not learn while u is clipped (anti-windup).
//
// Only the installed headers hil/dds/*.hpp are used: the wire types (hil/dds/wire.hpp), topics,
// QoS profiles, node options and the run protocol (hil/dds/node.hpp).

#include <hil/dds/node.hpp>
#include <hil/dds/participant.hpp>
#include <hil/dds/qos.hpp>
#include <hil/dds/topics.hpp>
#include <hil/dds/wire.hpp>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <Eigen/LU>  // determinant
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace dds = hil::dds;
namespace wire = hil::wire;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using Vec = wire::ActuatorValues;

constexpr const char* kLaw = "pd_ff_bias";  // at most wire::kLawLength characters
constexpr int kActuators = 6;               // SPIDER4: q1..q4 (positioning), phi, psi (wrist)
constexpr int kPose = 5;                    // SPIDER4: plate x, y, z, phi, psi
constexpr double kPeriod = 0.0004;          // SPIDER4's control period (2.5 kHz)
// While waiting, liveliness is asserted at least this often (the lockstep lease is 200 ms, the
// real-time one 50 ms); run control and status are looked at this often.
constexpr auto kWaitSlice = 20ms;
constexpr auto kHousekeeping = 10ms;
constexpr auto kStatusEvery = 100ms;

struct Options {
  std::string timing = "lockstep";
  double step_timeout_s = 2.0;  // the scenario's step_timeout_s (default 2 s): the QoS derive from it
  int strength = 5;
  // Per actuator, N·m/rad, N·m·s/rad, N·m/(rad·s), kg·m². Chosen for this example on SPIDER4's
  // joint inertias I (about 4.5 kg·m² on q1..q4 with the plate, I_phi 0.8, I_psi 0.25): kp = I ω²,
  // kd = 2 I ω (critically damped) with ω about 150 rad/s on q1..q4 and 80 rad/s on the wrist, the
  // bias learning fast (ki/kp = 20 rad/s on q1..q4, 16 on the wrist) so that an offset left by a
  // hand-over is gone in a tenth of a second, and kd kp > I ki by 16 times (stable with an inertia
  // several times the guess).
  std::vector<double> kp{100000, 100000, 100000, 100000, 5120, 1600};
  std::vector<double> kd{1500, 1500, 1500, 1500, 128, 40};
  std::vector<double> ki{2.0e6, 2.0e6, 2.0e6, 2.0e6, 82000, 25600};
  std::vector<double> inertia{4.5, 4.5, 4.5, 4.5, 0.8, 0.25};
  std::vector<double> limit{3100, 3100, 3100, 3100, 200, 27};  // SPIDER4's peak torques (N·m)
  // Gravity needs about ±300 N·m on q1..q4 over the workspace; the wrist has none.
  std::vector<double> bias_limit{800, 800, 800, 800, 100, 15};
  double standby_filter_s = 0.05;
  double velocity_cutoff_hz = 200.0;
};

// Unit vector along which SPIDER4's four positioning torques move nothing: the null space of J_pᵀ,
// q̇_{1..4} = J_p Ṅ. Chain i: direction x_i (alpha_i = -135, -45, 45, 135 deg from x towards y),
// motor pivot A_i = R_b x_i, elbow B_i = A_i + L (cos q_i x_i + sin q_i z), plate joint
// C_i = N + R_p x_i; differentiating |C_i - B_i| = l gives row i = dᵀ / (L d·w_i), d = C_i - B_i,
// w_i = -sin q_i x_i + cos q_i z. Geometry from Table I (Escorcia-Hernández et al. 2023).
Eigen::Vector4d antagonistic_direction(const wire::PoseValues& pose, const Vec& q) {
  constexpr double L = 0.535, R_b = 0.4, R_p = 0.260;
  constexpr double alpha_deg[4] = {-135.0, -45.0, 45.0, 135.0};
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d plate = pose.head<3>();
  Eigen::Matrix<double, 4, 3> Jp;
  for (int i = 0; i < 4; ++i) {
    const double a = alpha_deg[i] * std::numbers::pi / 180.0;
    const Eigen::Vector3d x(std::cos(a), std::sin(a), 0.0);
    const Eigen::Vector3d elbow = R_b * x + L * (std::cos(q[i]) * x + std::sin(q[i]) * z);
    const Eigen::Vector3d d = plate + R_p * x - elbow;
    const Eigen::Vector3d w = -std::sin(q[i]) * x + std::cos(q[i]) * z;
    Jp.row(i) = d.transpose() / (L * d.dot(w));
  }
  // nᵀ J_p = 0: the generalized cross product of J_p's three columns (cofactors of a 4×4 whose
  // other three columns they are).
  Eigen::Vector4d n;
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d minor;
    for (int r = 0, k = 0; r < 4; ++r) {
      if (r != i) minor.row(k++) = Jp.row(r);
    }
    n[i] = (i % 2 == 0 ? 1.0 : -1.0) * minor.determinant();
  }
  return n.normalized();
}

Vec to_vector(const std::vector<double>& v) {
  Vec out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[i];
  return out;
}

// Bad options are refused before anything goes on the wire, naming the option.
void validate(const Options& o) {
  const auto check = [](const char* name, const std::vector<double>& v, bool positive) {
    if (v.size() != kActuators) {
      throw std::invalid_argument(std::string("--") + name + ": expected " + std::to_string(kActuators) +
                                  " values (SPIDER4: q1 q2 q3 q4 phi psi), got " + std::to_string(v.size()));
    }
    for (double x : v) {
      if (!std::isfinite(x) || x < 0.0 || (positive && x == 0.0)) {
        std::ostringstream why;
        why << "--" << name << ": " << x << " is not a " << (positive ? "positive" : "non-negative") << " finite number";
        throw std::invalid_argument(why.str());
      }
    }
  };
  check("kp", o.kp, false);
  check("kd", o.kd, false);
  check("ki", o.ki, false);
  check("inertia", o.inertia, false);
  check("torque-limit", o.limit, true);
  check("bias-limit", o.bias_limit, false);
  if (!std::isfinite(o.standby_filter_s) || o.standby_filter_s < kPeriod) {
    throw std::invalid_argument("--standby-filter must be at least one period (0.0004 s)");
  }
  if (!std::isfinite(o.velocity_cutoff_hz) || o.velocity_cutoff_hz <= 0.0) {
    throw std::invalid_argument("--velocity-cutoff must be a positive frequency");
  }
}

// The trajectory as it arrives: sample k in slot k mod capacity, tagged with k. The planner streams
// in order and the plant is never more than the transient-local history behind the newest sample,
// so a slot holds either sample k or a newer one; after the plan's end its last sample is held.
class References {
 public:
  struct Sample {
    Vec q, qd, qdd;
    wire::PoseValues pose;
  };

  // Room for every chunk the trajectory QoS keeps (what a late joiner is handed).
  References()
      : slots_(static_cast<std::size_t>(dds::profiles::trajectory().depth) * wire::kMaxChunkSamples),
        tags_(slots_.size(), kNone) {}

  void insert(const wire::TrajectoryChunk& chunk) {
    for (std::size_t i = 0; i < chunk.samples.size(); ++i) {
      const std::uint64_t k = chunk.first_sample + i;
      const auto& s = chunk.samples[i];
      slots_[k % slots_.size()] = {s.q, s.qd, s.qdd, s.pose};
      tags_[k % slots_.size()] = k;
    }
    if (!chunk.samples.empty()) received_ = true;
    if (chunk.last && !chunk.samples.empty()) {
      end_ = chunk.first_sample + chunk.samples.size();
      const auto& s = chunk.samples.back();
      final_ = {s.q, s.qd, s.qdd, s.pose};
    }
  }

  [[nodiscard]] const Sample* find(std::uint64_t k) const {
    if (end_ != kNone && k >= end_) return &final_;
    const std::size_t slot = k % slots_.size();
    return tags_[slot] == k ? &slots_[slot] : nullptr;
  }
  [[nodiscard]] bool any() const { return received_; }

 private:
  static constexpr std::uint64_t kNone = std::numeric_limits<std::uint64_t>::max();
  std::vector<Sample> slots_;
  std::vector<std::uint64_t> tags_;
  Sample final_;
  std::uint64_t end_ = kNone;
  bool received_ = false;
};

class OwnController {
 public:
  OwnController(const dds::NodeOptions& node_options, const Options& o)
      : o_(o),
        node_(node_options, wire::NodeRole::controller),
        timing_(dds::loop_timing(o.timing, kPeriod, o.step_timeout_s)),
        kp_(to_vector(o.kp)), kd_(to_vector(o.kd)), ki_(to_vector(o.ki)), inertia_(to_vector(o.inertia)),
        limit_(to_vector(o.limit)), bias_limit_(to_vector(o.bias_limit)),
        // First-order low-pass after the backward difference (backward Euler of s / (τ s + 1)).
        smoothing_(1.0 / (1.0 + 2.0 * std::numbers::pi * o.velocity_cutoff_hz * kPeriod)) {
    // What the supervisor records as the joiner's announcement (summary.json: joined_controllers).
    std::ostringstream law;
    law << "law " << kLaw << " (joint PD + inertia feed-forward + bounded bias, kp " << o.kp[0] << " kd " << o.kd[0]
        << " ki " << o.ki[0] << ")";
    node_.status().state = wire::NodeState::starting;
    node_.status().message = law.str();
    node_.publish_status(true);

    // The QoS come from the bench's profiles, never re-declared: a joint-state reader whose
    // deadline or lease differ from the plant's writer would not match it.
    auto& p = node_.participant();
    joint_states_ = p.create_reader(dds::topics::joint_state, dds::profiles::joint_state(timing_),
                                    [this](const dds::Event& e) {
                                      // Middleware thread: note it, log it in housekeeping.
                                      if (e.kind == dds::EventKind::requested_incompatible_qos) incompatible_ = true;
                                    });
    trajectory_ = p.create_reader(dds::topics::trajectory, dds::profiles::trajectory());
    commands_ = p.create_writer(dds::topics::torque_command, dds::profiles::torque_command(timing_),
                                [this](const dds::Event& e) {
                                  if (e.kind == dds::EventKind::offered_incompatible_qos) incompatible_ = true;
                                });

    command_.controller_id = node_.name();
    command_.law = kLaw;
    command_.strength = static_cast<std::uint32_t>(o.strength);
    command_.forces.setZero(kActuators);
    bias_.setZero(kActuators);
    velocity_.setZero(kActuators);
    spdlog::info("{}: law {} on SPIDER4, strength {}, {} timing (step timeout {} s)", node_.name(), kLaw, o.strength,
                 o.timing, o.step_timeout_s);
  }

  // Serves until RUN_SHUTDOWN or SIGINT/SIGTERM; the exit code.
  int run() {
    while (!dds::stop_requested()) {
      if (!housekeeping()) break;
      take_trajectory();
      if (serve() == 0 && !joint_states_->wait(kWaitSlice)) {
        // Nothing to answer: an idle command. It keeps the writer alive (liveliness) and lets the
        // middleware settle ownership before a run's first step; readers skip it.
        wire::TorqueCommand idle = command_;
        idle.answers_sequence = wire::kAnswersNothing;
        idle.forces.setZero(kActuators);
        idle.diagnostics.resize(0);
        if (!commands_->write(idle)) commands_->assert_liveliness();
      }
    }
    update_status();
    node_.publish_status(true);
    spdlog::info("answered {} joint states ({} as owner, {} as standby), {} reference gaps, {} unanswered", answered_,
                 owned_, tracked_, gaps_, unanswered_);
    return 0;
  }

 private:
  void take_trajectory() {
    while (trajectory_->take(chunk_)) {
      if (std::abs(chunk_.step - kPeriod) > 1e-12 ||
          std::any_of(chunk_.samples.begin(), chunk_.samples.end(), [](const wire::TrajectorySample& s) {
            return s.q.size() != kActuators || s.qd.size() != kActuators || s.qdd.size() != kActuators ||
                   s.pose.size() != kPose;
          })) {
        ++bad_chunks_;  // another robot's plan: said once in housekeeping
        continue;
      }
      references_.insert(chunk_);
    }
  }

  // The reference of joint state k. In lockstep the plant waits for this answer, so a sample not
  // yet here is waited for (at most the step timeout, staying alive); else the last one is held.
  const References::Sample* reference_for(std::uint64_t k) {
    take_trajectory();
    const References::Sample* r = references_.find(k);
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(o_.step_timeout_s));
    while (r == nullptr && timing_.lockstep && Clock::now() < until && !dds::stop_requested()) {
      trajectory_->wait(kWaitSlice);
      commands_->assert_liveliness();
      take_trajectory();
      r = references_.find(k);
    }
    if (r != nullptr) {
      held_ = *r;
      have_held_ = true;
      return r;
    }
    ++gaps_;
    return have_held_ ? &held_ : nullptr;
  }

  // Answers every joint state waiting, each with a command naming its sequence number.
  std::size_t serve() {
    std::size_t served = 0;
    while (joint_states_->take(js_)) {
      if (js_.sequence_number == wire::kNoStep) continue;  // the plant between runs: nothing to answer
      if (js_.positions.size() != kActuators || js_.applied_command.size() != kActuators) {
        ++bad_states_;
        continue;
      }
      const References::Sample* ref = reference_for(js_.sequence_number);
      if (ref == nullptr) {
        ++unanswered_;
        continue;
      }
      compute(*ref);
      if (withhold_) continue;  // computed all the same: the filters and the bias advance
      if (!commands_->write(command_)) ++refused_;
      ++served;
    }
    // In real time only the newest of several waiting joint states was answered in time.
    if (!timing_.lockstep && served > 1) late_ += served - 1;
    return served;
  }

  void compute(const References::Sample& ref) {
    const auto start = Clock::now();
    const std::uint64_t k = js_.sequence_number;
    // Velocity from positions only, over the steps since the last joint state seen.
    if (seen_) {
      const double dt = static_cast<double>(k > last_k_ ? k - last_k_ : 1) * kPeriod;
      velocity_ = smoothing_ * velocity_ + (1.0 - smoothing_) * (js_.positions - last_q_) / dt;
    }
    seen_ = true;
    last_k_ = k;
    last_q_ = js_.positions;

    const Vec e = ref.q - js_.positions;
    // P: without the antagonistic part on q1..q4 (see the top).
    const Eigen::Vector4d n = antagonistic_direction(ref.pose, ref.q);
    const auto project = [&n](Vec v) {
      v.head<4>() -= n * n.dot(v.head<4>());
      return v;
    };
    const Vec e_learn = project(e);
    const Vec pd_ff = kp_.cwiseProduct(e) + kd_.cwiseProduct(ref.qd - velocity_) + inertia_.cwiseProduct(ref.qdd);
    // Standby while the plant applies another controller's commands (the name it reports).
    standby_ = !js_.applied_owner.empty() && js_.applied_owner != node_.name();
    if (standby_) {
      // A running mean until τ_s worth of samples came in, then the low-pass: a controller that
      // joined a moment ago starts from what the owner applies, not from zero.
      const double weight = std::max(kPeriod / o_.standby_filter_s, 1.0 / static_cast<double>(tracked_ + 1));
      bias_ += weight * (js_.applied_command - pd_ff - bias_);
      ++tracked_;
    } else {
      ++owned_;
    }
    Vec u = project(pd_ff + bias_);
    bool clipped = false;
    for (int i = 0; i < kActuators; ++i) {
      if (std::abs(u[i]) > limit_[i]) {
        u[i] = std::clamp(u[i], -limit_[i], limit_[i]);
        clipped = true;
      }
    }
    // The bias learns only while this command is applied, not while clipped, and not beyond its
    // bound (it may come back from beyond it, where a hand-over may have left it).
    if (!standby_ && !clipped) {
      for (int i = 0; i < kActuators; ++i) {
        const double next = bias_[i] + kPeriod * ki_[i] * e_learn[i];
        if (std::abs(next) <= bias_limit_[i] || std::abs(next) < std::abs(bias_[i])) bias_[i] = next;
      }
    }
    if (clipped) ++saturated_;

    withhold_ = false;
    if (timed_swap_ && js_.sim_time + 0.5 * kPeriod >= timed_swap_->at_s) {
      if (timed_swap_->mine) {
        command_.strength = timed_swap_->strength;
      } else {
        withhold_ = true;
      }
      timed_swap_.reset();
    }
    command_.answers_sequence = k;
    command_.forces = u;
    // The law's internals for the bench's record (signals.csv diag*): the bias of q1..q4, the
    // error of q1..q4.
    command_.diagnostics.resize(8);
    command_.diagnostics << bias_.head(4), e.head(4);
    command_.compute_time_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
    ++answered_;
    last_sim_time_ = js_.sim_time;
  }

  // Run control (RUN_SWAP / RUN_SET_STRENGTH for this controller, RUN_SHUTDOWN) and status;
  // false once the run asks this controller to leave.
  bool housekeeping() {
    const auto now = Clock::now();
    if (now - last_housekeeping_ < kHousekeeping) return true;
    last_housekeeping_ = now;
    bool keep_running = true;
    wire::RunControl rc;
    while (node_.next_command(rc)) {
      switch (rc.command) {
        case wire::RunCommandKind::swap:
          // `hil swap --at T`, said to every controller: at the first step at or after T the one
          // it names (argument) raises its strength and every other one withholds its answer to
          // that step, so the plant has one answer there (the same step on every lockstep run).
          if (rc.target.empty() && rc.at_time_s > 0.0) {
            if (rc.at_time_s <= last_sim_time_ + 0.5 * kPeriod) break;  // its step has passed
            const bool mine = rc.argument == node_.name();
            if (!timed_swap_ || timed_swap_->at_s != rc.at_time_s) {
              spdlog::info("timed swap at t = {} s: {}", rc.at_time_s,
                           mine ? "this controller takes over" : rc.argument + " takes over; this one withholds that answer");
            }
            timed_swap_ = TimedSwap{rc.at_time_s, mine, static_cast<std::uint32_t>(std::max(0.0, std::round(rc.value)))};
            break;
          }
          [[fallthrough]];
        case wire::RunCommandKind::set_strength: {
          if (rc.target != node_.name()) break;  // a swap names the controller it raises
          const double v = std::round(rc.value);
          if (!(v >= 0.0 && v <= static_cast<double>(std::numeric_limits<std::int32_t>::max()))) {
            spdlog::error("run control {}: strength {} is not in 0..{}; kept {}", rc.id, rc.value,
                          std::numeric_limits<std::int32_t>::max(), command_.strength);
            break;
          }
          // The supervisor repeats a swap until the plant applies it: act once.
          if (command_.strength == static_cast<std::uint32_t>(v)) break;
          // The strength travels in every command; the plant picks the strongest live one.
          spdlog::info("ownership strength {} -> {} ({})", command_.strength, v,
                       rc.command == wire::RunCommandKind::swap ? "hil swap" : "set strength");
          command_.strength = static_cast<std::uint32_t>(v);
          break;
        }
        case wire::RunCommandKind::start:
          spdlog::info("run started ({} s simulated)", rc.value);
          break;
        case wire::RunCommandKind::shutdown:
          spdlog::info("shutdown requested");
          keep_running = false;
          break;
        default:
          break;  // stop, rearm, configure, retire: the plant's and the supervisor's business
      }
    }
    if (incompatible_.exchange(false)) {
      spdlog::error("QoS incompatible with the plant's: give the run's --timing and --step-timeout (the scenario's "
                    "timing and step_timeout_s, default 2 s)");
    }
    if (bad_chunks_ > 0 && !said_bad_chunks_) {
      spdlog::error("trajectory chunks that are not SPIDER4's (6 actuators, 0.4 ms step) ignored: is this a SPIDER4 run?");
      said_bad_chunks_ = true;
    }
    if (answered_ > 0 && (!said_owner_ || said_standby_ != standby_)) {
      if (standby_) {
        spdlog::info("hot standby: the plant applies '{}' (sample {})", js_.applied_owner, js_.sequence_number);
      } else {
        spdlog::info("owner: the plant applies this controller's commands (sample {})", js_.sequence_number);
      }
      said_owner_ = true;
      said_standby_ = standby_;
    }
    const auto before = node_.status().state;
    if (now - last_status_ >= kStatusEvery || before == wire::NodeState::starting) {
      last_status_ = now;
      update_status();
      if (before != node_.status().state) {
        spdlog::info("state {} -> {}", dds::state_name(before), dds::state_name(node_.status().state));
      }
      node_.publish_status(false);
    }
    if (!keep_running) {
      // Leaving on request: the supervisor's record of a retired controller ends DONE.
      update_status();
      node_.status().state = wire::NodeState::done;
      node_.publish_status(true);
    }
    return keep_running;
  }

  // STARTING until the plan arrives, READY until a joint state was answered with an owner known,
  // then RUNNING (its commands applied) or STANDBY (tracking another's, once its bias has followed
  // the owner for τ_s): the supervisor hands the plant only to a controller that is tracking.
  void update_status() {
    wire::NodeStatus& st = node_.status();
    if (!references_.any()) {
      st.state = wire::NodeState::starting;
    } else if (answered_ == 0 || js_.applied_owner.empty() ||
               (standby_ && static_cast<double>(tracked_) * kPeriod < o_.standby_filter_s)) {
      st.state = wire::NodeState::ready;
    } else {
      st.state = standby_ ? wire::NodeState::standby : wire::NodeState::running;
    }
    st.sim_time = last_sim_time_;
    st.samples = answered_;
    st.offered_deadline_missed = static_cast<std::uint32_t>(commands_->status().offered_deadline_missed);
    st.requested_deadline_missed = static_cast<std::uint32_t>(joint_states_->status().requested_deadline_missed);
    st.late_commands = static_cast<std::uint32_t>(late_);
    st.saturated_commands = static_cast<std::uint32_t>(saturated_);
    st.rejected_commands = static_cast<std::uint32_t>(refused_);
    st.matched_writers = static_cast<std::uint32_t>(std::max(joint_states_->status().matched_writers, 0));
    std::ostringstream msg;
    msg << kLaw << " strength " << command_.strength << " owner "
        << (js_.applied_owner.empty() ? "-" : js_.applied_owner) << " owned " << owned_ << " tracked " << tracked_
        << " gaps " << gaps_ << " unanswered " << unanswered_ << " bad states " << bad_states_;
    st.message = msg.str();
  }

  Options o_;
  dds::Node node_;
  dds::LoopTiming timing_;
  Vec kp_, kd_, ki_, inertia_, limit_, bias_limit_;
  double smoothing_;
  std::unique_ptr<dds::Reader<wire::JointState>> joint_states_;
  std::unique_ptr<dds::Reader<wire::TrajectoryChunk>> trajectory_;
  std::unique_ptr<dds::Writer<wire::TorqueCommand>> commands_;
  std::atomic<bool> incompatible_{false};

  References references_;
  References::Sample held_;
  bool have_held_ = false;
  wire::JointState js_;
  wire::TrajectoryChunk chunk_;
  wire::TorqueCommand command_;
  Vec bias_, velocity_, last_q_;
  std::uint64_t last_k_ = 0;
  bool seen_ = false, standby_ = false;
  double last_sim_time_ = 0.0;
  struct TimedSwap {
    double at_s;
    bool mine;               // this controller takes over; else it withholds that answer
    std::uint32_t strength;  // its strength from then on, if mine
  };
  std::optional<TimedSwap> timed_swap_;
  bool withhold_ = false;  // the answer just computed is not to be written (a timed swap's step)

  std::uint64_t answered_ = 0, owned_ = 0, tracked_ = 0, gaps_ = 0, unanswered_ = 0, refused_ = 0;
  std::uint64_t late_ = 0, saturated_ = 0, bad_chunks_ = 0, bad_states_ = 0;
  bool said_bad_chunks_ = false, said_owner_ = false, said_standby_ = false;
  Clock::time_point last_housekeeping_{}, last_status_{};
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"own-controller: a joint-space PD + feed-forward + bounded bias for SPIDER4, a user's own controller "
               "for the HIL bench. It joins a run on its domain as a hot standby; `hil swap --to NAME` hands it the "
               "plant."};
  app.footer("Exit codes: 0 after RUN_SHUTDOWN (hil retire) or SIGINT/SIGTERM; 2 for bad options or a failed start.");
  dds::NodeOptions node_options;
  Options o;
  dds::add_node_options(app, node_options, "ctl-own");
  app.add_option("--timing", o.timing, "the run's timing (scenario `timing`)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s, "the run's step timeout in s (scenario `step_timeout_s`)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--strength", o.strength, "ownership strength while standing by (sent in every command)")
      ->check(CLI::Range(0, std::numeric_limits<std::int32_t>::max()))
      ->capture_default_str();
  app.add_option("--kp", o.kp, "proportional gains q1..q4 phi psi (N·m/rad)")->expected(kActuators)->capture_default_str();
  app.add_option("--kd", o.kd, "derivative gains (N·m·s/rad)")->expected(kActuators)->capture_default_str();
  app.add_option("--ki", o.ki, "bias learning (integral) gains (N·m/(rad·s))")->expected(kActuators)->capture_default_str();
  app.add_option("--inertia", o.inertia, "feed-forward inertias (kg·m²)")->expected(kActuators)->capture_default_str();
  app.add_option("--torque-limit", o.limit, "command limits (N·m)")->expected(kActuators)->capture_default_str();
  app.add_option("--bias-limit", o.bias_limit, "bound of the learned bias (N·m)")->expected(kActuators)->capture_default_str();
  app.add_option("--standby-filter", o.standby_filter_s, "time constant of the standby's bias tracking (s)")
      ->capture_default_str();
  app.add_option("--velocity-cutoff", o.velocity_cutoff_hz, "low-pass cutoff of the velocity estimate (Hz)")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
    validate(o);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "own-controller: %s\n", e.what());
    return 2;
  }
  dds::setup_logging(node_options);
  dds::install_stop_handlers();
  try {
    OwnController controller(node_options, o);
    return controller.run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
