#include "hil/supervisor/batch_run.hpp"

#include "control_loop.hpp"
#include "hil/controller/law.hpp"
#include "hil/dds/qos.hpp"
#include "hil/planner/wire_chunk.hpp"
#include "hil/robots/robot.hpp"
#include "hil/supervisor/disturbance_feed.hpp"
#include "hil/supervisor/run_plan.hpp"
#include "hil/supervisor/run_recorder.hpp"
#include "plant_loop.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

namespace hil::supervisor {

namespace {

using Clock = std::chrono::steady_clock;

// The plan is handed out this far ahead of the plant (hil-planner: 2 s; any horizon gives the
// same numbers as long as sample k is there at step k).
constexpr double kPlanAheadS = 1.0;

// One controller of the scenario: its nominal model, law, per-sample loop, reference memory and
// swap schedule, as hil-controller builds them.
struct Controller {
  Controller(const Scenario& s, const ControllerSpec& spec)
      : nominal(robots::make_robot(s.robot)),
        law(controller::make_law(s.robot, spec.law, spec.gains, *nominal)),
        loop(*law, spec.name, static_cast<std::uint32_t>(spec.strength)),
        references(static_cast<std::size_t>(dds::profiles::trajectory().depth) * wire::kMaxChunkSamples,
                   nominal->info().actuators, nominal->info().dof),
        swaps(schedule(s), spec.name, nominal->info().period_s) {}

  static std::vector<controller::ScheduledSwap> schedule(const Scenario& s) {
    std::vector<controller::ScheduledSwap> out;
    for (const auto& sw : s.swaps) out.push_back({sw.at_s, sw.to, sw.strength});
    return out;
  }

