// The supervisory state machine: every legal path, every watchdog/fault trip with its cause and
// log record, clear-fault only once the cause is gone, motion never permitted without
// motors + RAPID + MCI (seeded random inputs), eq. (1) failures skip the throw; several balls: the
// next ball's commit in every state against every other event (one table), HOLD waiting for a
// tracked ball.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "control/state_machine.hpp"

namespace {

using namespace parry::control;

CycleInputs nominal(double now) {
    CycleInputs in;
    in.now = now;
    in.robot = RobotStatus{true, true, true};
    in.egm_received = true;
    in.table_valid = true;
    in.can_enabled = true;
    in.at_home = true;
    in.last_frame_time = now;
    return in;
}

ThrowCommit good_commit() {
    ThrowCommit c;
    c.status = parry::AnswerStatus::kTrajectory;
    c.budget = TimeBudget{0.6, 0.05, 0.02, 0.4};
    return c;
}

std::vector<TransitionRecord> drain(StateMachine& m) {
    std::vector<TransitionRecord> out;
    TransitionRecord r;
    while (m.log().try_pop(r)) out.push_back(r);
    return out;
}

struct Driver {
    StateMachine m;
    double now = 0.0;
    explicit Driver(StateMachineConfig c = {}) : m(c) {}
    bool step(CycleInputs in) {
        in.now = now;
        now += 0.004;
        return m.step(in);
    }
    CycleInputs base() const { return nominal(now); }
    void to_tracking() {
        step(base());
        ASSERT_EQ(m.state(), State::kIdle);
        auto in = base();
        in.ball_tracked = true;
        step(in);
        ASSERT_EQ(m.state(), State::kTracking);
    }
    void to_executing() {
        to_tracking();
        const ThrowCommit c = good_commit();
        auto in = base();
        in.ball_tracked = true;
        in.commit = &c;
        step(in);
        ASSERT_EQ(m.state(), State::kExecuting);
    }
};

TEST(StateMachine, FullThrowCycleLogsEveryTransition) {
    Driver d;
    EXPECT_EQ(d.m.state(), State::kBoot);
    d.to_executing();
    EXPECT_TRUE(d.m.motion_permitted());
    auto in = d.base();
    in.trajectory_done = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kHold);
    for (int i = 0; i < 200 && d.m.state() == State::kHold; ++i) d.step(d.base());
    EXPECT_EQ(d.m.state(), State::kReturning);
    EXPECT_TRUE(d.m.motion_permitted());
    in = d.base();
    in.returned_home = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kIdle);
    EXPECT_TRUE(d.m.motion_permitted());  // IDLE holds home
    const auto log = drain(d.m);
    const Cause causes[] = {Cause::kBootComplete,   Cause::kBallTracked, Cause::kInterceptCommitted,
                            Cause::kTrajectoryDone, Cause::kHoldElapsed, Cause::kReturnedHome};
    const State to[] = {State::kIdle, State::kTracking,  State::kExecuting,
                        State::kHold, State::kReturning, State::kIdle};
    ASSERT_EQ(log.size(), 6u);
    for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(log[i].cause, causes[i]) << i;
        EXPECT_EQ(log[i].to, to[i]);
        if (i > 0) {
            EXPECT_EQ(log[i].from, to[i - 1]);
            EXPECT_GT(log[i].time, log[i - 1].time);
        }
    }
    EXPECT_NEAR(log[2].detail, 0.6 - 0.47, 1e-12);        // the eq. (1) slack
    EXPECT_NEAR(log[4].time - log[3].time, 0.5, 0.0041);  // hold_time
}

