// The safety filter against its rules: whatever the input (NaN, inf, jumps, random) and however
// unevenly it is sampled, the output satisfies every rule relative to the previous output (the
// jerk rule wherever it can hold with the others), and a fault is raised exactly when the output
// differs from the input; the nearest admissible setpoint is chosen (brute-force check). A
// jerk-limited motion sampled at jittered EGM times always passes; one whose acceleration steps does not.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "execute/safety_filter.hpp"
#include "parry/online_trajectory.hpp"

namespace {

using parry::JointLimits;
using parry::JointVector;
using parry::kJointCount;
using parry::execute::SafetyFilter;
using parry::execute::SafetyInit;
using parry::execute::SafetyRule;
using parry::execute::Setpoint;

JointLimits limits() {
    JointLimits l;
    l.lower << -3.0, -1.5, -1.2, -3.5, -2.0, -6.0;
    l.upper << 3.0, 2.0, 1.1, 3.5, 2.0, 6.0;
    l.velocity << 2.6, 2.6, 2.6, 5.4, 5.4, 7.8;
    l.acceleration << 20, 20, 25, 40, 40, 60;
    l.jerk = JointVector::Constant(1000);
    return l;
}

double pick(std::mt19937& rng, double prev, double bound, double lo, double hi) {
    const double inf = std::numeric_limits<double>::infinity();
    switch (rng() % 10) {
        case 0: return std::nan("");
        case 1: return (rng() % 2) ? inf : -inf;
        case 2: return prev + std::uniform_real_distribution<double>(-100, 100)(rng);  // jump
        case 3: return (rng() % 2) ? lo - 1e-9 : hi + 1e-9;
        case 4: return prev + ((rng() % 2) ? bound : -bound);  // exactly on the bound
        default: return prev + std::uniform_real_distribution<double>(-1.2 * bound, 1.2 * bound)(rng);
    }
}

// The velocities the jerk rule admits after `prev` (sampled `h_prev` before it, with acceleration
// `a_prev`), for a sample `h` after it.
struct JerkInterval {
    double lo, hi;
};
JerkInterval jerk_interval(double v_prev, double a_prev, double h, double h_prev, double jerk) {
    const double da = jerk * 0.5 * (h + h_prev);
    return {v_prev + h * (a_prev - da), v_prev + h * (a_prev + da)};
}

TEST(SafetyFilter, SeededRandomOutputAlwaysAdmissibleAndFaultIffClamped) {
    const JointLimits l = limits();
    std::mt19937 rng(2024);
    // EGM replies: mostly 4 ms apart, some late, some early after a late one; dt is what the
    // control module passes (never below the 4 ms cycle).
    std::uniform_real_distribution<double> interval_dist(0.0002, 0.009);
    long jerk_checked = 0, jerk_faults = 0;
    for (int run = 0; run < 20; ++run) {
        SafetyFilter filter(l);
        ASSERT_EQ(filter.reset(JointVector::Zero()), SafetyInit::kOk);
        double time = 0.0, h_prev = 0.0;
        JointVector a_prev = JointVector::Zero();
        for (int cycle = 0; cycle < 20000; ++cycle) {
            const double h = (rng() % 3 == 0) ? interval_dist(rng) : 0.004;
            const double dt = std::max(h, 0.004);
            const double before = time;
            time += h;
            // The interval as the filter sees it (a difference of sample times); the first sample
            // after reset() is taken as dt after the previous one.
            const double h_rule = cycle == 0 ? dt : time - before;
            const Setpoint prev = filter.previous();
            Setpoint in;
            for (int j = 0; j < kJointCount; ++j) {
                in.position[j] = pick(rng, prev.position[j], l.velocity[j] * dt, l.lower[j], l.upper[j]);
                if (rng() % 2) {
                    in.velocity[j] = pick(rng, prev.velocity[j], l.acceleration[j] * dt, -l.velocity[j], l.velocity[j]);
                } else {  // around what the jerk rule admits
                    const JerkInterval band = jerk_interval(prev.velocity[j], a_prev[j], h_rule, h_prev, l.jerk[j]);
                    const double centre = 0.5 * (band.lo + band.hi), half = 0.5 * (band.hi - band.lo);
                    in.velocity[j] = pick(rng, centre, half, -l.velocity[j], l.velocity[j]);
                }
            }
            Setpoint out;
            const auto fault = filter.filter(in, time, dt, out);
            bool changed = false, unfixable = false;
            constexpr double kTolerance = 1.0 + SafetyFilter::kRoundingSlack;
            for (int j = 0; j < kJointCount; ++j) {
                const double q = out.position[j], v = out.velocity[j];
                ASSERT_TRUE(std::isfinite(q) && std::isfinite(v));
                ASSERT_GE(q, l.lower[j]);
                ASSERT_LE(q, l.upper[j]);
                ASSERT_LE(std::abs(q - prev.position[j]), l.velocity[j] * dt * kTolerance);
                ASSERT_LE(std::abs(v), l.velocity[j] * kTolerance);
                ASSERT_LE(std::abs(v - prev.velocity[j]), l.acceleration[j] * dt * kTolerance);
                // The jerk rule holds wherever its interval meets the hard one.
                const JerkInterval band = jerk_interval(prev.velocity[j], a_prev[j], h_rule, h_prev, l.jerk[j]);
                const double hard_lo = std::max(-l.velocity[j], prev.velocity[j] - l.acceleration[j] * dt);
                const double hard_hi = std::min(l.velocity[j], prev.velocity[j] + l.acceleration[j] * dt);
                const double width = band.hi - band.lo;
                const bool jerk_can_hold = band.lo <= hard_hi && band.hi >= hard_lo;
                if (jerk_can_hold) {
                    ++jerk_checked;
                    ASSERT_GE(v, band.lo - 1e-9 * width) << "cycle " << cycle << " joint " << j;
                    ASSERT_LE(v, band.hi + 1e-9 * width) << "cycle " << cycle << " joint " << j;
                }
                const bool joint_changed = !(q == in.position[j]) || !(v == in.velocity[j]);
                changed |= joint_changed;
                // A clamped joint is named; an unchanged one only when it breaks the jerk rule,
                // which cannot hold with the others.
                const bool named = ((fault.joint_mask >> j) & 1u) != 0;
                if (joint_changed) {
                    ASSERT_TRUE(named) << "joint " << j;
                } else if (named) {
                    ASSERT_FALSE(jerk_can_hold) << "cycle " << cycle << " joint " << j;
                }
                unfixable |= named && !joint_changed;
                // Nearest admissible: the interval clamp (brute force over a grid would agree).
                if (std::isfinite(in.position[j])) {
                    const double lo = std::max(l.lower[j], prev.position[j] - l.velocity[j] * dt);
                    const double hi = std::min(l.upper[j], prev.position[j] + l.velocity[j] * dt);
                    ASSERT_NEAR(q, std::clamp(in.position[j], lo, hi), 1e-12);
                } else {
                    ASSERT_EQ(q, prev.position[j]);
                }
                a_prev[j] = (v - prev.velocity[j]) / h_rule;
            }
            h_prev = h_rule;
            if (fault.rule_mask & (1u << static_cast<int>(SafetyRule::kJerkStep))) ++jerk_faults;
            ASSERT_EQ(changed || unfixable, !fault.ok());
            ASSERT_EQ(out.position, filter.previous().position);
            if (!fault.ok()) {
                ASSERT_GE(fault.joint, 0);
                ASSERT_TRUE((fault.joint_mask >> fault.joint) & 1u);
                ASSERT_TRUE((fault.rule_mask >> static_cast<int>(fault.rule)) & 1u);
            }
        }
    }
    // The random inputs exercise the jerk rule, both ways.
    EXPECT_GT(jerk_checked, 100000);
    EXPECT_GT(jerk_faults, 10000);
}

TEST(SafetyFilter, NearestAdmissibleAgreesWithBruteForce) {
    const JointLimits l = limits();
    std::mt19937 rng(77);
    for (int trial = 0; trial < 2000; ++trial) {
        SafetyFilter filter(l);
        JointVector start;
        for (int j = 0; j < kJointCount; ++j)
            start[j] = std::uniform_real_distribution<double>(l.lower[j], l.upper[j])(rng);
        ASSERT_EQ(filter.reset(start), SafetyInit::kOk);
        const double dt = 0.004;
        Setpoint in;
        for (int j = 0; j < kJointCount; ++j) {
            in.position[j] = start[j] + std::uniform_real_distribution<double>(-0.05, 0.05)(rng);
            in.velocity[j] = std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
        }
        Setpoint out;
        (void)filter.filter(in, 0.0, dt, out);
        for (int j = 0; j < kJointCount; ++j) {
            // Velocity: from rest the jerk rule admits |v| <= j_max dt^2 / 2, inside the
            // acceleration step; the nearest of a fine grid over it.
            const double vmax = l.jerk[j] * dt * dt / 2;
            double best_v = -vmax;
            for (int k = 0; k <= 10000; ++k) {
                const double x = -vmax + 2 * vmax * k / 10000;
                if (std::abs(in.velocity[j] - x) < std::abs(in.velocity[j] - best_v)) best_v = x;
            }
            EXPECT_NEAR(out.velocity[j], best_v, 2 * vmax / 10000 + 1e-12);
            // Brute force: scan a fine grid of admissible positions for the one closest to the input.
            const double lo = std::max(l.lower[j], start[j] - l.velocity[j] * dt);
            const double hi = std::min(l.upper[j], start[j] + l.velocity[j] * dt);
            double best = lo, best_d = std::abs(in.position[j] - lo);
            for (int k = 0; k <= 10000; ++k) {
                const double x = lo + (hi - lo) * k / 10000;
                if (std::abs(in.position[j] - x) < best_d) {
                    best = x;
                    best_d = std::abs(in.position[j] - x);
                }
            }
            EXPECT_NEAR(out.position[j], best, (hi - lo) / 10000 + 1e-12);
        }
    }
}

TEST(SafetyFilter, NamesTheRuleAndJoint) {
    SafetyFilter filter(limits());
    ASSERT_EQ(filter.reset(JointVector::Zero()), SafetyInit::kOk);
    Setpoint in, out;
    in.position[3] = 0.5;  // step far above 5.4 * 0.004
    auto f = filter.filter(in, 0.004, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kPositionStep);
    EXPECT_EQ(f.joint, 3);
    in = Setpoint{};
    in = filter.previous();
    in.velocity[5] = std::nan("");
    in.position[1] = 9.0;
    f = filter.filter(in, 0.008, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kNotFinite);
    EXPECT_EQ(f.joint, 5);
    EXPECT_TRUE(f.rule_mask & (1u << static_cast<int>(SafetyRule::kPositionLimit)));
    in = filter.previous();
    in.velocity[2] = 1.0;  // |dv| = 1 > 25 * 0.004
    f = filter.filter(in, 0.012, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kAccelerationStep);
    EXPECT_EQ(f.joint, 2);
    EXPECT_TRUE(f.rule_mask & (1u << static_cast<int>(SafetyRule::kJerkStep)));
    // At rest before: the acceleration may change by 1000 * (0.004 + 0.004) / 2 = 4 rad/s^2.
    EXPECT_DOUBLE_EQ(out.velocity[2], 0.016);
    in = filter.previous();
    in.velocity[2] = 0.016 + 0.004 * (4.0 + 4.5);  // acceleration 4 -> 8.5 rad/s^2 in one cycle
    f = filter.filter(in, 0.016, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kJerkStep);
    EXPECT_EQ(f.joint, 2);
    EXPECT_DOUBLE_EQ(out.velocity[2], 0.016 + 0.004 * 8.0);
    in = filter.previous();
    in.velocity[2] += 0.004 * 8.0;  // the same acceleration again
    f = filter.filter(in, 0.020, 0.004, out);
    EXPECT_TRUE(f.ok());
    f = filter.filter(in, 0.024, std::nan(""), out);
    EXPECT_EQ(f.rule, SafetyRule::kBadCycleTime);
    EXPECT_EQ(out.position, filter.previous().position);
    EXPECT_STREQ(parry::execute::safety_rule_name(SafetyRule::kAccelerationStep), "acceleration-step");
    EXPECT_STREQ(parry::execute::safety_rule_name(SafetyRule::kJerkStep), "jerk-step");
}

TEST(SafetyFilter, RefusesBadConfiguration) {
    JointLimits bad = limits();
    bad.velocity[0] = 0.0;
    SafetyFilter a(bad);
    EXPECT_EQ(a.reset(JointVector::Zero()), SafetyInit::kBadLimits);
    Setpoint in, out;
    EXPECT_EQ(a.filter(in, 0.0, 0.004, out).rule, SafetyRule::kNotConfigured);
    JointLimits no_jerk = limits();
    no_jerk.jerk[4] = 0.0;
    SafetyFilter c(no_jerk);
    EXPECT_EQ(c.reset(JointVector::Zero()), SafetyInit::kBadLimits);
    SafetyFilter b(limits());
    EXPECT_EQ(b.filter(in, 0.0, 0.004, out).rule, SafetyRule::kNotConfigured);  // no reset yet
    EXPECT_EQ(b.reset(JointVector::Constant(10.0)), SafetyInit::kOutsideLimits);
    EXPECT_EQ(b.reset(JointVector::Constant(std::nan(""))), SafetyInit::kNotFinite);
}

// A time-optimal jerk-limited motion runs at the jerk limit: sampled at jittered reply times
// (late replies, early ones after them) it must pass every cycle. The same motion started 20 ms
// into it (an acceleration that steps from zero) must not.
TEST(SafetyFilter, JerkLimitedMotionAtJitteredTimesPassesAndASteppedStartDoesNot) {
    JointLimits l = limits();
    l.lower = JointVector::Constant(-6.0);
    l.upper = JointVector::Constant(6.0);
    const JointVector zero = JointVector::Zero();
    const JointVector target = (JointVector() << 1.2, -0.8, 0.6, 1.5, -1.0, 2.0).finished();
    parry::otg::Trajectory motion;
    ASSERT_EQ(parry::otg::plan(zero, zero, zero, target, zero, l, motion), parry::otg::OtgResult::kOk);
    std::mt19937 rng(5);
    for (const double skip : {0.0, 0.020}) {
        SafetyFilter filter(l);
        ASSERT_EQ(filter.reset(zero), SafetyInit::kOk);
        double t = 0.0, last = 0.0;
        int faults = 0, jerk_faults = 0, cycles = 0;
        while (t < motion.duration + 0.05) {
            // Every fifth reply late by up to 3 ms, the next one early by as much.
            const int phase = cycles % 5;
            const double late = std::uniform_real_distribution<double>(0.0, 0.003)(rng);
            t += phase == 3 ? 0.004 + late : phase == 4 ? 0.004 - late : 0.004;
            Setpoint in;
            JointVector qdd;
            motion.sample(t + skip, in.position, in.velocity, qdd);
            const double dt = std::max(t - last, 0.004);
            last = t;
            Setpoint out;
            const auto fault = filter.filter(in, t, dt, out);
            if (!fault.ok()) ++faults;
            if (fault.rule_mask & (1u << static_cast<int>(SafetyRule::kJerkStep))) ++jerk_faults;
            ++cycles;
        }
        if (skip == 0.0) {
            EXPECT_EQ(faults, 0) << "of " << cycles << " cycles";
        } else {
            EXPECT_GE(jerk_faults, 1);
        }
    }
}

}  // namespace
