// INSAT's trajectory optimiser against the truth: dense samples of every returned spline respect
// every limit; on a free straight move it matches the straight-line planner's optimum (and never beats the
// jerk-limited time-optimal lower bound); interior waypoints are passed within tolerance.
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "plan/insat_trajopt.hpp"
#include "plan/straight_line_planner.hpp"

namespace {

using parry::JointLimits;
using parry::JointVector;
using parry::plan::SplineTrajectory;

JointLimits default_limits() {
    JointLimits limits;
    limits.lower << -3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813;
    limits.upper << 3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813;
    limits.velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    limits.acceleration << 30, 30, 30, 60, 60, 60;
    limits.jerk = JointVector::Constant(600);
    return limits;
}

JointVector random_move(std::mt19937& rng, double scale) {
    JointVector q;
    for (int j = 0; j < parry::kJointCount; ++j) q[j] = std::uniform_real_distribution<double>(-scale, scale)(rng);
    return q;
}

// Dense samples (not the hull bounds the optimiser used) within every limit, ends at rest.
void expect_within_limits(const SplineTrajectory& s, const JointLimits& limits, const JointVector& from,
                          const JointVector& to) {
    for (int k = 0; k <= 2000; ++k) {
        const double t = s.duration * k / 2000.0;
        const JointVector v = s.at(t, 1), a = s.at(t, 2), jerk = s.at(t, 3);
        for (int j = 0; j < parry::kJointCount; ++j) {
            ASSERT_LE(std::abs(v[j]), limits.velocity[j] * (1 + 1e-9)) << "t " << t << " joint " << j;
            ASSERT_LE(std::abs(a[j]), limits.acceleration[j] * (1 + 1e-9)) << "t " << t << " joint " << j;
            ASSERT_LE(std::abs(jerk[j]), limits.jerk[j] * (1 + 1e-9)) << "t " << t << " joint " << j;
        }
    }
    EXPECT_LT((s.at(0.0) - from).norm(), 1e-12);
    EXPECT_LT((s.at(s.duration) - to).norm(), 1e-12);
    EXPECT_LT(s.at(0.0, 1).norm() + s.at(s.duration, 1).norm() + s.at(0.0, 2).norm() + s.at(s.duration, 2).norm(),
              1e-9);
}

TEST(InsatTrajOpt, FreeStraightMoveMatchesStraightLinePlannerWithinAFewPercent) {
    const JointLimits limits = default_limits();
    const parry::plan::TrajectoryOptimizer optimizer(limits);
    const parry::plan::RestToRestProfiles profiles;
    std::mt19937 rng(11);
    double worst = 0.0, best = 10.0;
    for (int trial = 0; trial < 40; ++trial) {
        const JointVector from = random_move(rng, 1.0);
        const JointVector to = from + random_move(rng, trial % 2 == 0 ? 1.5 : 0.3);
        const auto result = optimizer.optimize({from, to}, nullptr);
        ASSERT_TRUE(result.ok());
        const SplineTrajectory& s = result.iterates.front();
        expect_within_limits(s, limits, from, to);
        const double v1 = parry::plan::straight_trajectory(from, to, profiles, limits).duration;
        const double lower = parry::plan::lower_bound_duration(to - from, limits);
        EXPECT_GE(s.duration, lower * (1 - 1e-9));
        worst = std::max(worst, s.duration / v1);
        best = std::min(best, s.duration / v1);
    }
    std::printf("optimiser / straight-line planner duration on 40 free straight moves: %.3f .. %.3f\n", best, worst);
    EXPECT_LT(worst, 1.03);
}

TEST(InsatTrajOpt, InteriorWaypointsArePassedWithinTolerance) {
    const JointLimits limits = default_limits();
    const parry::plan::TrajectoryOptimizer optimizer(limits);
    const double tolerance = optimizer.settings().waypoint_tolerance;
    std::mt19937 rng(5);
    for (int trial = 0; trial < 20; ++trial) {
        std::vector<JointVector> waypoints{random_move(rng, 1.0)};
        const int interior = 1 + trial % 4;
        for (int k = 0; k <= interior; ++k) waypoints.push_back(waypoints.back() + random_move(rng, 0.4));
        const auto result = optimizer.optimize(waypoints, nullptr);
        ASSERT_TRUE(result.ok());
        const SplineTrajectory& s = result.iterates.front();
        expect_within_limits(s, limits, waypoints.front(), waypoints.back());
        for (int k = 1; k <= interior; ++k) {
            double closest = 1e9;
            for (int i = 0; i <= 4000; ++i)
                closest = std::min(
                    closest,
                    (s.at(s.duration * i / 4000.0) - waypoints[static_cast<std::size_t>(k)]).lpNorm<Eigen::Infinity>());
            EXPECT_LE(closest, tolerance * 1.05) << "trial " << trial << " waypoint " << k;
        }
    }
}

}  // namespace
