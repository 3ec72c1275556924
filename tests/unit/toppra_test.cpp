// TOPP-RA against independent oracles: the closed-form bang-coast-bang time of a straight line,
// and a brute-force dynamic programme over a fine (s, s'^2) grid on a curved path; limits at the
// grid points; the polyline variant stops at corners.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "plan/baselines/toppra.hpp"

namespace {

using parry::JointLimits;
using parry::JointVector;

JointLimits limits_for_test() {
    JointLimits limits;
    limits.lower = JointVector::Constant(-10);
    limits.upper = JointVector::Constant(10);
    limits.velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    limits.acceleration << 30, 30, 30, 60, 60, 60;
    limits.jerk = JointVector::Constant(600);
    return limits;
}

// Bang-coast-bang along a line: the slowest joint's trapezoid, scaled to the line.
double straight_optimum(const JointVector& delta, const JointLimits& limits) {
    const double length = delta.norm();
    double v = 1e300, a = 1e300;  // path speed and acceleration limits
    for (int j = 0; j < parry::kJointCount; ++j) {
        const double c = std::abs(delta[j]) / length;
        if (c > 0) {
            v = std::min(v, limits.velocity[j] / c);
            a = std::min(a, limits.acceleration[j] / c);
        }
    }
    return length >= v * v / a ? length / v + v / a : 2.0 * std::sqrt(length / a);
}

TEST(Toppra, StraightLineMatchesTheClosedFormOptimum) {
    const JointLimits limits = limits_for_test();
    for (double scale : {0.05, 0.3, 1.0, 2.5}) {
        JointVector delta;
        delta << 1.0, -0.6, 0.4, 1.5, -0.2, 0.9;
        delta *= scale;
        const auto path = parry::plan::parameterise_spline({JointVector::Zero(), delta}, limits);
        ASSERT_TRUE(path.ok());
        const double optimum = straight_optimum(delta, limits);
        EXPECT_NEAR(path.duration(), optimum, 0.01 * optimum) << "scale " << scale;
        EXPECT_LT((path.q.back() - delta).norm(), 1e-9);
    }
}

// Minimum time over a fine grid of s and x = s'^2 by dynamic programming (transitions with
// constant s'' per step, every limit checked at the step's start, as TOPP-RA's collocation).
double brute_force_time(const std::vector<double>& s, const std::vector<JointVector>& dq,
                        const std::vector<JointVector>& ddq, const JointLimits& limits, double x_top, int levels) {
    const std::size_t n = s.size();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> best(static_cast<std::size_t>(levels) + 1, inf), next(best.size());
    auto x_of = [&](int l) { return x_top * l / levels; };
    best[0] = 0.0;
    for (std::size_t i = 0; i + 1 < n; ++i) {
        std::fill(next.begin(), next.end(), inf);
        const double delta = s[i + 1] - s[i];
        for (int l = 0; l <= levels; ++l) {
            if (best[static_cast<std::size_t>(l)] == inf) continue;
            const double x = x_of(l);
            bool velocity_ok = true;
            for (int j = 0; j < parry::kJointCount; ++j)
                velocity_ok = velocity_ok && std::abs(dq[i][j]) * std::sqrt(x) <= limits.velocity[j] * (1 + 1e-12);
            if (!velocity_ok) continue;
            for (int m = 0; m <= levels; ++m) {
                const double x1 = x_of(m);
                const double u = (x1 - x) / (2.0 * delta);
                bool ok = true;
                for (int j = 0; j < parry::kJointCount && ok; ++j)
                    ok = std::abs(dq[i][j] * u + ddq[i][j] * x) <= limits.acceleration[j] * (1 + 1e-12);
                if (!ok || (x == 0.0 && x1 == 0.0)) continue;
                const double t = best[static_cast<std::size_t>(l)] + 2.0 * delta / (std::sqrt(x) + std::sqrt(x1));
                next[static_cast<std::size_t>(m)] = std::min(next[static_cast<std::size_t>(m)], t);
            }
        }
        best.swap(next);
    }
    return best[0];  // at rest at the end
}

TEST(Toppra, CurvedPathMatchesABruteForceDynamicProgramme) {
    const JointLimits limits = limits_for_test();
    // A quarter circle of radius 0.8 rad in (J1, J2), the other joints still.
    const double radius = 0.8;
    const int N = 60;
    std::vector<double> s(N + 1);
    std::vector<JointVector> q(s.size()), dq(s.size()), ddq(s.size());
    for (int i = 0; i <= N; ++i) {
        const double theta = 0.5 * M_PI * i / N;
        s[static_cast<std::size_t>(i)] = radius * theta;
        q[static_cast<std::size_t>(i)] = JointVector::Zero();
        dq[static_cast<std::size_t>(i)] = JointVector::Zero();
        ddq[static_cast<std::size_t>(i)] = JointVector::Zero();
        q[static_cast<std::size_t>(i)].head<2>() << radius * std::cos(theta), radius * std::sin(theta);
        dq[static_cast<std::size_t>(i)].head<2>() << -std::sin(theta), std::cos(theta);
        ddq[static_cast<std::size_t>(i)].head<2>() << -std::cos(theta) / radius, -std::sin(theta) / radius;
    }
    const auto path = parry::plan::toppra(s, q, dq, ddq, limits);
    ASSERT_TRUE(path.ok());
    const double oracle = brute_force_time(s, dq, ddq, limits, 16.0, 1200);
    std::printf("quarter circle: TOPP-RA %.4f s, brute force %.4f s\n", path.duration(), oracle);
    EXPECT_NEAR(path.duration(), oracle, 0.02 * oracle);
    for (std::size_t i = 0; i < path.time.size(); ++i) {
        for (int j = 0; j < parry::kJointCount; ++j) {
            EXPECT_LE(std::abs(path.qd[i][j]), limits.velocity[j] * (1 + 1e-6));
            EXPECT_LE(std::abs(path.qdd[i][j]), limits.acceleration[j] * (1 + 1e-6));
        }
    }
}

TEST(Toppra, PolylineStopsAtEveryCorner) {
    const JointLimits limits = limits_for_test();
    JointVector a = JointVector::Zero(), b = JointVector::Zero(), c = JointVector::Zero();
    b[0] = 1.0;
    c[0] = 1.0;
    c[1] = 1.0;
    const auto path = parry::plan::parameterise_polyline({a, b, c}, limits);
    ASSERT_TRUE(path.ok());
    JointVector ab = b - a, bc = c - b;
    const double expected = straight_optimum(ab, limits) + straight_optimum(bc, limits);
    EXPECT_NEAR(path.duration(), expected, 0.01 * expected);
}

}  // namespace
