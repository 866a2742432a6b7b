// The plant's choice of whose answer to apply (plant/src/command_arbiter.hpp), step by step,
// against the rules as written there: the strongest live controller owns; a late answer is held;
// from the second consecutive missing answer the strongest standby's answer to the same step
// stands in; the owner takes the plant back with its next answer; a silent owner loses the plant
// after the lease; strengths in the samples decide, ties by name.

#include "command_arbiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace hil::plant {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPeriod = 400'000;  // SPIDER4, 0.4 ms
constexpr std::int64_t kLease = 50 * kMs;

wire::TorqueCommand answer(const std::string& id, std::uint32_t strength, std::uint64_t k, double force = 0.0) {
  wire::TorqueCommand c;
  c.controller_id = id;
  c.law = "test";
  c.strength = strength;
  c.answers_sequence = k;
  c.forces.setConstant(6, force);
  return c;
}

class Arbiter : public ::testing::Test {
 protected:
  CommandArbiter arbiter{ArbiterConfig{kLease, 2}};
  std::int64_t now = 1'000 * kMs;

  // Owner and standby answer step k (unless told not to), then the plant decides at the tick.
  Decision step(std::uint64_t k, bool owner_answers, bool standby_answers = true) {
    if (owner_answers) arbiter.offer(answer("owner", 20, k, 1.0), now, now, k);
    if (standby_answers) arbiter.offer(answer("standby", 10, k, 2.0), now, now, k);
    now += kPeriod;
    return arbiter.decide(k, now);
  }
};

TEST_F(Arbiter, TheStrongestLiveControllerOwnsAndItsAnswerIsApplied) {
  for (std::uint64_t k = 0; k < 10; ++k) {
    const Decision d = step(k, true);
    ASSERT_EQ(d.pick, Pick::owner);
    EXPECT_EQ(d.command->controller_id, "owner");
    EXPECT_EQ(d.command->answers_sequence, k);
  }
  EXPECT_EQ(arbiter.owner(now), "owner");
  EXPECT_EQ(arbiter.failover_steps(), 0U);
}

TEST_F(Arbiter, OneLateAnswerIsHeldTheSecondIsTheStandbysAndTheOwnerTakesBack) {
  for (std::uint64_t k = 0; k < 5; ++k) ASSERT_EQ(step(k, true).pick, Pick::owner);
  EXPECT_EQ(step(5, false).pick, Pick::none) << "a single late answer is held, not handed over";
  const Decision d = step(6, false);
  ASSERT_EQ(d.pick, Pick::failover) << "the second missing answer in a row: the standby's stands in";
  EXPECT_EQ(d.command->controller_id, "standby");
  EXPECT_EQ(d.command->answers_sequence, 6U);
  EXPECT_EQ(step(7, false).pick, Pick::failover);
  EXPECT_EQ(arbiter.owner(now), "owner") << "still live: the owner is the owner";
  const Decision back = step(8, true);
  ASSERT_EQ(back.pick, Pick::owner);
  EXPECT_EQ(back.command->controller_id, "owner");
  EXPECT_EQ(arbiter.failover_steps(), 2U);
  EXPECT_EQ(step(9, false).pick, Pick::none) << "the count of missing answers starts again";
}

TEST_F(Arbiter, AnOwnerWhoseAnswersComeLateIsHeldNotReplaced) {
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  // From step 1 on the owner's answer to each step arrives a period late (answering k − 1 while
  // the plant decides k): alive, so the plant holds; the standby never stands in.
  for (std::uint64_t k = 1; k < 50; ++k) {
    arbiter.offer(answer("owner", 20, k - 1, 1.0), now, now, k);
    arbiter.offer(answer("standby", 10, k, 2.0), now, now, k);
    now += kPeriod;
    ASSERT_EQ(arbiter.decide(k, now).pick, Pick::none) << "step " << k;
  }
  EXPECT_EQ(arbiter.failover_steps(), 0U);
}

