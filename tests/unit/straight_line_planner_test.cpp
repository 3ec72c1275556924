// The straight-line planner against the truth: dense evaluation of the produced B-spline must respect every
// limit; the duration must be near the jerk-limited time-optimal lower bound; the certified
// segment check must agree with brute-force dense sampling of a clearance function.
#include <gtest/gtest.h>

#include <random>

#include "parry/bspline.hpp"
#include "plan/straight_line_planner.hpp"

namespace {

using parry::JointLimits;
using parry::JointVector;

JointLimits default_limits() {
    JointLimits limits;
    limits.lower << -3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813;
    limits.upper << 3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813;
    limits.velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    limits.acceleration << 30, 30, 30, 60, 60, 60;
    limits.jerk = JointVector::Constant(600);
    return limits;
}

JointVector random_within(std::mt19937& rng, const JointLimits& limits) {
    JointVector q;
    for (int j = 0; j < parry::kJointCount; ++j) {
        q[j] = std::uniform_real_distribution<double>(limits.lower[j], limits.upper[j])(rng);
    }
    return q;
}

TEST(StraightLinePlanner, DenseSamplesRespectEveryLimitAndEndsAreAtRest) {
    const JointLimits limits = default_limits();
    const parry::plan::RestToRestProfiles profiles;
    std::mt19937 rng(3);
    double worst_ratio = 0.0, ratio_sum = 0.0, bound_ratio_sum = 0.0;
    for (int trial = 0; trial < 300; ++trial) {
        const JointVector from = random_within(rng, limits);
        // Mix long and very short moves so every regime of the family is exercised.
        const double scale = std::pow(10.0, std::uniform_real_distribution<double>(-3.0, 0.0)(rng));
        const JointVector to = from + scale * (random_within(rng, limits) - from);
        const auto trajectory = parry::plan::straight_trajectory(from, to, profiles, limits);
        ASSERT_GT(trajectory.duration, 0.0);
        double rows[parry::kMaxSplineControlPoints][parry::kJointCount];
        for (std::size_t i = 0; i < trajectory.control_points.size(); ++i)
            for (int j = 0; j < parry::kJointCount; ++j) rows[i][j] = trajectory.control_points[i][j];
        const parry::BsplineView view{parry::plan::kProfileDegree, static_cast<int>(trajectory.control_points.size()),
                                      rows, trajectory.duration};
        const JointLimits* l = &limits;
        for (int k = 0; k <= 2000; ++k) {
            const double t = trajectory.duration * k / 2000.0;
            const JointVector q = parry::evaluate(view, t);
            const JointVector v = parry::evaluate(view, t, 1);
            const JointVector a = parry::evaluate(view, t, 2);
            const JointVector jerk = parry::evaluate(view, t, 3);
            for (int j = 0; j < parry::kJointCount; ++j) {
                ASSERT_LE(std::abs(v[j]), l->velocity[j] * (1 + 1e-9));
                ASSERT_LE(std::abs(a[j]), l->acceleration[j] * (1 + 1e-9));
                ASSERT_LE(std::abs(jerk[j]), l->jerk[j] * (1 + 1e-9));
                // On the segment: between the endpoints, joint by joint.
                ASSERT_GE(q[j], std::min(from[j], to[j]) - 1e-12);
                ASSERT_LE(q[j], std::max(from[j], to[j]) + 1e-12);
            }
        }
        EXPECT_LT((parry::evaluate(view, 0.0) - from).norm(), 1e-12);
        EXPECT_LT((parry::evaluate(view, trajectory.duration) - to).norm(), 1e-12);
        EXPECT_LT(parry::evaluate(view, 0.0, 1).norm() + parry::evaluate(view, trajectory.duration, 1).norm(), 1e-9);
        EXPECT_LT(parry::evaluate(view, 0.0, 2).norm() + parry::evaluate(view, trajectory.duration, 2).norm(), 1e-9);
        const double lower_bound = parry::plan::lower_bound_duration(to - from, limits);
        const double straight_optimum = parry::plan::straight_optimal_duration(to - from, limits);
        EXPECT_GE(straight_optimum, lower_bound * (1.0 - 1e-12));
        const double ratio = trajectory.duration / straight_optimum;
        EXPECT_GE(ratio, 1.0 - 1e-9);
        worst_ratio = std::max(worst_ratio, ratio);
        ratio_sum += ratio;
        bound_ratio_sum += trajectory.duration / lower_bound;
    }
    // The S-curve phases are rounded to whole knot spans: close to the straight optimum, never below.
    EXPECT_LT(worst_ratio, 1.02);
    std::printf(
        "duration / straight-segment time optimum over 300 moves: mean %.4f, worst %.4f; "
        "duration / per-joint lower bound: mean %.4f\n",
        ratio_sum / 300, worst_ratio, bound_ratio_sum / 300);
}

TEST(StraightLinePlanner, TimeOptimalDurationMatchesTheClosedFormsOfEachRegime) {
    using parry::plan::time_optimal_duration;
    const double v = 2.6, a = 30.0, j = 600.0;
    // Jerk only (short moves): four jerk phases of d / 2 each way, T = (32 d / j)^(1/3).
    EXPECT_NEAR(time_optimal_duration(0.01, v, a, j), std::cbrt(32.0 * 0.01 / j), 1e-12);
    // Long moves cruise at v: T = d / v + v / a + a / j.
    EXPECT_NEAR(time_optimal_duration(5.0, v, a, j), 5.0 / v + v / a + a / j, 1e-12);
    // Acceleration-limited without cruise (no velocity limit): d = w (w / a + a / j).
    const double w = 3.0;
    EXPECT_NEAR(time_optimal_duration(w * (w / a + a / j), 1e9, a, j), 2.0 * (w / a + a / j), 1e-12);
    // Continuous and increasing in d across every regime boundary.
    double previous = 0.0;
    for (double d = 0.01; d < 6.0; d += 0.001) {
        const double t = time_optimal_duration(d, v, a, j);
        EXPECT_GT(t, previous);
        if (previous > 0.0) {
            EXPECT_LT(t - previous, 0.005);  // slope <= 2.7 s/rad at d = 0.01
        }
        previous = t;
    }
}

TEST(StraightLinePlanner, CertifiedSegmentCheckAgreesWithDenseSampling) {
    // A synthetic workspace: a "tool point" moved by the joints with a known Lipschitz bound
    // and a spherical obstacle; dense sampling is the oracle.
    std::mt19937 rng(5);
    const JointVector reach = JointVector::Constant(1.0);
    auto tool = [](const JointVector& q) {
        Eigen::Vector3d p(std::cos(q[0]) * (0.5 + 0.3 * std::cos(q[1])), std::sin(q[0]) * (0.5 + 0.3 * std::cos(q[1])),
                          0.3 * std::sin(q[1]) + 0.2 * std::sin(q[2]));
        return p;
    };
    int agree = 0, collisions = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const Eigen::Vector3d obstacle(std::uniform_real_distribution<double>(-0.6, 0.6)(rng),
                                       std::uniform_real_distribution<double>(-0.6, 0.6)(rng),
                                       std::uniform_real_distribution<double>(-0.4, 0.4)(rng));
        const double radius = 0.3;
        auto clearance = [&](const JointVector& q) { return std::max(0.0, (tool(q) - obstacle).norm() - radius); };
        JointVector from = JointVector::Zero(), to = JointVector::Zero();
        for (int j = 0; j < 3; ++j) {
            from[j] = std::uniform_real_distribution<double>(-2, 2)(rng);
            to[j] = std::uniform_real_distribution<double>(-2, 2)(rng);
        }
        parry::plan::SegmentCheckSettings settings;
        settings.reach = reach;
        settings.min_clearance = 1e-6;
        const auto check = parry::plan::check_segment(from, to, clearance, settings);
        bool dense_free = true;
        for (int k = 0; k <= 20000 && dense_free; ++k) dense_free = clearance(from + (k / 20000.0) * (to - from)) > 0.0;
        // Certified free must never be wrong; a reported contact must be a real near-contact.
        if (check.free) {
            EXPECT_TRUE(dense_free) << trial;
        } else {
            ++collisions;
            EXPECT_LT(clearance(from + check.first_contact * (to - from)), settings.min_clearance);
        }
        agree += (check.free == dense_free);
    }
    EXPECT_GT(collisions, 20);
    EXPECT_GE(agree, 390);
}

}  // namespace