// Every state an intercept passes through, against every event of the normal flow (one at a time),
// with the expected state and cause; '=' for no transition.
TEST(StateMachine, NextBallAndTheNormalFlowInEveryState) {
    enum class Event {
        kNothing,
        kBallTracked,
        kCommit,
        kLateCommit,
        kNotFiniteCommit,
        kCommitRobotNotReady,
        kTrajectoryDone,
        kHoldTimeBallTracked,
        kHoldTime,
        kReturnedHome
    };
    const char* event_names[] = {"nothing",         "ball-tracked",           "commit",
                                 "late-commit",     "not-finite-commit",      "commit-robot-not-ready",
                                 "trajectory-done", "hold-time-ball-tracked", "hold-time",
                                 "returned-home"};
    const State states[] = {State::kIdle, State::kTracking, State::kExecuting, State::kHold, State::kReturning};
    struct Outcome {
        bool moves;
        State to;
        Cause cause;
    };
    const Outcome stay{false, State::kIdle, Cause::kBootComplete};
    auto go = [](State to, Cause cause) { return Outcome{true, to, cause}; };
    // Rows: states (IDLE, TRACKING, EXECUTING, HOLD, RETURNING); columns: events in Event order.
    // The commits of TRACKING are sent with ball_tracked (a commit's ball is tracked).
    const Outcome table[5][10] = {
        {stay, go(State::kTracking, Cause::kBallTracked), stay, stay, stay, stay, stay,
         go(State::kTracking, Cause::kBallTracked), stay, stay},
        {stay, stay, go(State::kExecuting, Cause::kInterceptCommitted), go(State::kIdle, Cause::kSkipBudget),
         go(State::kIdle, Cause::kSkipNoDeadline), go(State::kIdle, Cause::kSkipRobotNotReady),
         go(State::kIdle, Cause::kTrackLost), stay, go(State::kFault, Cause::kPerceptionStalled),
         go(State::kIdle, Cause::kTrackLost)},
        {stay, stay, go(State::kExecuting, Cause::kNextBall), stay, stay, go(State::kFault, Cause::kRobotNotReady),
         go(State::kHold, Cause::kTrajectoryDone), stay, stay, stay},
        {stay, stay, go(State::kExecuting, Cause::kNextBall), stay, stay, go(State::kFault, Cause::kRobotNotReady),
         stay, stay, go(State::kReturning, Cause::kHoldElapsed), stay},
        {stay, stay, go(State::kExecuting, Cause::kNextBall), stay, stay, go(State::kFault, Cause::kRobotNotReady),
         stay, stay, stay, go(State::kIdle, Cause::kReturnedHome)},
    };
    const ThrowCommit good = good_commit();
    ThrowCommit late = good_commit();
    late.budget.T_t = 0.46;
    ThrowCommit not_finite = good_commit();
    not_finite.budget.T_e = std::nan("");
    for (int si = 0; si < 5; ++si) {
        for (int ei = 0; ei < 10; ++ei) {
            const Event event = static_cast<Event>(ei);
            Driver d;
            if (states[si] == State::kIdle) {
                d.step(d.base());
            } else if (states[si] == State::kTracking) {
                d.to_tracking();
            } else {
                d.to_executing();
            }
            if (states[si] == State::kHold || states[si] == State::kReturning) {
                auto in = d.base();
                in.trajectory_done = true;
                d.step(in);
            }
            if (states[si] == State::kReturning) {
                d.now += 1.0;
                d.step(d.base());
            }
            ASSERT_EQ(d.m.state(), states[si]);
            const std::uint64_t before = d.m.transition_count();
            auto in = d.base();
            in.ball_tracked = states[si] == State::kTracking;  // a ball tracked is TRACKING's normal
            switch (event) {
                case Event::kNothing: break;
                case Event::kBallTracked: in.ball_tracked = true; break;
                case Event::kCommit: in.commit = &good; break;
                case Event::kLateCommit: in.commit = &late; break;
                case Event::kNotFiniteCommit: in.commit = &not_finite; break;
                case Event::kCommitRobotNotReady:
                    in.commit = &good;
                    in.robot.motors_on = false;
                    break;
                case Event::kTrajectoryDone:
                    in.trajectory_done = true;
                    in.ball_tracked = false;
                    break;
                case Event::kHoldTimeBallTracked:
                case Event::kHoldTime:
                    d.now += 1.0;  // past hold_time (and the perception timeout)
                    in = d.base();
                    in.ball_tracked = event == Event::kHoldTimeBallTracked || states[si] == State::kTracking;
                    in.hold_for_ball = event == Event::kHoldTimeBallTracked;
                    in.last_frame_time = event == Event::kHoldTimeBallTracked ? in.now : in.now - 1.0;
                    break;
                case Event::kReturnedHome:
                    in.returned_home = true;
                    in.ball_tracked = false;
                    break;
            }
            const bool moved = d.step(in);
            const Outcome& want = table[si][ei];
            const std::string where = std::string(state_name(states[si])) + " x " + event_names[ei];
            EXPECT_EQ(moved, want.moves) << where;
            EXPECT_EQ(d.m.transition_count(), before + (want.moves ? 1 : 0)) << where;
            if (want.moves) {
                EXPECT_EQ(d.m.state(), want.to) << where;
                EXPECT_EQ(d.m.last_transition().from, states[si]) << where;
                EXPECT_EQ(d.m.last_transition().cause, want.cause)
                    << where << ": " << cause_name(d.m.last_transition().cause);
                if (want.cause == Cause::kNextBall) {
                    EXPECT_NEAR(d.m.last_transition().detail, 0.6 - 0.47, 1e-12) << where;
                }
            } else {
                EXPECT_EQ(d.m.state(), states[si]) << where;
            }
        }
    }
}