  std::unique_ptr<robots::Robot> nominal;
  std::unique_ptr<controller::ControlLaw> law;
  controller::ControlLoop loop;
  controller::ReferenceBuffer references;
  controller::SwapSchedule swaps;
};

}  // namespace

std::unique_ptr<planner::TrajectoryStream> batch_plan(const Scenario& s) {
  if (s.timing != "lockstep") {
    throw ScenarioError(s.file + ": 'timing': " + s.timing +
                        " runs on the wall clock and needs the processes (hil run); a batch run is lockstep");
  }
  try {
    return plan_scenario(s);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::exception& e) {
    throw ScenarioError(s.file + ": 'program': " + e.what());
  }
}

int run_in_process(const Scenario& s, const std::string& out, const std::function<bool()>& stop_requested,
                   bool record) {
  const auto started = Clock::now();
  const std::unique_ptr<planner::TrajectoryStream> stream = batch_plan(s);
  const plant::PlantOptions plant_options = supervisor::plant_options(s);
  const dds::LoopTiming timing = dds::loop_timing(s.timing, stream->step(), s.step_timeout_s);
  plant::PlantLoop plant(plant_options, static_cast<std::int64_t>(timing.ownership_lease.count()));
  std::vector<std::unique_ptr<Controller>> controllers;
  for (const auto& spec : s.controllers) controllers.push_back(std::make_unique<Controller>(s, spec));
  RunRecorder recorder(s, out, record);
  DisturbanceFeed feed(s, [&](const wire::ContactWrench& w) {
    recorder.record_wrench(w);
    if (!plant.wrenches().add(w, plant.sim_time(plant.steps_done()))) {
      spdlog::warn("contact wrench {} from '{}' refused: non-finite values or negative duration", w.id, w.source);
    }
  });

  // The plan, chunk by chunk, to everyone who reads it.
  planner::TrajectoryChunk core_chunk;
  wire::TrajectoryChunk chunk;
  std::uint32_t chunk_index = 0;
  bool plan_done = false;
  const std::string plan_id = "batch";
  std::uint64_t handed_out = 0;  // samples
  const auto hand_out_next_chunk = [&] {
    if (plan_done || !stream->next_chunk(core_chunk, wire::kMaxChunkSamples)) {
      plan_done = true;
      return false;
    }
    handed_out += core_chunk.samples.size();
    planner::to_wire(core_chunk, chunk_index++, plan_id, chunk);
    recorder.add_chunk(chunk);
    feed.add_chunk(chunk);
    for (auto& c : controllers) c->references.insert(chunk);
    return true;
  };
  const auto ahead = static_cast<std::uint64_t>(std::ceil(kPlanAheadS / stream->step()));
  const auto hand_out_until = [&](std::uint64_t k) {
    while (handed_out < k + ahead && hand_out_next_chunk()) {
    }
  };

  hand_out_until(0);
  feed.emit_scripted();
  recorder.start(s.duration_s.value_or(stream->duration() + s.settle_s));
  const auto steps = static_cast<std::uint64_t>(std::round(recorder.duration() / stream->step()));
  const auto period_ns = static_cast<std::int64_t>(std::llround(stream->step() * 1e9));
  // The arbiter's clock: simulated time, so that leases count periods as the plant's do in lockstep.
  const auto clock_at = [&](std::uint64_t k) { return static_cast<std::int64_t>(k) * period_ns; };

  // Before step 0 every controller says who it is (hil-controller's idle commands), so the
  // strongest owns the plant from the first step.
  for (auto& c : controllers) {
    wire::TorqueCommand presence = c->loop.command();
    presence.answers_sequence = wire::kAnswersNothing;
    presence.forces.setZero();
    presence.diagnostics.setZero(0);
    recorder.record_command(presence);
    plant.offer(presence, clock_at(0), clock_at(0), 0);
  }

  plant.reset_run();
  std::string failure;
  for (std::uint64_t k = 0; k < steps; ++k) {
    if (k % 1024 == 0 && stop_requested()) {
      failure = "interrupted";
      break;
    }
    hand_out_until(k);
    const double t = plant.sim_time(k);
    if (plant_options.wait_wrench_horizon) {
      while (!plant.wrenches().complete_at(t) && hand_out_next_chunk()) {
      }
      if (!plant.wrenches().complete_at(t)) {
        throw std::logic_error("batch run: the contact-wrench schedule ends at " +
                               std::to_string(plant.wrenches().horizon()) + " s, before step " + std::to_string(k));
      }
    }
    plant.set_wrench(k);
    plant.fill_records(k, true);
    recorder.record(plant.truth());
    const wire::JointState& joint_state = plant.joint_state();
    const std::int64_t now = clock_at(k);
    for (auto& c : controllers) {
      const controller::Reference* reference = c->references.find(k);
      if (reference == nullptr) {
        throw std::logic_error("batch run: no plan sample " + std::to_string(k) + " for " + c->loop.command().controller_id);
      }
      const bool withhold = c->swaps.before_answer(joint_state.sim_time, c->loop);
      if (!c->loop.answer(joint_state, *reference)) continue;  // refused (not finite): the plant holds
      c->references.advance_to(k);
      if (withhold) continue;
      recorder.record_command(c->loop.command());
      plant.offer(c->loop.command(), now, now, k);
    }
    const plant::Decision decision = plant.decide(k, now, /*allow_failover_now=*/true);
    if (plant.safe_stop()) {
      plant.ignore(decision);
    } else if (decision.command != nullptr) {
      plant.apply(decision, 0.0, now);
    } else {
      plant.count_late(k, true, s.step_timeout_s);
    }
    if (plant.step()) spdlog::warn("{}; braking to rest", plant.safe_stop_text());
  }
  spdlog::info("plant: done: {} of {} steps, {}", plant.steps_done(), steps, plant.counters_text());

  RunFacts facts;
  facts.run_id = "batch";
  facts.rejected_commands = plant.rejected();
  facts.late_commands = plant.late();
  facts.nodes["plant"] = {{"state", "done"},
                          {"vendor", "none (one process)"},
                          {"rejected_commands", plant.rejected()},
                          {"late_commands", plant.late()},
                          {"saturated_commands", plant.saturated()},
                          {"message", plant.counters_text()}};
  facts.wall_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  facts.interrupted = failure == "interrupted";
  recorder.set_milling_segments(feed.milling_segments());
  const bool completed = failure.empty() && recorder.samples() >= recorder.expected_samples();
  if (!completed && failure.empty()) {
    failure = "the plant stepped " + std::to_string(recorder.samples()) + " of " +
              std::to_string(recorder.expected_samples()) + " steps";
  }
  return recorder.finish(completed, failure, facts);
}

}  // namespace hil::supervisor