TEST_F(Arbiter, ASilentOwnerLosesThePlantAfterTheLease) {
  for (std::uint64_t k = 0; k < 5; ++k) ASSERT_EQ(step(k, true).pick, Pick::owner);
  std::uint64_t k = 5;
  int failovers = 0;
  // The owner stays silent: failover steps until its lease runs out, then the standby owns.
  while (arbiter.owner(now) == "owner") {
    const Decision d = step(k++, false);
    if (k > 6) {
      ASSERT_EQ(d.pick, arbiter.owner(now) == "owner" ? Pick::failover : Pick::owner) << "step " << k - 1;
      ++failovers;
    }
    ASSERT_LT(k, 1000U);
  }
  // 50 ms of 0.4 ms periods: the lease is counted from the owner's last sample.
  EXPECT_NEAR(static_cast<double>(k - 5), static_cast<double>(kLease / kPeriod), 2.0);
  const Decision d = step(k, false);
  EXPECT_EQ(d.pick, Pick::owner);
  EXPECT_EQ(d.command->controller_id, "standby");
  EXPECT_GT(failovers, 100);
  // The old owner comes back (SIGCONT): live again and stronger, it owns again.
  const Decision again = step(k + 1, true);
  EXPECT_EQ(again.pick, Pick::owner);
  EXPECT_EQ(again.command->controller_id, "owner");
}

TEST_F(Arbiter, NoStandbyAnswerMeansHeld) {
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  EXPECT_EQ(step(1, false, false).pick, Pick::none);
  EXPECT_EQ(step(2, false, false).pick, Pick::none);
  // A standby answer to another step never stands in for this one.
  arbiter.offer(answer("standby", 10, 2), now, now, 3);
  now += kPeriod;
  EXPECT_EQ(arbiter.decide(3, now).pick, Pick::none);
}

TEST_F(Arbiter, StrengthsInTheSamplesDecideAndARaiseHandsOverAtOnce) {
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  // The standby raised to 30 (a swap): its first raised answer makes it the owner.
  arbiter.offer(answer("owner", 20, 1), now, now, 1);
  arbiter.offer(answer("standby", 30, 1, 2.0), now, now, 1);
  now += kPeriod;
  const Decision d = arbiter.decide(1, now);
  ASSERT_EQ(d.pick, Pick::owner);
  EXPECT_EQ(d.command->controller_id, "standby");
  EXPECT_EQ(arbiter.owner(now), "standby");
}

TEST_F(Arbiter, ALockstepSwapStepWaitsForTheNewOwnersRaisedAnswer) {
  // At a scheduled swap the old owner withholds its answer; until the new owner's raised answer
  // arrives nobody's answer is due, and then it is the owner's.
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  EXPECT_FALSE(arbiter.owner_answered(1, now));
  arbiter.offer(answer("standby", 30, 1), now, now, 1);
  EXPECT_TRUE(arbiter.owner_answered(1, now));
  EXPECT_EQ(arbiter.owner(now), "standby");
}

TEST_F(Arbiter, EqualStrengthsGoToTheSmallerName) {
  arbiter.offer(answer("b", 10, 0), now, now, 0);
  arbiter.offer(answer("a", 10, 0), now, now, 0);
  EXPECT_EQ(arbiter.owner(now), "a");
}

TEST_F(Arbiter, IdleCommandsKeepAControllerLiveAndDecideTheFirstOwner) {
  wire::TorqueCommand idle = answer("strong", 30, wire::kAnswersNothing);
  arbiter.offer(answer("weak", 10, wire::kAnswersNothing), now, now, 0);
  EXPECT_EQ(arbiter.owner(now), "weak");
  arbiter.offer(idle, now, now, 0);
  EXPECT_EQ(arbiter.owner(now), "strong");
  now += kLease + 1;
  EXPECT_EQ(arbiter.owner(now), "");
  EXPECT_EQ(arbiter.live_controllers(now), 0U);
}