// HOLD holds the arm while a ball is tracked whose aim may still come, and returns once none is.
TEST(StateMachine, HoldReturnsHomeOnlyWhenNoBallIsTracked) {
    Driver d;
    d.to_executing();
    auto in = d.base();
    in.trajectory_done = true;
    d.step(in);
    ASSERT_EQ(d.m.state(), State::kHold);
    for (int i = 0; i < 500; ++i) {
        in = d.base();
        in.ball_tracked = in.hold_for_ball = true;
        d.step(in);
    }
    EXPECT_EQ(d.m.state(), State::kHold);  // 2 s, four times the hold
    d.step(d.base());
    EXPECT_EQ(d.m.state(), State::kReturning);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kHoldElapsed);
}

TEST(StateMachine, TrackLostAndBootWaitsForHome) {
    Driver d;
    auto in = d.base();
    in.at_home = false;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kBoot);
    d.to_tracking();
    in = d.base();
    in.ball_tracked = false;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kIdle);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kTrackLost);
}

TEST(StateMachine, TimeBudgetFailuresSkipTheThrow) {
    struct Case {
        ThrowCommit commit;
        Cause cause;
    };
    ThrowCommit late = good_commit();
    late.budget.T_t = 0.46;
    ThrowCommit nan_deadline = good_commit();
    nan_deadline.budget.T_t = std::nan("");
    ThrowCommit no_tunnel;
    no_tunnel.status = parry::AnswerStatus::kNoTunnel;
    ThrowCommit unreachable;
    unreachable.status = parry::AnswerStatus::kUnreachable;
    const Case cases[] = {{late, Cause::kSkipBudget},
                          {nan_deadline, Cause::kSkipNoDeadline},
                          {no_tunnel, Cause::kSkipNoTunnel},
                          {unreachable, Cause::kSkipUnreachable}};
    for (const Case& c : cases) {
        Driver d;
        d.to_tracking();
        auto in = d.base();
        in.ball_tracked = true;
        in.commit = &c.commit;
        d.step(in);
        EXPECT_EQ(d.m.state(), State::kIdle);
        EXPECT_EQ(d.m.last_transition().cause, c.cause) << cause_name(c.cause);
        EXPECT_TRUE(is_skip_cause(c.cause));
        EXPECT_TRUE(d.m.motion_permitted());  // back in IDLE: holding home
        if (c.cause == Cause::kSkipBudget) {
            EXPECT_NEAR(d.m.last_transition().detail, 0.46 - 0.47, 1e-12);
        }
    }
    // Exactly on the bound passes (T_t >= sum).
    EXPECT_EQ(check_time_budget(TimeBudget{0.5, 0.25, 0.125, 0.125}), BudgetCheck::kOk);
    EXPECT_EQ(check_time_budget(TimeBudget{0.5, 0.25, 0.125, 0.1250001}), BudgetCheck::kTooLate);
    // Robot not ready at commit time: skipped, never executed.
    Driver d;
    d.to_tracking();
    const ThrowCommit c = good_commit();
    auto in = d.base();
    in.ball_tracked = true;
    in.commit = &c;
    in.robot.mci_running = false;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kIdle);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kSkipRobotNotReady);
}

TEST(StateMachine, AnswerBudgetUsesBlockTimeAndLag) {
    parry::table::TrajectoryRecord record{};
    record.block_time = 0.3;
    parry::TableAnswer answer;
    answer.status = parry::AnswerStatus::kTrajectory;
    answer.trajectory = &record;
    answer.ball_at_shield_time = 1.0;
    const TimeBudget b = answer_budget(answer, 0.4, 0.03, 0.01, 0.02);
    EXPECT_DOUBLE_EQ(b.T_t, 0.6);
    EXPECT_DOUBLE_EQ(b.T_e, 0.32);
    EXPECT_NEAR(b.slack(), 0.6 - 0.36, 1e-12);
    answer.ball_at_shield_time = std::nan("");
    EXPECT_EQ(check_time_budget(answer_budget(answer, 0.4, 0.03, 0.01, 0.02)), BudgetCheck::kNotFinite);
}

