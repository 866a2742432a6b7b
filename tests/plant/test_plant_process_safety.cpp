// The plant process survives a bad controller: non-finite, wrongly sized and over-limit
// commands are rejected or clamped and counted, never applied; a controller that falls silent
// makes it brake to a safe stop that RUN_REARM clears; of two controllers the stronger one is
// applied, and the weaker takes over when the stronger goes away. Real processes, real DDS.

#include "plant_process_support.hpp"

namespace hil::plant::test {
namespace {

TEST(PlantProcess, BadCommandsAreRejectedOrClampedCountedAndNeverApplied) {
  constexpr int kDomain = 65;
  ReferenceConfig config;
  config.seed = 3;
  const PlantSimulator reference = config.simulator();
  const auto& info = reference.info();
  const double duration = 0.1;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / reference.period_s()));

  auto args = config.plant_args();
  args.insert(args.end(), {"--timing", "lockstep", "--step-timeout", "2"});
  PlantProcess plant(Vendor::cyclonedds, kDomain, args, "bad");
  TestSide side(Vendor::fastdds, kDomain, dds::loop_timing("lockstep", reference.period_s(), 2.0));
  auto writer = side.command_writer();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  const double over_limit = 40.0 * info.force_limit[0];
  TestPd pd("arrow", 0.25);
  RunRecord rec;
  side.send(wire::RunCommandKind::start, duration);
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec, [&](std::uint64_t k, hil::robots::ActuatorVector& f) {
    if (k == 100) f[2] = std::numeric_limits<double>::quiet_NaN();
    if (k == 200) f[0] = over_limit;
    if (k == 300) f.conservativeResize(3);
    return true;
  });
  ASSERT_EQ(rec.truths.size(), steps) << plant.log();
  ASSERT_EQ(rec.joint_states.size(), steps);

  // The NaN: rejected, the previous command held.
  const auto& after_nan = rec.joint_states[101];
  EXPECT_NE(after_nan.flags & wire::kFlagCommandRejected, 0U);
  EXPECT_NE(after_nan.flags & wire::kFlagCommandHeld, 0U);
  EXPECT_EQ(after_nan.applied_answer, 99U);
  EXPECT_EQ(max_abs_diff(after_nan.applied_command, rec.joint_states[100].applied_command), 0.0);
  EXPECT_EQ(max_abs_diff(rec.truths[101].applied_command, *rec.sent[99]), 0.0);
  // The over-limit force: clamped to the limit, the rest applied as sent.
  const auto& after_big = rec.truths[201];
  EXPECT_NE(after_big.flags & wire::kFlagSaturated, 0U);
  EXPECT_EQ(rec.joint_states[201].applied_answer, 200U);
  EXPECT_EQ(after_big.applied_command[0], info.force_limit[0]);
  EXPECT_EQ(max_abs_diff(after_big.applied_command.tail(info.actuators - 1), rec.sent[200]->tail(info.actuators - 1)),
            0.0);
  // The wrong size: rejected, the previous command held.
  EXPECT_NE(rec.joint_states[301].flags & wire::kFlagCommandRejected, 0U);
  EXPECT_EQ(rec.joint_states[301].applied_answer, 299U);
  EXPECT_EQ(max_abs_diff(rec.truths[301].applied_command, *rec.sent[299]), 0.0);
  // Nothing non-finite or beyond a limit was ever applied.
  for (const auto& t : rec.truths) {
    ASSERT_EQ(t.applied_command.size(), info.actuators);
    ASSERT_TRUE(t.applied_command.allFinite()) << "step " << t.sequence_number;
    for (int i = 0; i < info.actuators; ++i) ASSERT_LE(std::abs(t.applied_command[i]), info.force_limit[i]);
  }
  expect_replay_matches(config, rec, steps);

  // Counted in NodeStatus: the three bad commands plus any the PD itself drove past a limit.
  std::uint32_t saturated_by_pd = 0;
  for (std::uint64_t k = 0; k + 1 < steps; ++k) {
    const auto& f = *rec.sent[k];
    if (k == 100 || k == 200 || k == 300) continue;
    if ((f.cwiseAbs() - info.force_limit).maxCoeff() > 0.0) {
      ++saturated_by_pd;
    }
  }
  ASSERT_TRUE(side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s));
  EXPECT_EQ(side.last_status->rejected_commands, 2U);
  EXPECT_EQ(side.last_status->saturated_commands, 1U + saturated_by_pd);
  EXPECT_EQ(side.last_status->late_commands, 0U);
  side.send(wire::RunCommandKind::shutdown);
  ASSERT_TRUE(plant.process->wait(10s).has_value());
  const std::string log = plant.log();
  EXPECT_NE(log.find("rejected command from 'test-ctl' answering 100"), std::string::npos) << log;
  EXPECT_NE(log.find("saturated command from 'test-ctl' answering 200"), std::string::npos) << log;
}

