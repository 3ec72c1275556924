// The setpoint streamer against the shared B-spline evaluation and dense-sampling oracles:
// timing from the start (no lookahead: the first setpoint is the trajectory's start), clamping to the end, holding, the
// reversed return staying rest-to-rest and inside the forward trajectory's velocity/acceleration/jerk bounds, and the
// copy at start.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "execute/setpoint_streamer.hpp"

namespace {

using parry::BsplineView;
using parry::JointVector;
using parry::kJointCount;
using parry::execute::SetpointStreamer;
using parry::execute::StreamError;
using parry::execute::StreamPhase;

struct Spline {
    double points[parry::kMaxSplineControlPoints][kJointCount];
    BsplineView view;
};

// A random rest-to-rest spline from `home`: degree 5, first and last 4 points equal, so velocity,
// acceleration and jerk vanish at both ends.
Spline rest_to_rest(std::mt19937& rng, const JointVector& home, int count, double duration) {
    std::uniform_real_distribution<double> value(-1.0, 1.0);
    Spline s{};
    JointVector goal;
    for (int j = 0; j < kJointCount; ++j) goal[j] = home[j] + value(rng);
    for (int i = 0; i < count; ++i)
        for (int j = 0; j < kJointCount; ++j) {
            if (i < 4)
                s.points[i][j] = home[j];
            else if (i >= count - 4)
                s.points[i][j] = goal[j];
            else
                s.points[i][j] = home[j] + value(rng);
        }
    s.view = BsplineView{5, count, s.points, duration};
    return s;
}

JointVector home_pose() {
    JointVector h;
    h << 0.1, -0.2, 0.3, 0.0, 0.5, -0.1;
    return h;
}

TEST(SetpointStreamer, FollowsTrajectoryFromItsStartWithFeedForward) {
    std::mt19937 rng(3);
    const JointVector home = home_pose();
    for (int trial = 0; trial < 20; ++trial) {
        const double duration = 0.4 + 0.05 * trial;
        Spline s = rest_to_rest(rng, home, 9 + trial % 5, duration);
        SetpointStreamer streamer(home);
        const double t0 = 100.0 + trial;
        ASSERT_EQ(streamer.start(s.view, t0), StreamError::kOk);
        for (int k = 0; k <= 400; ++k) {
            const double now = t0 + k * 0.004;
            const auto sp = streamer.at(now);
            const double tau = now - t0;
            if (tau < duration) {
                EXPECT_EQ(streamer.phase(), StreamPhase::kExecuting);
                EXPECT_LT((sp.position - parry::evaluate(s.view, tau)).cwiseAbs().maxCoeff(), 1e-12);
                EXPECT_LT((sp.velocity - parry::evaluate(s.view, tau, 1)).cwiseAbs().maxCoeff(), 1e-12);
                // Feed-forward is the derivative of the streamed positions (central difference).
                const double h = 1e-5;
                if (tau > h && tau + h < duration) {
                    const JointVector fd =
                        (parry::evaluate(s.view, tau + h) - parry::evaluate(s.view, tau - h)) / (2 * h);
                    EXPECT_LT((sp.velocity - fd).cwiseAbs().maxCoeff(), 1e-5);
                }
            } else {
                EXPECT_EQ(streamer.phase(), StreamPhase::kHolding);
                EXPECT_EQ(sp.position, streamer.goal());
                EXPECT_EQ(sp.velocity, JointVector::Zero());
            }
        }
    }
}

TEST(SetpointStreamer, BeforeStartTimeHoldsHomeAndTheCopySurvivesTheSource) {
    std::mt19937 rng(5);
    const JointVector home = home_pose();
    Spline s = rest_to_rest(rng, home, 10, 0.8);
    SetpointStreamer streamer(home);
    EXPECT_EQ(streamer.at(0.0).position, home);
    ASSERT_EQ(streamer.start(s.view, 10.0), StreamError::kOk);
    const JointVector expected = parry::evaluate(s.view, 0.3);
    // The table slot is remapped: overwrite the source points.
    for (auto& row : s.points)
        for (double& v : row) v = std::nan("");
    EXPECT_LT((streamer.at(9.0).position - home).cwiseAbs().maxCoeff(), 1e-12);  // clamped to t = 0
    EXPECT_LT((streamer.at(10.3).position - expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_TRUE(streamer.at(10.3).position.allFinite());
}

TEST(SetpointStreamer, RejectsBadStarts) {
    std::mt19937 rng(9);
    const JointVector home = home_pose();
    Spline s = rest_to_rest(rng, home, 10, 0.8);
    SetpointStreamer streamer(home);
    BsplineView bad = s.view;
    bad.duration = 0.0;
    EXPECT_EQ(streamer.start(bad, 0.0), StreamError::kInvalidTrajectory);
    EXPECT_EQ(streamer.start(s.view, std::nan("")), StreamError::kNotFinite);
    Spline elsewhere = rest_to_rest(rng, home + JointVector::Constant(0.01), 10, 0.8);
    EXPECT_EQ(streamer.start(elsewhere.view, 0.0), StreamError::kNotFromHome);
    EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
    EXPECT_EQ(streamer.start_return(0.0), StreamError::kNotHolding);
    ASSERT_EQ(streamer.start(s.view, 0.0), StreamError::kOk);
    EXPECT_EQ(streamer.start(s.view, 0.0), StreamError::kBusy);
    EXPECT_EQ(streamer.start_return(0.1), StreamError::kNotHolding);  // still executing
    EXPECT_STREQ(parry::execute::stream_error_name(StreamError::kNotFromHome), "not-from-home");
    EXPECT_STREQ(parry::execute::stream_phase_name(StreamPhase::kReturning), "returning");
}

TEST(SetpointStreamer, StartsFromATableRecord) {
    std::mt19937 rng(13);
    const JointVector home = home_pose();
    Spline s = rest_to_rest(rng, home, 12, 0.7);
    parry::table::ControlPoint cps[12];
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < kJointCount; ++j) cps[i].q[j] = s.points[i][j];
    parry::table::TrajectoryRecord record{};
    record.control_point_count = 12;
    record.degree = 5;
    record.duration = 0.7;
    SetpointStreamer streamer(home);
    ASSERT_EQ(streamer.start(record, cps, 1.0), StreamError::kOk);
    for (int k = 0; k < 100; ++k) {
        const double t = k * 0.007;
        EXPECT_LT((streamer.at(1.0 + t).position - parry::evaluate(s.view, t)).cwiseAbs().maxCoeff(), 1e-12);
    }
}

// Dense sampling of the reversed return: positions, velocities, accelerations and jerks by
// finite differences of the streamed positions; all within the forward trajectory's maxima
// (which serve as the limits it was planned for), and at rest at both ends.
TEST(SetpointStreamer, ReturnIsReversedPathRestToRestWithinTheSameLimits) {
    std::mt19937 rng(21);
    const JointVector home = home_pose();
    for (int trial = 0; trial < 12; ++trial) {
        const double duration = 0.5 + 0.1 * trial;
        Spline s = rest_to_rest(rng, home, 8 + trial, duration);
        // Forward maxima by dense sampling of the analytic derivatives.
        JointVector vmax = JointVector::Zero(), amax = JointVector::Zero(), jmax = JointVector::Zero();
        const int n = 4000;
        for (int k = 0; k <= n; ++k) {
            const double t = duration * k / n;
            vmax = vmax.cwiseMax(parry::evaluate(s.view, t, 1).cwiseAbs());
            amax = amax.cwiseMax(parry::evaluate(s.view, t, 2).cwiseAbs());
            jmax = jmax.cwiseMax(parry::evaluate(s.view, t, 3).cwiseAbs());
        }
        SetpointStreamer streamer(home);
        ASSERT_EQ(streamer.start(s.view, 0.0), StreamError::kOk);
        (void)streamer.at(duration + 1.0);
        ASSERT_EQ(streamer.phase(), StreamPhase::kHolding);
        const double r0 = 64.0;
        ASSERT_EQ(streamer.start_return(r0), StreamError::kOk);
        // Sample q_r(t) = streamed position at r0 + t, t in [0, T] (binary fractions: exact times).
        const double h = 1.0 / 8192;
        const int samples = static_cast<int>(duration / h);
        std::vector<JointVector> q(samples + 1), v(samples + 1);
        for (int k = 0; k <= samples; ++k) {
            const auto sp = streamer.at(r0 + k * h);
            q[k] = sp.position;
            v[k] = sp.velocity;
            // Exactly the forward path reversed.
            EXPECT_LT((sp.position - parry::evaluate(s.view, duration - k * h)).cwiseAbs().maxCoeff(), 1e-12);
        }
        EXPECT_LT((q[0] - streamer.goal()).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT(v[0].cwiseAbs().maxCoeff(), 1e-9);
        const double fd_tol = 1e-6;
        for (int k = 1; k + 2 <= samples; ++k) {
            const JointVector vel = (q[k + 1] - q[k - 1]) / (2 * h);
            const JointVector acc = (q[k + 1] - 2 * q[k] + q[k - 1]) / (h * h);
            const JointVector jerk = (q[k + 2] - 3 * q[k + 1] + 3 * q[k] - q[k - 1]) / (h * h * h);
            for (int j = 0; j < kJointCount; ++j) {
                ASSERT_LE(std::abs(vel[j]), vmax[j] * (1 + 1e-3) + fd_tol);
                ASSERT_LE(std::abs(acc[j]), amax[j] * (1 + 1e-2) + 1e-3);
                ASSERT_LE(std::abs(jerk[j]), jmax[j] * (1 + 5e-2) + 0.5);
                // The feed-forward is the derivative of the reversed positions.
                ASSERT_NEAR(v[k][j], vel[j], 1e-4 * (1 + vmax[j]));
            }
        }
        // Rest at the end too: the analytic derivatives of the reversed curve vanish at home.
        for (int order = 1; order <= 3; ++order) {
            EXPECT_LT(parry::evaluate(s.view, 0.0, order).cwiseAbs().maxCoeff(), 1e-9);
            EXPECT_LT(parry::evaluate(s.view, duration, order).cwiseAbs().maxCoeff(), 1e-9);
        }
        const auto last = streamer.at(r0 + duration + 1e-3);
        EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
        EXPECT_EQ(last.position, home);
        EXPECT_EQ(last.velocity, JointVector::Zero());
        // Ready for the next throw.
        EXPECT_EQ(streamer.start(s.view, 60.0), StreamError::kOk);
    }
}

// Distance (max-norm) from q to the nearest of 4000 samples of the path.
double distance_to_path(const BsplineView& view, const JointVector& q) {
    double best = 1e9;
    for (int i = 0; i <= 4000; ++i) {
        best = std::min(best, (parry::evaluate(view, view.duration * i / 4000.0, 0) - q).cwiseAbs().maxCoeff());
    }
    return best;
}

// While recovering, the feed-forward is the derivative of the positions (a central difference
// of two copies of the streamer).
void expect_recovery_velocity_is_derivative(const SetpointStreamer& streamer, double now, const JointVector& velocity,
                                            double tolerance) {
    const double h = 1e-6;
    SetpointStreamer ahead = streamer, behind = streamer;
    const JointVector d = (ahead.at(now + h).position - behind.at(now - h).position) / (2 * h);
    if (ahead.phase() == StreamPhase::kRecovering && behind.phase() == StreamPhase::kRecovering) {
        EXPECT_LT((d - velocity).cwiseAbs().maxCoeff(), tolerance);
    }
}

TEST(SetpointStreamer, RecoveryGoesHomeSlowlyAlongThePathFromWhereTheArmStopped) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const JointVector home = home_pose();
    for (int trial = 0; trial < 12; ++trial) {
        Spline s = rest_to_rest(rng, home, 10, 0.6);
        SetpointStreamer streamer(home);
        ASSERT_EQ(streamer.start(s.view, 0.0), StreamError::kOk);
        // The planned peak speed per joint (dense oracle).
        JointVector peak = JointVector::Zero();
        for (int i = 0; i <= 2000; ++i) peak = peak.cwiseMax(parry::evaluate(s.view, 0.6 * i / 2000.0, 1).cwiseAbs());
        // Stopped by a fault somewhere along the way, slightly off the path.
        const double stopped_at = 0.05 + 0.04 * trial;
        for (double t = 0.0; t < stopped_at; t += 0.004) (void)streamer.at(t);
        JointVector measured = parry::evaluate(s.view, stopped_at, 0);
        for (int j = 0; j < kJointCount; ++j) measured[j] += 0.01 * unit(rng);
        const double t0 = 50.0;
        ASSERT_EQ(streamer.start_recovery(measured, t0), StreamError::kOk);
        EXPECT_EQ(streamer.phase(), StreamPhase::kRecovering);
        // The control thread's cycles from the recovery's start.
        JointVector previous = measured;
        bool first = true;
        int cycles = 0;
        for (double now = t0; streamer.phase() == StreamPhase::kRecovering && cycles < 5000; now += 0.004, ++cycles) {
            const parry::execute::Setpoint p = streamer.at(now);
            if (first) {
                EXPECT_LT((p.position - measured).cwiseAbs().maxCoeff(), 1e-9) << "starts where the arm stands";
                first = false;
            }
            // Never farther from the known path than the arm was, and slow.
            EXPECT_LE(distance_to_path(s.view, p.position), 0.01 + 1e-6);
            const JointVector step = (p.position - previous).cwiseAbs();
            for (int j = 0; j < kJointCount; ++j) {
                EXPECT_LE(step[j], 0.004 * (SetpointStreamer::kRecoverySpeed * peak[j] + 0.05) + 1e-9) << "joint " << j;
            }
            expect_recovery_velocity_is_derivative(streamer, now, p.velocity, 1e-4);
            previous = p.position;
        }
        EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
        EXPECT_LT((previous - home).cwiseAbs().maxCoeff(), 1e-6);
    }
}

TEST(SetpointStreamer, RecoveryBringsAnArmJustShortOfHomeThereWithoutAPath) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const JointVector home = home_pose();
    for (const bool after_a_return : {false, true}) {
        SetpointStreamer streamer(home);
        if (after_a_return) {  // a whole intercept and its return: home by the command
            Spline s = rest_to_rest(rng, home, 10, 0.6);
            ASSERT_EQ(streamer.start(s.view, 0.0), StreamError::kOk);
            double t = 0.0;
            for (; streamer.phase() == StreamPhase::kExecuting; t += 0.004) (void)streamer.at(t);
            ASSERT_EQ(streamer.start_return(t), StreamError::kOk);
            for (; streamer.phase() == StreamPhase::kReturning; t += 0.004) (void)streamer.at(t);
            ASSERT_EQ(streamer.phase(), StreamPhase::kAtHome);
        }
        JointVector measured = home;
        for (int j = 0; j < kJointCount; ++j) measured[j] += 0.015 * unit(rng);
        const double t0 = 30.0;
        ASSERT_EQ(streamer.start_recovery(measured, t0), StreamError::kOk);
        EXPECT_EQ(streamer.phase(), StreamPhase::kRecovering);
        JointVector previous = measured;
        double end = t0;
        for (double now = t0; streamer.phase() == StreamPhase::kRecovering && now < t0 + 5.0; now += 0.004) {
            const parry::execute::Setpoint p = streamer.at(now);
            if (now == t0) {
                EXPECT_LT((p.position - measured).cwiseAbs().maxCoeff(), 1e-12) << "starts where the arm stands";
            }
            // Straight towards home, never past it, gently: the quintic's peak rate 15/8 per 0.5 s.
            for (int j = 0; j < kJointCount; ++j) {
                EXPECT_LE(std::abs(p.position[j] - home[j]), std::abs(measured[j] - home[j]) + 1e-12);
                EXPECT_LE(std::abs(p.position[j] - previous[j]),
                          0.004 * 1.875 / SetpointStreamer::kRecoveryMinTime * std::abs(measured[j] - home[j]) + 1e-12);
            }
            expect_recovery_velocity_is_derivative(streamer, now, p.velocity, 1e-5);
            previous = p.position;
            end = now;
        }
        EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
        EXPECT_NEAR(end - t0, SetpointStreamer::kRecoveryMinTime, 0.005);
        EXPECT_LT((previous - home).cwiseAbs().maxCoeff(), 1e-6);
    }
}

TEST(SetpointStreamer, RecoveryRefusesWithoutAPathOrFarFromIt) {
    std::mt19937 rng(12);
    const JointVector home = home_pose();
    SetpointStreamer streamer(home);
    JointVector away = home;
    away[0] += 0.3;
    EXPECT_EQ(streamer.start_recovery(away, 1.0), StreamError::kNoPath);
    away[0] = home[0] + 1.01 * SetpointStreamer::kOffPathTolerance;
    EXPECT_EQ(streamer.start_recovery(away, 1.0), StreamError::kNoPath);
    EXPECT_EQ(streamer.phase(), StreamPhase::kAtHome);
    Spline s = rest_to_rest(rng, home, 10, 0.6);
    ASSERT_EQ(streamer.start(s.view, 0.0), StreamError::kOk);
    JointVector off = parry::evaluate(s.view, 0.3, 0);
    off[2] += 0.1;  // jogged off the path
    EXPECT_EQ(streamer.start_recovery(off, 1.0), StreamError::kOffPath);
    EXPECT_EQ(streamer.phase(), StreamPhase::kExecuting);
    EXPECT_EQ(streamer.start_recovery(off, std::nan("")), StreamError::kBadTime);
}

}  // namespace