enum class Trip { kEstop, kCan, kTable, kRobot, kEgm, kOverrun, kSafety, kPerception };

// Applies the fault condition to the inputs (or, with `on` false, leaves them nominal).
void apply(Trip t, CycleInputs& in) {
    switch (t) {
        case Trip::kEstop: in.estop = true; break;
        case Trip::kCan: in.can_enabled = false; break;
        case Trip::kTable: in.table_valid = false; break;
        case Trip::kRobot: in.robot.motors_on = false; break;
        case Trip::kEgm: in.egm_received = false; break;
        case Trip::kOverrun: in.cycle_overrun = true; break;
        case Trip::kSafety: in.safety_fault = true; break;
        case Trip::kPerception: in.last_frame_time = in.now - 1.0; break;
    }
}

TEST(StateMachine, EveryWatchdogTripsToFaultWithItsCauseAndClearsOnlyWhenGone) {
    struct Case {
        Trip trip;
        Cause cause;
        State from;
    };
    const Case cases[] = {
        {Trip::kEstop, Cause::kEstop, State::kIdle},
        {Trip::kEstop, Cause::kEstop, State::kExecuting},
        {Trip::kCan, Cause::kCanEnableLost, State::kTracking},
        {Trip::kCan, Cause::kCanEnableLost, State::kIdle},
        {Trip::kCan, Cause::kCanEnableLost, State::kExecuting},
        {Trip::kTable, Cause::kTableInvalid, State::kIdle},
        {Trip::kTable, Cause::kTableInvalid, State::kBoot},
        {Trip::kRobot, Cause::kRobotNotReady, State::kExecuting},
        {Trip::kRobot, Cause::kRobotNotReady, State::kHold},
        {Trip::kEgm, Cause::kEgmWatchdog, State::kExecuting},
        {Trip::kEgm, Cause::kEgmWatchdog, State::kIdle},
        {Trip::kOverrun, Cause::kCycleOverrun, State::kTracking},
        {Trip::kSafety, Cause::kSafetyFilter, State::kExecuting},
        {Trip::kPerception, Cause::kPerceptionStalled, State::kTracking},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(cause_name(c.cause));
        Driver d;
        if (c.from == State::kIdle) d.step(d.base());
        if (c.from == State::kTracking) d.to_tracking();
        if (c.from == State::kExecuting || c.from == State::kHold) d.to_executing();
        if (c.from == State::kHold) {
            auto in = d.base();
            in.trajectory_done = true;
            d.step(in);
        }
        ASSERT_EQ(d.m.state(), c.from);
        (void)drain(d.m);
        // EGM silence takes egm_silent_cycles cycles; the others trip at once.
        int cycles = 0;
        while (d.m.state() != State::kFault && cycles < 10) {
            auto in = d.base();
            in.ball_tracked = c.from == State::kTracking;
            apply(c.trip, in);
            d.step(in);
            ++cycles;
        }
        ASSERT_EQ(d.m.state(), State::kFault);
        EXPECT_EQ(cycles, c.trip == Trip::kEgm ? 3 : 1);
        EXPECT_EQ(d.m.fault_cause(), c.cause);
        EXPECT_FALSE(d.m.motion_permitted());
        const auto log = drain(d.m);
        ASSERT_EQ(log.size(), 1u);
        EXPECT_EQ(log[0].from, c.from);
        EXPECT_EQ(log[0].to, State::kFault);
        EXPECT_EQ(log[0].cause, c.cause);
        // Latched: nominal inputs without a clear request stay in FAULT.
        for (int i = 0; i < 5; ++i) d.step(d.base());
        EXPECT_EQ(d.m.state(), State::kFault);
        // Clear while the cause persists: refused.
        auto in = d.base();
        apply(c.trip, in);
        in.clear_fault = true;
        if (c.trip != Trip::kEgm) {  // for EGM, "cause present" is silence: checked below
            d.step(in);
            EXPECT_EQ(d.m.state(), State::kFault);
            EXPECT_EQ(d.m.clear_blocker(), c.cause);
        }
        // Cause gone: the clear request goes to BOOT, and BOOT to IDLE at home.
        in = d.base();
        in.clear_fault = true;
        d.step(in);
        EXPECT_EQ(d.m.state(), State::kBoot);
        EXPECT_EQ(d.m.last_transition().cause, Cause::kFaultCleared);
        d.step(d.base());
        EXPECT_EQ(d.m.state(), State::kIdle);
    }
}