TEST(PlantProcess, SilentControllerBrakesToSafeStopAndRearmClearsIt) {
  constexpr int kDomain = 66;
  constexpr std::uint64_t kLastAnswer = 299;
  // Long enough that a loaded machine never makes an answer before the silence late (0.05 s did).
  constexpr double kStepTimeout = 0.5;
  ReferenceConfig config;
  const PlantSimulator reference = config.simulator();
  const int watchdog = reference.config().watchdog_periods;
  const double duration = 30.0;  // ample: in safe stop the plant steps without waiting
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / reference.period_s()));

  auto args = config.plant_args();
  args.insert(args.end(), {"--timing", "lockstep", "--step-timeout", "0.5"});
  PlantProcess plant(Vendor::fastdds, kDomain, args, "safestop");
  TestSide side(Vendor::cyclonedds, kDomain, dds::loop_timing("lockstep", reference.period_s(), kStepTimeout));
  auto writer = side.command_writer();
  ASSERT_TRUE(side.wait_ready(1)) << plant.log();

  TestPd pd("arrow", 0.0);  // hold home
  RunRecord rec;
  bool answering = true;
  const AnswerHook hook = [&](std::uint64_t k, hil::robots::ActuatorVector&) { return answering && (k <= kLastAnswer || k > 1000); };
  auto status_is = [&](wire::NodeState s) {
    return [&side, s] {
      side.poll_status();
      return side.last_status && side.last_status->state == s;
    };
  };
  side.send(wire::RunCommandKind::start, duration);
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec, hook, status_is(wire::NodeState::safe_stop), 30s);
  ASSERT_TRUE(side.last_status && side.last_status->state == wire::NodeState::safe_stop) << plant.log();
  EXPECT_NE(side.last_status->message.find("watchdog"), std::string::npos) << side.last_status->message;
  EXPECT_EQ(side.last_status->late_commands, static_cast<std::uint32_t>(watchdog));

  // Not answering, the plant keeps stepping, braking to rest, without waiting for commands.
  answering = false;
  ASSERT_FALSE(rec.truths.empty());
  const std::uint64_t before_window = rec.truths.back().sequence_number;
  const auto window_start = Clock::now();
  const auto until = window_start + 400ms;
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec, hook, [&] { return Clock::now() > until; });
  const double window_s = std::chrono::duration<double>(Clock::now() - window_start).count();
  std::uint64_t first_flagged = steps;
  for (const auto& t : rec.truths) {
    if (t.flags & wire::kFlagSafeStop) {
      first_flagged = t.sequence_number;
      break;
    }
  }
  // The first unanswered step is kLastAnswer + 1; after `watchdog` silent periods the latch.
  EXPECT_EQ(first_flagged, kLastAnswer + 1 + static_cast<std::uint64_t>(watchdog));
  for (const auto& t : rec.truths) {
    if (t.sequence_number >= first_flagged) {
      ASSERT_NE(t.flags & wire::kFlagSafeStop, 0U) << t.sequence_number;
    }
  }
  ASSERT_FALSE(rec.truths.empty());
  const auto& braked = rec.truths.back();
  const std::uint64_t steps_in_stop = braked.sequence_number - first_flagged;
  // Truths come in behind the status: the window may open before the latch's step is seen.
  const std::uint64_t steps_in_window = braked.sequence_number - std::max(before_window, first_flagged);
  // A plant that still waited for an answer in safe stop would spend kStepTimeout on each step: at
  // most window_s / kStepTimeout + 1 steps in the window (2 for 0.4 s and 0.5 s). Ask for 4 times
  // that. The bound is kept this low on purpose: a plant that does not wait free-runs (hundreds to
  // thousands of steps in 0.4 s, fewer on a loaded machine), and how many is not what is tested.
  const double waiting_plant_steps = window_s / kStepTimeout + 1.0;
  std::printf("safe stop at step %llu; %llu steps since, %llu of them in %.3f s of wall while braking "
              "(a waiting plant: at most %.1f); |v| now %.3g\n",
              static_cast<unsigned long long>(first_flagged), static_cast<unsigned long long>(steps_in_stop),
              static_cast<unsigned long long>(steps_in_window), window_s, waiting_plant_steps,
              braked.pose_velocity.norm());
  EXPECT_GE(window_s, 0.4);
  EXPECT_GT(static_cast<double>(steps_in_window), 4.0 * waiting_plant_steps) << "the plant waited in safe stop";
  EXPECT_LT(braked.joint_velocities.cwiseAbs().maxCoeff(), 1e-3) << "not braked to rest";
  EXPECT_NE(rec.joint_states.back().flags & wire::kFlagSafeStop, 0U);
  EXPECT_TRUE(reference.robot().workspace_violation(braked.pose).empty());

  // RUN_REARM: the plant holds until the next command, then applies commands again.
  answering = true;
  const std::size_t seen_before = rec.joint_states.size();
  side.send(wire::RunCommandKind::rearm);
  std::size_t answered_after = 0;
  answer_lockstep(side, *writer, "test-ctl", pd, steps, rec, [&](std::uint64_t, hil::robots::ActuatorVector&) { return true; },
                  [&] {
                    answered_after = 0;
                    for (std::size_t i = seen_before; i < rec.joint_states.size(); ++i) {
                      const auto& js = rec.joint_states[i];
                      if (!(js.flags & wire::kFlagSafeStop) && js.applied_answer + 1 == js.sequence_number) ++answered_after;
                    }
                    return answered_after >= 200;
                  },
                  30s);
  EXPECT_GE(answered_after, 200U) << plant.log();
  side.poll_status();
  EXPECT_EQ(side.last_status->state, wire::NodeState::running) << side.last_status->message;
  EXPECT_EQ(rec.truths.back().flags & wire::kFlagSafeStop, 0U);

  side.send(wire::RunCommandKind::stop);
  ASSERT_TRUE(side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s));
  EXPECT_LT(side.last_status->samples, steps) << "RUN_STOP did not end the run early";
  side.send(wire::RunCommandKind::shutdown);
  const auto rc = plant.process->wait(10s);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 0);
  const std::string log = plant.log();
  EXPECT_NE(log.find("safe stop: watchdog"), std::string::npos) << log;
  EXPECT_NE(log.find("RUN_REARM"), std::string::npos) << log;
}

