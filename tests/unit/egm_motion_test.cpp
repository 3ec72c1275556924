// The emulated EGM control law (tools/sim/egm_motion): step response of the position loop, the
// velocity limits, and the lag of a sensor that streams positions without speed feed-forward,
// measured against the same reference streamed with it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/egm_motion.hpp"

namespace {

using parry::JointVector;
using parry::sim::EgmFilterLevel;
using parry::sim::EgmMotion;
using parry::sim::EgmMotionConfig;

constexpr double kCycle = 0.004;  // EGM cycle
constexpr double kStep = 0.001;   // law / physics step

EgmMotionConfig config() {
    EgmMotionConfig c;
    c.velocity_limit << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    return c;
}

// Streams reference(t) (and its derivative when feed_forward) every cycle, as a sensor answering
// each EgmRobot at once; returns the joint-1 positions at every step.
template <typename Reference, typename Rate>
std::vector<double> follow(const EgmMotionConfig& c, Reference reference, Rate rate, bool feed_forward,
                           double duration) {
    EgmMotion motion(c, JointVector::Constant(reference(0.0)));
    std::vector<double> q;
    const int steps = static_cast<int>(std::lround(duration / kStep));
    for (int i = 0; i < steps; ++i) {
        const double t = i * kStep;
        if (i % 4 == 0) {
            motion.add_reference(t, JointVector::Constant(reference(t)),
                                 JointVector::Constant(feed_forward ? rate(t) : 0.0));
        }
        motion.step(t, kStep);
        q.push_back(motion.position()[0]);
    }
    return q;
}

// The delay d (s, on a 1 ms grid) minimising the squared error between q(t) and reference(t - d)
// over the last second: how far behind the reference the joint runs.
template <typename Reference>
double measured_lag(const std::vector<double>& q, Reference reference) {
    double best_delay = 0.0;
    double best_error = INFINITY;
    for (int d = 0; d <= 500; ++d) {
        double error = 0.0;
        for (std::size_t i = q.size() - 1000; i < q.size(); ++i) {
            const double e = q[i] - reference((static_cast<double>(i) - d) * kStep);
            error += e * e;
        }
        if (error < best_error) {
            best_error = error;
            best_delay = d * kStep;
        }
    }
    return best_delay;
}

TEST(EgmMotion, PositionStepSettlesLikeTheFirstOrderLoopAfterTheLag) {
    EgmMotionConfig c = config();
    EgmMotion motion(c, JointVector::Zero());
    const double target = 0.05;  // rad: small, so no joint reaches its velocity limit
    motion.add_reference(0.0, JointVector::Constant(target), JointVector::Zero());
    double peak = 0.0;
    double at_time_constant = 0.0;
    const double k = c.position_gain;
    for (int i = 0; i < 3000; ++i) {
        const double t = i * kStep;
        motion.step(t, kStep);
        if (t < c.lag - 1e-9) {
            ASSERT_EQ(motion.position()[0], 0.0) << "moved before the control lag at t = " << t;
        }
        peak = std::max(peak, motion.position()[0]);
        // One loop time constant after the lag (plus the ~8 ms filter delay): about 1 - 1/e.
        if (std::abs(t - (c.lag + 1.0 / k + 1.0 / (2.0 * M_PI * c.bandwidth))) < 0.5 * kStep) {
            at_time_constant = motion.position()[0];
        }
    }
    EXPECT_NEAR(at_time_constant / target, 1.0 - std::exp(-1.0), 0.03);
    EXPECT_NEAR(motion.position()[0], target, 1e-5);  // 3 s = 15 time constants
    EXPECT_LT(peak, target * 1.01);                   // a first-order loop barely overshoots
}

TEST(EgmMotion, SpeedsNeverExceedTheJointLimits) {
    EgmMotionConfig c = config();
    EgmMotion motion(c, JointVector::Zero());
    motion.add_reference(0.0, JointVector::Constant(3.0), JointVector::Constant(50.0));
    double worst = 0.0;
    for (int i = 0; i < 500; ++i) {
        motion.step(i * kStep, kStep);
        worst = std::max(worst, (motion.velocity().cwiseAbs() - c.velocity_limit).maxCoeff());
    }
    EXPECT_LE(worst, 1e-12);
    EXPECT_NEAR(motion.velocity()[0], c.velocity_limit[0], 1e-12);  // pinned at the limit
    EXPECT_GT(motion.utilization(), 100.0);
}

TEST(EgmMotion, RawLevelHasNoFilterDelay) {
    EgmMotionConfig c = config();
    c.level = EgmFilterLevel::kRaw;
    EgmMotion motion(c, JointVector::Zero());
    motion.add_reference(0.0, JointVector::Constant(0.01), JointVector::Zero());
    for (int i = 0; i * kStep < c.lag + 1e-9; ++i) motion.step(i * kStep, kStep);
    // The first step after the lag already moves at k * error.
    EXPECT_NEAR(motion.velocity()[0], c.position_gain * 0.01, 1e-12);
}

// The same 0.5 Hz sine reference, streamed with and without speedRef. Without feed-forward the
// joint runs behind by about the loop's time constant 1/k on top of the lag and filter delay; with
// it, only the lag and the filter's delay remain.
TEST(EgmMotion, PositionsWithoutFeedForwardLagVisiblyBehind) {
    const EgmMotionConfig c = config();
    const double w = 2.0 * M_PI * 0.5;
    auto reference = [w](double t) { return 0.3 * std::sin(w * t); };
    auto rate = [w](double t) { return 0.3 * w * std::cos(w * t); };
    const std::vector<double> with_ff = follow(c, reference, rate, true, 4.0);
    const std::vector<double> without_ff = follow(c, reference, rate, false, 4.0);
    const double lag_ff = measured_lag(with_ff, reference);
    const double lag_no_ff = measured_lag(without_ff, reference);
    std::printf("lag with speedRef %.3f s, without %.3f s (k %.1f /s, lag %.3f s, LP %.0f Hz)\n", lag_ff, lag_no_ff,
                c.position_gain, c.lag, c.bandwidth);
    const double filter_delay = 1.0 / (2.0 * M_PI * c.bandwidth);
    EXPECT_NEAR(lag_ff, c.lag + filter_delay, 0.006);
    // A first-order loop 1/(1 + s/k) delays a sine of frequency w by atan(w/k)/w.
    EXPECT_NEAR(lag_no_ff - lag_ff, std::atan(w / c.position_gain) / w, 0.01);
    EXPECT_GT(lag_no_ff, lag_ff + 0.15);
}

}  // namespace