// Found with a hand-started controller whose joint-state reader did not match the plant's writer
// (its --step-timeout asked a shorter deadline than the run's offer): its idle commands at
// strength 1000 made it the owner, and every lockstep step then waited out the step timeout.
TEST_F(Arbiter, AStrongerControllerThatAnswersNoStepCannotTakeTheRunningPlant) {
  for (std::uint64_t k = 0; k < 5; ++k) ASSERT_EQ(step(k, true).pick, Pick::owner);
  // For failover_after_missing steps it is the owner and is waited for (held, then the old
  // owner's answer stands in); then it is deaf, and the controller that answers owns again.
  for (std::uint64_t k = 5; k < 20; ++k) {
    arbiter.offer(answer("deaf", 1000, wire::kAnswersNothing), now, now, k);
    const Decision d = step(k, true);
    if (k <= 7) {
      EXPECT_NE(d.pick, Pick::owner) << "step " << k;
      continue;
    }
    ASSERT_EQ(d.pick, Pick::owner) << "step " << k;
    EXPECT_EQ(d.command->controller_id, "owner");
  }
  EXPECT_EQ(arbiter.owner(now), "owner");
  // Once it answers the steps (it tracks), its strength counts.
  arbiter.offer(answer("deaf", 1000, 20, 3.0), now, now, 20);
  const Decision d = step(20, true);
  ASSERT_EQ(d.pick, Pick::owner);
  EXPECT_EQ(d.command->controller_id, "deaf");
}

TEST_F(Arbiter, TheLockstepTimeoutFailsOverAtOnce) {
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  arbiter.offer(answer("standby", 10, 1, 2.0), now, now, 1);
  const Decision d = arbiter.decide(1, now, /*allow_failover_now=*/true);
  ASSERT_EQ(d.pick, Pick::failover);
  EXPECT_EQ(d.command->controller_id, "standby");
}

TEST_F(Arbiter, FailoverCanBeTurnedOff) {
  CommandArbiter holding{ArbiterConfig{kLease, 0}};
  holding.offer(answer("owner", 20, 0), now, now, 0);
  for (std::uint64_t k = 1; k < 20; ++k) {
    holding.offer(answer("standby", 10, k), now, now, k);
    now += kPeriod;
    EXPECT_EQ(holding.decide(k, now).pick, Pick::none) << "step " << k;
  }
}

TEST_F(Arbiter, StaleAnswersOfTheOwnerAreReported) {
  ASSERT_EQ(step(0, true).pick, Pick::owner);
  // Step 1 goes unanswered; both answers to it arrive while the plant is at step 2.
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 1), now, now, 2), Intake::stale) << "the owner's answer to a past step";
  EXPECT_EQ(arbiter.offer(answer("standby", 10, 1), now, now, 2), Intake::accepted)
      << "a standby's lag is not the plant's concern";
}

// A stranger on the topic (an unsecured run) at a strength far above the owner's, sending what
// no controller may: none of it is taken, so it neither owns the plant nor holds a step.
TEST_F(Arbiter, MalformedAnswersAreRefusedAndNeverMakeTheirSenderTheOwner) {
  CommandArbiter sized{ArbiterConfig{kLease, 2, 6}};
  sized.offer(answer("owner", 20, 0, 1.0), now, now, 0, 7);
  wire::TorqueCommand nan = answer("stranger", 1000, 0, 2.0);
  nan.forces[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sized.offer(nan, now, now, 0, 9), Intake::malformed);
  wire::TorqueCommand inf = answer("stranger", 1000, 0, 2.0);
  inf.forces[0] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(sized.offer(inf, now, now, 0, 9), Intake::malformed);
  wire::TorqueCommand short_one = answer("stranger", 1000, 0, 2.0);
  short_one.forces.setConstant(5, 2.0);
  EXPECT_EQ(sized.offer(short_one, now, now, 0, 9), Intake::malformed);
  EXPECT_EQ(sized.offer(answer("", 1000, 0, 2.0), now, now, 0, 9), Intake::malformed);
  EXPECT_EQ(sized.owner(now), "owner");
  const Decision d = sized.decide(0, now);
  ASSERT_EQ(d.pick, Pick::owner);
  EXPECT_EQ(d.command->forces[0], 1.0);
}