TEST(PlantProcess, StrongerControllerIsAppliedAndTheWeakerTakesOverWhenItGoes) {
  constexpr int kDomain = 67;
  constexpr std::uint64_t kStrongGoes = 300;
  ReferenceConfig config;
  const PlantSimulator reference = config.simulator();
  const double duration = 0.2;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / reference.period_s()));
  const dds::LoopTiming timing = dds::loop_timing("lockstep", reference.period_s(), 0.5);

  auto args = config.plant_args();
  args.insert(args.end(), {"--timing", "lockstep", "--step-timeout", "0.5", "--log-level", "debug"});
  PlantProcess plant(Vendor::cyclonedds, kDomain, args, "owner");
  TestSide side(Vendor::fastdds, kDomain, timing);
  auto weak = side.command_writer();
  auto strong_participant = dds::Participant::create(Vendor::cyclonedds, {kDomain, "strong-ctl"});
  auto strong = side.command_writer(strong_participant.get());
  ASSERT_TRUE(side.wait_ready(2)) << plant.log();

  TestPd pd("arrow", 0.25);
  RunRecord rec;
  std::vector<std::optional<hil::robots::ActuatorVector>> weak_sent(steps), strong_sent(steps);
  side.send(wire::RunCommandKind::start, duration);
  const auto end = Clock::now() + 60s;
  // Until every joint state is in as well: the last one can come after the last truth.
  while ((rec.truths.size() < steps || rec.joint_states.size() < steps) && Clock::now() < end) {
    wire::JointState js;
    while (side.joint_states->take(js)) {
      if (js.sequence_number == wire::kNoStep) continue;  // the plant between runs
      rec.joint_states.push_back(js);
      const std::uint64_t k = js.sequence_number;
      hil::robots::ActuatorVector forces = pd.command(js.positions, js.sim_time);
      if (k == kStrongGoes) strong.reset();  // the stronger controller goes away
      if (strong) {
        strong->write(make_command(k, "strong", 20, forces));
        strong_sent[k] = forces;
      }
      forces[0] += 1.0;  // the standby's command differs, so the truth shows whose was applied
      weak->write(make_command(k, "weak", 10, forces));
      weak_sent[k] = forces;
    }
    drain_truths(side, rec);
    side.joint_states->wait(2ms);
  }
  ASSERT_EQ(rec.truths.size(), steps) << plant.log();
  ASSERT_EQ(rec.joint_states.size(), steps) << plant.log();
  for (std::uint64_t k = 1; k <= kStrongGoes; ++k) {
    const auto& t = rec.truths[k];
    ASSERT_EQ(t.applied_owner, "strong") << "step " << k;
    ASSERT_EQ(max_abs_diff(t.applied_command, *strong_sent[k - 1]), 0.0) << "step " << k;
  }
  std::uint64_t takeover = steps;
  for (std::uint64_t k = kStrongGoes + 1; k < steps; ++k) {
    if (rec.truths[k].applied_owner == "weak") {
      takeover = k;
      break;
    }
  }
  std::printf("weaker controller applied from step %llu (stronger gone at %llu)\n",
              static_cast<unsigned long long>(takeover), static_cast<unsigned long long>(kStrongGoes));
  for (std::uint64_t k = kStrongGoes - 1; k < std::min<std::uint64_t>(steps, kStrongGoes + 6); ++k) {
    std::printf("  step %llu: owner '%s' answer %llu flags %u\n", static_cast<unsigned long long>(k),
                rec.joint_states[k].applied_owner.c_str(), static_cast<unsigned long long>(rec.joint_states[k].applied_answer),
                rec.joint_states[k].flags);
  }
  ASSERT_LE(takeover, kStrongGoes + 3) << plant.log();
  for (std::uint64_t k = takeover; k < steps; ++k) {
    const auto& js = rec.joint_states[k];
    ASSERT_EQ(js.applied_owner, "weak") << "step " << k;
    if (js.applied_answer + 1 == k) {
      ASSERT_EQ(max_abs_diff(js.applied_command, *weak_sent[k - 1]), 0.0);
    }
  }
  ASSERT_TRUE(side.wait_status([&](const wire::NodeStatus& s) { return s.state == wire::NodeState::done; }, 10s));
  EXPECT_LE(side.last_status->late_commands, 2U);
  EXPECT_EQ(side.last_status->matched_writers, 1U);
  for (const auto& t : rec.truths) EXPECT_EQ(t.flags & wire::kFlagSafeStop, 0U);
  EXPECT_NE(plant.log().find("applying commands of 'weak'"), std::string::npos);
}

}  // namespace
}  // namespace hil::plant::test
