// Continuous interception's setpoints (src/execute/online_streamer): a motion from home, re-aims
// switching in at their times without a jump in position or velocity (one built on another that
// has not switched in yet waits behind it), re-aims refused when stale, late or too many, the way home and the recovery
// only when certified, and every setpoint of a whole intercept passing the safety filter at the EGM rate; the next
// ball's motion from the way home (mid-way, and switching in after it ended), never from the slow recovery.
#include <gtest/gtest.h>

#include "execute/online_streamer.hpp"
#include "execute/safety_filter.hpp"

namespace {

using parry::JointVector;
using parry::execute::AimMotion;
using parry::execute::Certification;
using parry::execute::OnlineStreamer;
using parry::execute::ReaimResult;
using parry::execute::StreamError;
using parry::execute::StreamPhase;

class FixedCertifier final : public parry::execute::MotionCertifier {
public:
    explicit FixedCertifier(bool certify) : certify_(certify) {}
    Certification certify(const AimMotion&) const override {
        ++calls;
        return certify_ ? Certification::kCertified : Certification::kColliding;
    }
    bool pose_clear(const JointVector&) const override { return certify_; }
    mutable int calls = 0;

private:
    bool certify_;
};

parry::JointLimits sim_limits() {
    parry::JointLimits l;
    l.lower << -3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813;
    l.upper << 3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813;
    l.velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    l.acceleration << 30, 30, 30, 60, 60, 60;
    l.jerk << 600, 600, 600, 600, 600, 600;
    return l;
}

const JointVector kHome = (JointVector() << 0.0, -0.10, 0.35, 0.0, -0.25, 0.0).finished();
constexpr double kLookahead = 0.016;

AimMotion rest_motion(const JointVector& q, const JointVector& qd, const JointVector& qdd, const JointVector& target) {
    AimMotion m;
    EXPECT_EQ(parry::otg::plan(q, qd, qdd, target, JointVector::Zero(), sim_limits(), m.approach),
              parry::otg::OtgResult::kOk);
    return m;
}

// Plays `streamer` from `now` every 4 ms through `filter` until it reaches `phase` (or `until`),
// every setpoint passing the filter; returns the time reached.
double play_until(OnlineStreamer& streamer, parry::execute::SafetyFilter& filter, double now, StreamPhase phase,
                  double until) {
    for (; streamer.phase() != phase && now < until; now += 0.004) {
        parry::execute::Setpoint out;
        const bool ok = filter.filter(streamer.at(now), now, 0.004, out).ok();
        EXPECT_TRUE(ok) << now;
        if (!ok) break;
    }
    return now;
}

TEST(OnlineStreamer, ReaimSwitchesInWithoutAJumpAndEveryCyclePassesTheSafetyFilter) {
    const parry::JointLimits limits = sim_limits();
    OnlineStreamer streamer(kLookahead, kHome, limits);
    FixedCertifier yes(true);
    const JointVector first_target = kHome + (JointVector() << 0.4, 0.2, -0.3, 0.1, 0.2, 0.0).finished();
    const AimMotion first = rest_motion(kHome, JointVector::Zero(), JointVector::Zero(), first_target);
    const double t0 = 1.0;
    ASSERT_EQ(streamer.start(first, t0 + kLookahead + 0.01, 1), StreamError::kOk);
    parry::execute::SafetyFilter filter(limits);
    ASSERT_EQ(filter.reset(kHome), parry::execute::SafetyInit::kOk);
    // 4 ms EGM cycles; a re-aim decided at 1.1 s switches in 10 ms later on the command clock.
    const double switch_at = 1.1 + kLookahead + 0.01;
    bool reaimed = false;
    JointVector before_q = kHome, before_v = JointVector::Zero();
    for (int k = 0; k < 500; ++k) {
        const double now = t0 + 0.004 * k;
        if (!reaimed && now >= 1.1) {
            JointVector q, qd, qdd;
            first.sample(switch_at - (t0 + kLookahead + 0.01), q, qd, qdd);
            const JointVector second_target = kHome + (JointVector() << -0.3, 0.4, -0.5, -0.2, 0.3, 0.0).finished();
            const AimMotion second = rest_motion(q, qd, qdd, second_target);
            EXPECT_EQ(streamer.reaim(second, switch_at, 2, 7, now), ReaimResult::kStale);  // not from motion 1
            EXPECT_EQ(streamer.reaim(second, now, 2, 1, now), ReaimResult::kLate);
            ASSERT_EQ(streamer.reaim(second, switch_at, 2, 1, now), ReaimResult::kTaken);
            EXPECT_EQ(streamer.newest_serial(), 2u);
            // A third, built on the second before the second has switched in: it waits behind it.
            const double third_at = switch_at + 0.006;
            second.sample(third_at - switch_at, q, qd, qdd);
            const AimMotion third =
                rest_motion(q, qd, qdd, kHome + (JointVector() << -0.2, 0.5, -0.6, -0.1, 0.4, 0.0).finished());
            EXPECT_EQ(streamer.reaim(third, switch_at - 0.001, 3, 2, now), ReaimResult::kLate);  // before the second
            ASSERT_EQ(streamer.reaim(third, third_at, 3, 2, now), ReaimResult::kTaken);
            EXPECT_EQ(streamer.reaim(third, third_at + 0.01, 4, 3, now), ReaimResult::kQueueFull);
            EXPECT_EQ(streamer.newest_serial(), 3u);
            reaimed = true;
        }
        const parry::execute::Setpoint s = streamer.at(now);
        parry::execute::Setpoint out;
        const parry::execute::SafetyFault fault = filter.filter(s, now, 0.004, out);
        ASSERT_TRUE(fault.ok()) << "cycle " << k << ": " << parry::execute::safety_rule_name(fault.rule) << " joint "
                                << fault.joint;
        if (reaimed && k > 0) {
            // Continuity: no setpoint moves further than the velocity limit allows in one cycle.
            EXPECT_LE(((s.position - before_q).array().abs() - limits.velocity.array() * 0.004).maxCoeff(), 1e-9);
        }
        before_q = s.position;
        before_v = s.velocity;
        if (streamer.phase() == StreamPhase::kHolding) break;
    }
    ASSERT_EQ(streamer.phase(), StreamPhase::kHolding);
    EXPECT_LT((streamer.goal() - (kHome + (JointVector() << -0.2, 0.5, -0.6, -0.1, 0.4, 0.0).finished())).norm(), 1e-9);
    EXPECT_LT(before_v.norm(), 1e-12);
    // Home: only once certified.
    FixedCertifier no(false);
    EXPECT_EQ(streamer.start_return(3.0, no), StreamError::kNoPath);
    EXPECT_EQ(streamer.phase(), StreamPhase::kHolding);
    ASSERT_EQ(streamer.start_return(3.0, yes), StreamError::kOk);
    EXPECT_EQ(streamer.phase(), StreamPhase::kReturning);
    for (int k = 0; k < 1000 && streamer.phase() != StreamPhase::kAtHome; ++k) {
        const parry::execute::Setpoint s = streamer.at(3.0 + 0.004 * k);
        parry::execute::Setpoint out;
        ASSERT_TRUE(filter.filter(s, 3.0 + 0.004 * k, 0.004, out).ok()) << "return cycle " << k;
    }
    EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
    EXPECT_LT((streamer.at(10.0).position - kHome).norm(), 1e-12);
}

TEST(OnlineStreamer, StartsOnlyFromHomeAndRecoversSlowlyWhenCertified) {
    OnlineStreamer streamer(kLookahead, kHome, sim_limits());
    const JointVector away = kHome + JointVector::Constant(0.2);
    EXPECT_EQ(streamer.start(rest_motion(away, JointVector::Zero(), JointVector::Zero(), kHome), 1.0, 1),
              StreamError::kNotFromHome);
    EXPECT_EQ(streamer.reaim(AimMotion{}, 2.0, 2, 1, 1.0), ReaimResult::kNotExecuting);
    FixedCertifier no(false), yes(true);
    EXPECT_EQ(streamer.start_recovery(away, 1.0, no), StreamError::kNoPath);
    ASSERT_EQ(streamer.start_recovery(away, 1.0, yes), StreamError::kOk);
    EXPECT_EQ(streamer.phase(), StreamPhase::kRecovering);
    // At a quarter of the speed limits (kRecoverySpeed): never faster than that.
    const parry::JointLimits limits = sim_limits();
    double peak = 0.0;
    int k = 0;
    for (; k < 5000 && streamer.phase() != StreamPhase::kAtHome; ++k) {
        const parry::execute::Setpoint s = streamer.at(1.0 + 0.004 * k);
        peak = std::max(peak, (s.velocity.array().abs() / limits.velocity.array()).maxCoeff());
    }
    EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
    EXPECT_LE(peak, parry::execute::SetpointStreamer::kRecoverySpeed + 1e-9);
    EXPECT_GT(peak, 0.0);
}

TEST(OnlineStreamer, ATableFirstMotionGoesHomeBackAlongItself) {
    const parry::JointLimits limits = sim_limits();
    OnlineStreamer streamer(kLookahead, kHome, limits);
    // A clamped cubic from home to goal, at rest at both ends (three repeated points each).
    const JointVector goal = kHome + (JointVector() << 0.3, 0.2, -0.2, 0.1, 0.1, 0.0).finished();
    parry::table::ControlPoint points[7];
    for (int i = 0; i < 7; ++i) {
        const JointVector q = i < 3 ? kHome : i > 3 ? goal : JointVector(0.5 * (kHome + goal));
        for (int j = 0; j < 6; ++j) points[i].q[j] = q[j];
    }
    parry::table::TrajectoryRecord record{};
    record.control_point_count = 7;
    record.degree = 3;
    record.duration = 0.8;
    record.block_time = 0.6;
    AimMotion motion;
    ASSERT_TRUE(motion.set_table(record, points));
    EXPECT_EQ(motion.arrival(), 0.6);
    ASSERT_EQ(streamer.start(motion, 1.0 + kLookahead, 1), StreamError::kOk);
    parry::execute::SafetyFilter filter(limits);
    ASSERT_EQ(filter.reset(kHome), parry::execute::SafetyInit::kOk);
    double now = play_until(streamer, filter, 1.0, StreamPhase::kHolding, 3.0);
    EXPECT_LT((streamer.goal() - goal).cwiseAbs().maxCoeff(), 1e-12);
    FixedCertifier no(false);  // the table's path needs no certification of its own
    ASSERT_EQ(streamer.start_return(now, no), StreamError::kOk);
    EXPECT_EQ(no.calls, 0);
    now = play_until(streamer, filter, now, StreamPhase::kAtHome, 5.0);
    EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
    EXPECT_LT((streamer.at(now).position - kHome).cwiseAbs().maxCoeff(), 1e-12);
}

// The next ball, seen on the way home: its motion starts from the way home's state at the switch
// and takes over without a jump (every cycle through the safety filter); the way home carries a
// serial of its own; the streamer does not reach kAtHome while a re-aim waits, and does once the
// way home ends with none.
TEST(OnlineStreamer, TheNextBallsMotionStartsFromTheWayHome) {
    const parry::JointLimits limits = sim_limits();
    FixedCertifier yes(true);
    const JointVector aim = kHome + (JointVector() << 0.5, 0.3, -0.4, 0.2, 0.3, 0.0).finished();
    const JointVector next = kHome + (JointVector() << -0.4, 0.3, -0.2, -0.2, 0.1, 0.0).finished();
    for (const bool mid_way : {true, false}) {
        OnlineStreamer streamer(kLookahead, kHome, limits);
        ASSERT_EQ(
            streamer.start(rest_motion(kHome, JointVector::Zero(), JointVector::Zero(), aim), 1.0 + kLookahead, 1),
            StreamError::kOk);
        parry::execute::SafetyFilter filter(limits);
        ASSERT_EQ(filter.reset(kHome), parry::execute::SafetyInit::kOk);
        double now = play_until(streamer, filter, 1.0, StreamPhase::kHolding, 3.0);
        ASSERT_EQ(streamer.start_return(now, yes), StreamError::kOk);
        const std::uint32_t home_serial = streamer.newest_serial();
        EXPECT_NE(home_serial & OnlineStreamer::kHomeSerialBit, 0u);
        const AimMotion home_way = streamer.motion();
        const double home_start = streamer.motion_start();
        // Mid-way: a tenth of a second into the way home; else at its last cycle, switching in
        // 26 ms after it ended (at rest at home till then).
        const double decided = mid_way ? now + 0.1 : home_start + home_way.duration() - kLookahead - 0.004;
        const double switch_at = decided + kLookahead + (mid_way ? 0.01 : 0.03);
        bool taken = false;
        JointVector before_q = filter.previous().position;
        for (; now < 6.0; now += 0.004) {
            if (!taken && now >= decided) {
                EXPECT_EQ(streamer.phase(), StreamPhase::kReturning);
                JointVector q, qd, qdd;
                home_way.sample(switch_at - home_start, q, qd, qdd);
                if (mid_way) {
                    EXPECT_GT(qd.norm(), 0.1);
                }
                const AimMotion motion = rest_motion(q, qd, qdd, next);
                EXPECT_EQ(streamer.check_reaim(switch_at, 1, now), ReaimResult::kStale);  // the aim is over
                ASSERT_EQ(streamer.check_reaim(switch_at, home_serial, now), ReaimResult::kTaken);
                ASSERT_EQ(streamer.reaim(motion, switch_at, 2, home_serial, now), ReaimResult::kTaken);
                EXPECT_TRUE(streamer.reaim_pending());
                taken = true;
            }
            const parry::execute::Setpoint s = streamer.at(now);
            parry::execute::Setpoint out;
            ASSERT_TRUE(filter.filter(s, now, 0.004, out).ok()) << (mid_way ? "mid-way " : "ended ") << now;
            EXPECT_LE(((s.position - before_q).array().abs() - limits.velocity.array() * 0.004).maxCoeff(), 1e-9);
            before_q = s.position;
            if (taken) {
                EXPECT_NE(streamer.phase(), StreamPhase::kAtHome) << now;
            }
            if (taken && streamer.phase() == StreamPhase::kHolding) break;
        }
        ASSERT_EQ(streamer.phase(), StreamPhase::kHolding);
        EXPECT_FALSE(streamer.reaim_pending());
        EXPECT_EQ(streamer.newest_serial(), 2u);
        EXPECT_LT((streamer.goal() - next).cwiseAbs().maxCoeff(), 1e-9);
    }
    OnlineStreamer ended(kLookahead, kHome, limits);
    ASSERT_EQ(ended.start(rest_motion(kHome, JointVector::Zero(), JointVector::Zero(), aim), 1.0 + kLookahead, 1),
              StreamError::kOk);
    double t = 1.0;
    for (; ended.phase() != StreamPhase::kHolding && t < 3.0; t += 0.004) (void)ended.at(t);
    ASSERT_EQ(ended.start_return(t, yes), StreamError::kOk);
    for (; ended.phase() == StreamPhase::kReturning && t < 6.0; t += 0.004) (void)ended.at(t);
    EXPECT_EQ(ended.phase(), StreamPhase::kAtHome);
    EXPECT_EQ(ended.check_reaim(t + 0.1, ended.newest_serial(), t), ReaimResult::kNotExecuting);
    // The slow recovery after a fault is no motion to start a ball from.
    OnlineStreamer recovering(kLookahead, kHome, limits);
    ASSERT_EQ(recovering.start_recovery(aim, 1.0, yes), StreamError::kOk);
    EXPECT_EQ(recovering.check_reaim(2.0, recovering.newest_serial(), 1.0), ReaimResult::kNotExecuting);
}

}  // namespace
