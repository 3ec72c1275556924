// The physical ceiling (tools/bench/ideal_intercept): the full-throttle reach time against a
// brute-force integration of the same jerk law, and the ideal controller on throws whose answer is
// known: a ball flown straight into the plate at home, one never seen, one seen too late.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../repo_file.hpp"
#include "bench/ideal_intercept.hpp"
#include "sim/launcher.hpp"
#include "sim/sim_model.hpp"

namespace {

using parry::bench::full_throttle_time;
using parry::bench::IdealInterceptor;
using parry::sim::BallState;

// The first time the full-throttle law (jerk +J to a = A, hold, jerk -J so that v lands on V,
// cruise) covers `distance`, by explicit integration at 1 us: a different method from the closed
// form under test.
double integrated_reach_time(double distance, double v_max, double a_max, double j_max) {
    constexpr double dt = 1e-6;
    double x = 0.0, v = 0.0, a = 0.0, t = 0.0;
    while (x < distance) {
        // Start the ramp down when, ramping now, the velocity would land on the limit.
        const double j = v + 0.5 * a * a / j_max >= v_max ? -j_max : (a < a_max ? j_max : 0.0);
        const double a_next = std::clamp(a + j * dt, 0.0, a_max);
        const double v_next = std::min(v + 0.5 * (a + a_next) * dt, v_max);
        x += 0.5 * (v + v_next) * dt;
        v = v_next;
        a = v >= v_max ? 0.0 : a_next;
        t += dt;
    }
    return t;
}

TEST(FullThrottle, MatchesABruteForceIntegrationOfTheSameLaw) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int i = 0; i < 40; ++i) {
        const double v = 0.5 + 7.0 * unit(rng), a = 5.0 + 95.0 * unit(rng), j = 100.0 + 1900.0 * unit(rng);
        const double d = 3.0 * unit(rng) * unit(rng);
        EXPECT_NEAR(full_throttle_time(d, v, a, j), integrated_reach_time(d, v, a, j), 2e-5)
            << "d " << d << " v " << v << " a " << a << " j " << j;
    }
    EXPECT_EQ(full_throttle_time(0.0, 2.0, 30.0, 600.0), 0.0);
    // Within the first jerk ramp: x = J t^3 / 6.
    EXPECT_NEAR(full_throttle_time(600.0 * 0.01 * 0.01 * 0.01 / 6.0, 2.0, 30.0, 600.0), 0.01, 1e-12);
}

class IdealInterceptTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
    }
    // A ball flown from `from` at `speed` straight through `through`, gravity and drag on, so that
    // it passes `through` (sampled every kFlightStep from launch).
    std::vector<BallState> flight_through(const Eigen::Vector3d& from, const Eigen::Vector3d& through, double speed) const {
        const double drag = parry::sim::drag_constant(cell.config.ball_radius, parry::sim::kBallMass);
        const double time = (through - from).norm() / speed;
        BallState launch;
        launch.position = from;
        launch.velocity = parry::sim::aim(from, through, time, drag);
        return parry::sim::ball_flight(launch, parry::sim::kFlightStep, static_cast<int>(time / parry::sim::kFlightStep) + 400,
                                       drag);
    }
    // The plate's front-face centre at home, in world.
    Eigen::Vector3d home_plate() const {
        const Eigen::Isometry3d T = cell.T_world_base * parry::forward_tool0(cell.geometry(), cell.config.robot.home);
        return T * Eigen::Vector3d(0.0, 0.0, cell.config.shield.offset);
    }
    parry::CellSetup cell;
};

TEST_F(IdealInterceptTest, ABallSeenAtThePlateAtHomeNeedsNoMotion) {
    // A straight flight along -x through the plate's centre at home, first seen right there: the
    // pose at home stops it at once (its roll differs, which only J6 would follow: free).
    const Eigen::Vector3d plate = home_plate();
    const Eigen::Vector3d velocity(-20.0, 0.0, 0.0);
    std::vector<BallState> flight;
    constexpr int kAtPlate = 200;
    for (int k = 0; k < 400; ++k) {
        flight.push_back({plate + (k - kAtPlate) * parry::sim::kFlightStep * velocity, velocity});
    }
    const IdealInterceptor ideal(cell, nullptr);
    const auto r = ideal.evaluate(flight, parry::sim::kFlightStep, kAtPlate * parry::sim::kFlightStep);
    // Home comes back from IK to ~1e-16 rad, which the jerk-limited start turns into ~1 us.
    ASSERT_TRUE(r.seen);
    EXPECT_LT(r.floor, 1e-5);
    EXPECT_GT(r.slack, -1e-5);
    EXPECT_FALSE(r.table_blockable);  // no table given
    // Seen 0.1 s before it reaches the plate, the best pose has at least that much slack.
    const auto earlier = ideal.evaluate(flight, parry::sim::kFlightStep, (kAtPlate - 100) * parry::sim::kFlightStep);
    EXPECT_TRUE(earlier.blockable);
    EXPECT_GE(earlier.slack, 0.1 - 1e-5);
}

TEST_F(IdealInterceptTest, NeverSeenOrSeenTooLateIsNotBlockable) {
    const Eigen::Vector3d plate = home_plate();
    // Aimed at the protected object's centre, well away from the plate at home: the arm must move.
    const auto flight = flight_through(plate + Eigen::Vector3d(4.0, 0.6, -0.6), cell.config.protected_object.center, 20.0);
    const IdealInterceptor ideal(cell, nullptr);
    const auto unseen = ideal.evaluate(flight, parry::sim::kFlightStep, -1.0);
    EXPECT_FALSE(unseen.seen);
    EXPECT_FALSE(unseen.blockable);
    const auto early = ideal.evaluate(flight, parry::sim::kFlightStep, 0.0);
    ASSERT_TRUE(early.seen);
    EXPECT_TRUE(early.blockable);
    EXPECT_GT(early.floor, 0.05);
    // Seen a millisecond before it enters D_i: no pose can be reached in time.
    int inner = 0;
    while (!cell.inner.contains(flight[static_cast<std::size_t>(inner)].position)) ++inner;
    const auto late = ideal.evaluate(flight, parry::sim::kFlightStep, (inner - 1) * parry::sim::kFlightStep);
    ASSERT_TRUE(late.seen);
    EXPECT_FALSE(late.blockable);
    EXPECT_LT(late.slack, 0.0);
    // The slack is the same flight measured from a later start: it shrinks by the delay.
    const auto delayed = ideal.evaluate(flight, parry::sim::kFlightStep, 0.05);
    EXPECT_NEAR(delayed.slack, early.slack - 0.05, 1e-9);
}

}  // namespace
