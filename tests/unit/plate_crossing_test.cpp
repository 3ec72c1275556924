// Where the ball meets the shield's contact plane (tools/sim/plate_crossing): against the
// closed-form crossing of a straight flight with a plate at rest, tilted or moving; a throw
// stopped before the plane is extrapolated, one moving away never crosses.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "sim/plate_crossing.hpp"

namespace {

using parry::sim::PlateCrossing;
using parry::sim::PlateCrossingTracker;

constexpr double kSide = 0.30, kRadius = 0.05, kStep = 0.001;

TEST(PlateCrossing, StraightFlightsAtARandomPlateAgreeWithTheClosedForm) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int trial = 0; trial < 500; ++trial) {
        const Eigen::Matrix3d axes =
            Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
        const Eigen::Vector3d face(u(rng), u(rng), 1.0 + u(rng));
        const Eigen::Vector3d plate_velocity = 0.5 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        // Where (in the plate) and when the ball's centre is on the contact plane.
        const Eigen::Vector2d hit(0.3 * u(rng), 0.3 * u(rng));
        const double t_hit = 0.2 + 0.1 * (u(rng) + 1.0);
        // The ball comes in against the normal, obliquely, at 8-15 m/s relative to the plate.
        const Eigen::Vector3d in_plate(0.3 * u(rng), 0.3 * u(rng), -1.0);
        const Eigen::Vector3d relative = (11.5 + 3.5 * u(rng)) * (axes * in_plate.normalized());
        const Eigen::Vector3d at_hit =
            face + plate_velocity * t_hit + axes * Eigen::Vector3d(hit.x(), hit.y(), kRadius);
        PlateCrossingTracker tracker(kSide, kRadius);
        tracker.reset();
        for (int k = 0; k * kStep < 0.6; ++k) {
            const double t = k * kStep;
            const Eigen::Vector3d plate = face + plate_velocity * t;
            tracker.step(t, at_hit + (plate_velocity + relative) * (t - t_hit), plate, axes);
        }
        const PlateCrossing c = tracker.result();
        ASSERT_TRUE(c.crossed);
        EXPECT_FALSE(c.extrapolated);
        EXPECT_NEAR(c.time, t_hit, 1e-9);
        EXPECT_NEAR(c.offset, hit.norm(), 1e-9);
        EXPECT_NEAR(c.edge_margin, 0.5 * kSide - hit.cwiseAbs().maxCoeff(), 1e-9);
    }
}

TEST(PlateCrossing, StoppedBeforeThePlaneIsExtrapolatedAndMovingAwayNeverCrosses) {
    const Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d face = Eigen::Vector3d::Zero();
    PlateCrossingTracker tracker(kSide, kRadius);
    tracker.reset();
    // Comes straight down the normal at 10 m/s towards (0.2, 0.1), and is stopped 1 m short.
    for (int k = 0; k <= 100; ++k) {
        const double t = k * kStep;
        tracker.step(t, Eigen::Vector3d(0.2, 0.1, kRadius + 2.0 - 10.0 * t), face, axes);
    }
    PlateCrossing c = tracker.result();
    ASSERT_TRUE(c.crossed);
    EXPECT_TRUE(c.extrapolated);
    EXPECT_NEAR(c.time, 0.2, 1e-9);
    EXPECT_NEAR(c.edge_margin, 0.15 - 0.2, 1e-12);  // 5 cm outside the edge
    tracker.reset();
    EXPECT_FALSE(tracker.result().crossed);
    for (int k = 0; k <= 100; ++k)
        tracker.step(k * kStep, Eigen::Vector3d(0.0, 0.0, 1.0 + 10.0 * k * kStep), face, axes);
    EXPECT_FALSE(tracker.result().crossed);
    EXPECT_TRUE(std::isnan(tracker.result().offset));
}

}  // namespace