// The run's own controller sending a bad answer: it is its answer to the step (the plant rejects
// it when applying it: held and flagged, PlantProcess.BadCommandsAreRejected...), not a reason
// to wait out the step, and its strength stays.
TEST_F(Arbiter, AKnownControllersBadAnswerIsItsAnswerAndLeavesItsStrength) {
  CommandArbiter sized{ArbiterConfig{kLease, 2, 6}};
  sized.offer(answer("owner", 20, 0, 1.0), now, now, 0, 7);
  sized.offer(answer("standby", 10, 0, 1.0), now, now, 0, 8);
  wire::TorqueCommand nan = answer("owner", 1, 1, 2.0);
  nan.forces[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sized.offer(nan, now, now, 1, 7), Intake::accepted);
  EXPECT_TRUE(sized.owner_answered(1, now));
  EXPECT_EQ(sized.owner(now), "owner") << "the bad answer's strength 1 was not taken";
  const Decision d = sized.decide(1, now);
  ASSERT_EQ(d.pick, Pick::owner);
  EXPECT_TRUE(std::isnan(d.command->forces[2]));
}

TEST_F(Arbiter, AnswersToStepsNotYetPublishedAreRefused) {
  arbiter.offer(answer("owner", 20, 0), now, now, 0, 7);
  // Were it taken, the stranger would own the plant and never answer the step it is at.
  EXPECT_EQ(arbiter.offer(answer("stranger", 1000, 5, 2.0), now, now, 0, 9), Intake::future);
  EXPECT_EQ(arbiter.owner(now), "owner");
  EXPECT_TRUE(arbiter.owner_answered(0, now));
}

TEST_F(Arbiter, ASecondAnswerToTheSameStepIsADuplicate) {
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 0, 1.0), now, now, 0, 7), Intake::accepted);
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 0, 5.0), now, now, 0, 7), Intake::duplicate);
  EXPECT_EQ(arbiter.decide(0, now).command->forces[0], 1.0) << "the first answer stands";
}

// What a sample says of its sender can be forged; the middleware's writer identity cannot.
TEST_F(Arbiter, AForgedControllerIdIsRefusedWhileItsWriterLivesAndFreeOnceItIsGone) {
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 0, 1.0), now, now, 0, 7), Intake::accepted);
  EXPECT_EQ(arbiter.offer(answer("owner", 1000, 0, 9.0), now, now, 0, 9), Intake::forged);
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 1, 9.0), now, now, 1, 9), Intake::forged)
      << "an answer the real one has not given yet";
  const Decision d = arbiter.decide(0, now);
  ASSERT_EQ(d.pick, Pick::owner);
  EXPECT_EQ(d.command->forces[0], 1.0);
  // The writer of "owner" silent for longer than a lease: a restarted controller of that name may speak.
  now += kLease + kMs;
  EXPECT_EQ(arbiter.offer(answer("owner", 20, 2, 3.0), now, now, 2, 9), Intake::accepted);
  EXPECT_EQ(arbiter.decide(2, now).command->forces[0], 3.0);
}

TEST_F(Arbiter, AStrangerCyclingNamesCannotPushOutTheLiveOwner) {
  arbiter.offer(answer("owner", 20, 0), now, now, 0);
  for (int i = 0; i < 100; ++i) {
    now += 1;
    std::string name = "x";
    name += std::to_string(i);
    arbiter.offer(answer(name, 5, 0), now - 10 * kMs, now, 0);
  }
  EXPECT_EQ(arbiter.owner(now), "owner");
}

}  // namespace
}  // namespace hil::plant
