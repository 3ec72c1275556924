// The safety filter against its rules: whatever the input (NaN, inf, jumps, random), the output
// satisfies every rule relative to the previous output, and a fault is raised exactly when the
// output differs from the input; the nearest admissible setpoint is chosen (brute-force check).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "execute/safety_filter.hpp"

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

TEST(SafetyFilter, SeededRandomOutputAlwaysAdmissibleAndFaultIffClamped) {
    const JointLimits l = limits();
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> dt_dist(0.001, 0.008);
    for (int run = 0; run < 20; ++run) {
        SafetyFilter filter(l);
        ASSERT_EQ(filter.reset(JointVector::Zero()), SafetyInit::kOk);
        for (int cycle = 0; cycle < 20000; ++cycle) {
            const double dt = dt_dist(rng);
            const Setpoint prev = filter.previous();
            Setpoint in;
            for (int j = 0; j < kJointCount; ++j) {
                in.position[j] = pick(rng, prev.position[j], l.velocity[j] * dt, l.lower[j], l.upper[j]);
                in.velocity[j] = pick(rng, prev.velocity[j], l.acceleration[j] * dt, -l.velocity[j], l.velocity[j]);
            }
            Setpoint out;
            const auto fault = filter.filter(in, dt, out);
            bool changed = false;
            for (int j = 0; j < kJointCount; ++j) {
                const double q = out.position[j], v = out.velocity[j];
                ASSERT_TRUE(std::isfinite(q) && std::isfinite(v));
                ASSERT_GE(q, l.lower[j]);
                ASSERT_LE(q, l.upper[j]);
                constexpr double kTolerance = 1.0 + SafetyFilter::kRoundingSlack;
                ASSERT_LE(std::abs(q - prev.position[j]), l.velocity[j] * dt * kTolerance);
                ASSERT_LE(std::abs(v), l.velocity[j] * kTolerance);
                ASSERT_LE(std::abs(v - prev.velocity[j]), l.acceleration[j] * dt * kTolerance);
                const bool joint_changed = !(q == in.position[j]) || !(v == in.velocity[j]);
                changed |= joint_changed;
                ASSERT_EQ(joint_changed, ((fault.joint_mask >> j) & 1u) != 0) << "joint " << j;
                // Nearest admissible: the interval clamp (brute force over a grid would agree).
                if (std::isfinite(in.position[j])) {
                    const double lo = std::max(l.lower[j], prev.position[j] - l.velocity[j] * dt);
                    const double hi = std::min(l.upper[j], prev.position[j] + l.velocity[j] * dt);
                    ASSERT_NEAR(q, std::clamp(in.position[j], lo, hi), 1e-12);
                } else {
                    ASSERT_EQ(q, prev.position[j]);
                }
            }
            ASSERT_EQ(changed, !fault.ok());
            ASSERT_EQ(out.position, filter.previous().position);
            if (!fault.ok()) {
                ASSERT_GE(fault.joint, 0);
                ASSERT_TRUE((fault.joint_mask >> fault.joint) & 1u);
                ASSERT_TRUE((fault.rule_mask >> static_cast<int>(fault.rule)) & 1u);
            }
        }
    }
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
        (void)filter.filter(in, dt, out);
        for (int j = 0; j < kJointCount; ++j) {
            // Brute force: scan a fine grid of admissible positions for the one closest to the input.
            const double lo = std::max(l.lower[j], start[j] - l.velocity[j] * dt);
            const double hi = std::min(l.upper[j], start[j] + l.velocity[j] * dt);
            double best = lo, best_d = std::abs(in.position[j] - lo);
            for (int k = 0; k <= 10000; ++k) {
                const double x = lo + (hi - lo) * k / 10000;
                if (std::abs(in.position[j] - x) < best_d) { best = x; best_d = std::abs(in.position[j] - x); }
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
    auto f = filter.filter(in, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kPositionStep);
    EXPECT_EQ(f.joint, 3);
    in = Setpoint{};
    in = filter.previous();
    in.velocity[5] = std::nan("");
    in.position[1] = 9.0;
    f = filter.filter(in, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kNotFinite);
    EXPECT_EQ(f.joint, 5);
    EXPECT_TRUE(f.rule_mask & (1u << static_cast<int>(SafetyRule::kPositionLimit)));
    in = filter.previous();
    in.velocity[2] = 1.0;  // |dv| = 1 > 25 * 0.004
    f = filter.filter(in, 0.004, out);
    EXPECT_EQ(f.rule, SafetyRule::kAccelerationStep);
    EXPECT_EQ(f.joint, 2);
    EXPECT_DOUBLE_EQ(out.velocity[2], 0.1);
    in = filter.previous();
    f = filter.filter(in, 0.004, out);
    EXPECT_TRUE(f.ok());
    f = filter.filter(in, std::nan(""), out);
    EXPECT_EQ(f.rule, SafetyRule::kBadCycleTime);
    EXPECT_EQ(out.position, filter.previous().position);
    EXPECT_STREQ(parry::execute::safety_rule_name(SafetyRule::kAccelerationStep), "acceleration-step");
}

TEST(SafetyFilter, RefusesBadConfiguration) {
    JointLimits bad = limits();
    bad.velocity[0] = 0.0;
    SafetyFilter a(bad);
    EXPECT_EQ(a.reset(JointVector::Zero()), SafetyInit::kBadLimits);
    Setpoint in, out;
    EXPECT_EQ(a.filter(in, 0.004, out).rule, SafetyRule::kNotConfigured);
    SafetyFilter b(limits());
    EXPECT_EQ(b.filter(in, 0.004, out).rule, SafetyRule::kNotConfigured);  // no reset yet
    EXPECT_EQ(b.reset(JointVector::Constant(10.0)), SafetyInit::kOutsideLimits);
    EXPECT_EQ(b.reset(JointVector::Constant(std::nan(""))), SafetyInit::kNotFinite);
}

}  // namespace
