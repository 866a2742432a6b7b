#pragma once
// The timing contract of SYSTEM.md as named QoS profiles. This is the only place where QoS
// values are chosen; the backends translate a QosProfile to their vendor's policies.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>

namespace hil::dds {

using Duration = std::chrono::nanoseconds;

enum class Reliability { best_effort, reliable };
enum class Durability { volatile_, transient_local };
enum class History { keep_last, keep_all };
enum class Ownership { shared, exclusive };
// MANUAL_BY_TOPIC: both vendors' readers notice a killed writer within the lease (AUTOMATIC
// waited for the 10-20 s participant lease in Fast DDS 2.9; see shared/notes/dds-on-debian12.md).
enum class Liveliness { automatic, manual_by_topic };

struct QosProfile {
  Reliability reliability = Reliability::reliable;
  Durability durability = Durability::volatile_;
  History history = History::keep_last;
  std::int32_t depth = 1;
  // KEEP_ALL: the most samples a history holds. A writer past it waits (up to max_blocking) for
  // the oldest to be acknowledged; a reader past it refuses samples until some are taken.
  std::int32_t keep_all_samples = 100000;
  // The writer keeps its samples after every reader acknowledged them (its history is
  // transient-local; readers stay volatile). For the topics whose writers write at the loop's
  // rate or all run long: on Fast DDS 2.9 a volatile writer's history can keep a hole that every
  // heartbeat then announces, at a cost that grows with the run (fastdds_backend.cpp,
  // keep_history_contiguous). Not for topics a tool writes the moment it matches (run control,
  // wrenches): a reader that has not matched the writer yet may then never get those samples.
  bool keep_acknowledged = false;
  std::optional<Duration> deadline;
  Ownership ownership = Ownership::shared;
  std::int32_t strength = 0;
  Liveliness liveliness = Liveliness::automatic;
  std::optional<Duration> lease;
  // How long a reliable write may wait for room (the readers' acknowledgements) before it fails.
  // The vendors' default is 100 ms; see trajectory() in qos.cpp for where that is too short.
  Duration max_blocking{100'000'000};
};

// How the control loop keeps time; the deadline of the loop topics derives from it.
struct LoopTiming {
  Duration period{200'000};                    // ARROW 0.2 ms, SPIDER4 0.4 ms
  Duration deadline_slack{200'000};            // stated slack on top of one period
  Duration liveliness_lease{50'000'000};       // the loop topics' LIVELINESS lease
  // The plant's arbiter: a controller silent this long is not live and cannot own the plant.
  // Real time: the liveliness lease. Lockstep: the step timeout, so that a process stalled for
  // less than that (a loaded machine stalls one for hundreds of ms) changes no number of the run.
  Duration ownership_lease{50'000'000};
  bool lockstep = false;                        // the plant waits for each answer (see loop_timing)
};

// The shortest real-time deadline of the loop topics (why: loop_timing in qos.cpp). Fast DDS 2.9
// still reports a miss after the whole milliseconds below it (1 ms), Cyclone DDS after 1.5 ms.
inline constexpr Duration kMinRealtimeDeadline{1'500'000};

// The one LoopTiming plant and controllers both use (the contract of the nodes' brief):
//   "realtime": period = the robot's period, deadline = period + slack, the slack at least one
//               period and the deadline at least kMinRealtimeDeadline; lease 50 ms.
//   "lockstep": wall-clock deadlines mean nothing, so period = step timeout (deadline = twice the
//               step timeout), liveliness lease 200 ms (a waiting controller asserts liveliness
//               at least every 50 ms) and ownership lease = the step timeout.
// Throws std::invalid_argument naming the bad value (timing not realtime/lockstep, or a period
// or step timeout that is not a positive finite number of seconds).
LoopTiming loop_timing(std::string_view timing, double period_s, double step_timeout_s);

namespace profiles {

// Plant → controllers: one sample per period, missed deadlines counted on both sides.
QosProfile joint_state(const LoopTiming& timing);
// Controllers → plant: every controller's answers, each carrying its strength. SHARED ownership:
// the plant chooses whose answer to apply, per step (plant/src/command_arbiter.hpp), because
// with EXCLUSIVE ownership the middleware hides the hot standby's answers until the owner's lease
// runs out (50 ms, 125 SPIDER4 periods of held commands after a kill), and a Fast DDS 2.9 reader
// also hands the instance over at every missed deadline (measured, SPIDER4 at 2.5 kHz with a hot
// standby: about 1,300 owner changes in 3 s and a 10-16 mm RMSE). With the choice in the plant,
// ownership follows the strength field and liveliness only, the same on every vendor, and a
// standby's answer to the very step is at hand the moment the owner falls silent.
QosProfile torque_command(const LoopTiming& timing);
// The plant's reader of torque commands: as torque_command, but it requests no deadline (a late
// answer is the plant's to count and hold; writers still offer theirs and count their own misses),
// and it keeps more samples, because every controller's answers now share its one instance: in
// lockstep a standby catching up writes a burst of answers, which must not push the owner's
// answer to the plant's step out of the history before the plant takes it.
QosProfile torque_command_plant_reader(const LoopTiming& timing);
// The supervisor's reader of every controller's commands, for the record: it requests no deadline
// and a lease no writer exceeds (requested must not be shorter than offered, so it matches every
// controller's offer), and keeps up to 4096 samples so a busy supervisor loses none of the
// 2.5 kHz answers of several controllers between two polls. KEEP_LAST: it never holds a
// controller back.
QosProfile torque_command_recorder();
// A live view's reader of the commands: the recorder's, best effort. A view only plots them
// (decimated) and counts them, and must not load the run. Reliable, in a run whose supervisor
// was slower (an experiment), two views spent most of their time in Fast DDS's GAP handling,
// more as the run went on, until they took a core and the run stalled; best effort, not.
QosProfile torque_command_monitor();
// Plant → supervisor, for metrics: nothing may be lost, so the plant is flow-controlled.
QosProfile plant_truth();
// Planner → controllers: the whole plan, also for a controller that joins late (a swap).
QosProfile trajectory();
// Supervisor → plant.
QosProfile contact_wrench();
// Supervisor/tools → every node.
QosProfile run_control();
// Every node → supervisor, a few times a second; the writer's lease shows a process has died.
QosProfile node_status();

}  // namespace profiles

}  // namespace hil::dds