TEST(StateMachine, EgmWatchdogClearNeedsEgmBack) {
    Driver d;
    d.to_executing();
    for (int i = 0; i < 3; ++i) {
        auto in = d.base();
        in.egm_received = false;
        d.step(in);
    }
    ASSERT_EQ(d.m.state(), State::kFault);
    for (int i = 0; i < 10; ++i) {
        auto in = d.base();
        in.egm_received = false;
        in.clear_fault = true;
        d.step(in);
    }
    EXPECT_EQ(d.m.state(), State::kFault);
    EXPECT_EQ(d.m.clear_blocker(), Cause::kEgmWatchdog);
    auto in = d.base();
    in.clear_fault = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kBoot);
}

TEST(StateMachine, BootAwayFromHomeRecoversAlongThePathWhenTheStreamerCan) {
    Driver d;
    auto in = d.base();
    in.at_home = false;
    for (int i = 0; i < 5; ++i) d.step(in);  // no way back: stays in BOOT, no motion
    EXPECT_EQ(d.m.state(), State::kBoot);
    EXPECT_FALSE(d.m.motion_permitted());
    in.recovery_started = true;
    in.robot.motors_on = false;  // not with the motors off
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kBoot);
    in.robot.motors_on = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kReturning);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kRecoverHome);
    EXPECT_TRUE(d.m.motion_permitted());
    in.recovery_started = false;
    in.returned_home = true;
    in.at_home = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kIdle);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kReturnedHome);
}

TEST(StateMachine, BootWaitsForTheCanEnableWithoutFaulting) {
    Driver d;
    auto in = d.base();
    in.can_enabled = false;
    for (int i = 0; i < 10; ++i) d.step(in);
    EXPECT_EQ(d.m.state(), State::kBoot);
    EXPECT_EQ(d.m.transition_count(), 0u);
    in.can_enabled = true;
    d.step(in);
    EXPECT_EQ(d.m.state(), State::kIdle);
    EXPECT_EQ(d.m.last_transition().cause, Cause::kBootComplete);
}

TEST(StateMachine, MotionNeverPermittedWithoutMotorsRapidAndMci) {
    std::mt19937 rng(99);
    const ThrowCommit good = good_commit();
    for (int run = 0; run < 200; ++run) {
        StateMachine m;
        double now = 0.0;
        for (int cycle = 0; cycle < 2000; ++cycle) {
            CycleInputs in = nominal(now);
            now += 0.004;
            auto rare = [&](int n) { return rng() % n == 0; };
            in.robot.motors_on = !rare(40);
            in.robot.rapid_running = !rare(40);
            in.robot.mci_running = !rare(40);
            in.egm_received = !rare(8);
            in.cycle_overrun = rare(500);
            in.table_valid = !rare(800);
            in.can_enabled = !rare(800);
            in.estop = rare(1000);
            in.at_home = !rare(3);
            in.ball_tracked = !rare(4);
            in.commit = rare(5) ? &good : nullptr;
            in.trajectory_done = rare(10);
            in.returned_home = rare(10);
            in.safety_fault = rare(700);
            in.clear_fault = rare(20);
            if (rare(200)) in.last_frame_time = now - 1.0;
            m.step(in);
            if (m.motion_permitted()) {
                ASSERT_TRUE(in.robot.motors_on && in.robot.rapid_running && in.robot.mci_running);
                ASSERT_TRUE(m.state() != State::kBoot && m.state() != State::kFault);
            }
            if (m.state() == State::kExecuting && m.last_transition().to == State::kExecuting &&
                m.last_transition().time == in.now) {
                ASSERT_EQ(check_time_budget(good.budget), BudgetCheck::kOk);
            }
            if (rng() % 2) (void)drain(m);  // logger drains sometimes; a full ring drops, never blocks
        }
    }
}

TEST(StateMachine, FullLogDropsAndCounts) {
    StateMachine m;
    double now = 0.0;
    for (int i = 0; i < 200; ++i) {
        CycleInputs in = nominal(now);
        now += 0.004;
        in.ball_tracked = i % 2 == 0;  // IDLE <-> TRACKING every cycle
        m.step(in);
    }
    EXPECT_EQ(m.transition_count(), 199u);  // boot, then one per cycle from cycle 2
    EXPECT_EQ(m.dropped_records(), 199u - kTransitionLogCapacity);
    EXPECT_EQ(drain(m).size(), kTransitionLogCapacity);
    EXPECT_STREQ(state_name(State::kReturning), "RETURNING");
    EXPECT_STREQ(cause_name(Cause::kPerceptionStalled), "perception-stalled");
}

}  // namespace
