// The physical ceiling (tools/bench/ideal_intercept) on throws whose answer is known: a ball seen
// right at the plate at home, one never seen, one seen too late (the full-throttle reach time it
// uses is otg::fastest_reach_time, tested in online_trajectory_test.cpp); volleys, blocked in
// order from the pose the previous block left the arm in.
#include <gtest/gtest.h>

#include <cmath>

#include "../repo_file.hpp"
#include "bench/ideal_intercept.hpp"
#include "sim/launcher.hpp"
#include "sim/sim_model.hpp"

namespace {

using parry::bench::IdealInterceptor;
using parry::bench::VolleyBall;
using parry::sim::BallState;

class IdealInterceptTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
    }
    // A ball flown from `from` at `speed` straight through `through`, gravity and drag on, so that
    // it passes `through` (sampled every kFlightStep from launch).
    std::vector<BallState> flight_through(const Eigen::Vector3d& from, const Eigen::Vector3d& through,
                                          double speed) const {
        const double drag = parry::sim::drag_constant(cell.config.ball_radius, parry::sim::kBallMass);
        const double time = (through - from).norm() / speed;
        BallState launch;
        launch.position = from;
        launch.velocity = parry::sim::aim(from, through, time, drag);
        return parry::sim::ball_flight(launch, parry::sim::kFlightStep,
                                       static_cast<int>(time / parry::sim::kFlightStep) + 400, drag);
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
    const auto flight =
        flight_through(plate + Eigen::Vector3d(4.0, 0.6, -0.6), cell.config.protected_object.center, 20.0);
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

// A straight flight along -x through the plate's centre at home, at it 200 samples after launch.
std::vector<BallState> through_home_plate(const Eigen::Vector3d& plate) {
    const Eigen::Vector3d velocity(-20.0, 0.0, 0.0);
    std::vector<BallState> flight;
    for (int k = 0; k < 400; ++k) flight.push_back({plate + (k - 200) * parry::sim::kFlightStep * velocity, velocity});
    return flight;
}

TEST_F(IdealInterceptTest, AVolleyIsBlockedInOrderFromThePoseThePreviousBlockLeft) {
    constexpr double dt = parry::sim::kFlightStep;
    const IdealInterceptor ideal(cell, nullptr);
    // A: aimed at the protected object from the side: the arm must move away from home.
    const auto away =
        flight_through(home_plate() + Eigen::Vector3d(4.0, 0.6, -0.6), cell.config.protected_object.center, 20.0);
    const auto a = ideal.evaluate(away, dt, 0.0);
    ASSERT_TRUE(a.blockable);
    ASSERT_GT(a.block_at, 0.0);
    // B: through the plate at home, seen 10 ms before it gets there: alone, it needs no motion.
    const auto at_home = through_home_plate(home_plate());
    const auto b = ideal.evaluate(at_home, dt, 0.19);
    ASSERT_TRUE(b.blockable);
    // One ball alone: the same verdict as evaluate().
    const auto single = ideal.evaluate_volley({VolleyBall{away, 0.0, 0.0}}, dt);
    ASSERT_EQ(single.size(), 1u);
    EXPECT_EQ(single[0].blockable, a.blockable);
    EXPECT_DOUBLE_EQ(single[0].slack, a.slack);
    EXPECT_DOUBLE_EQ(single[0].floor, a.floor);
    // B long after A: the arm is back home by then; B is blocked as it is alone.
    const auto late = ideal.evaluate_volley({VolleyBall{away, 0.0, 0.0}, VolleyBall{at_home, 0.19, 5.0}}, dt);
    EXPECT_TRUE(late[0].blockable);
    EXPECT_TRUE(late[1].blockable);
    EXPECT_DOUBLE_EQ(late[1].slack, b.slack);
    // B seen the moment A is stopped, reaching D_i after A (so second in arrival order, though
    // first in the list): the arm is at A's pose, far from home, and cannot come back in time.
    const double seen_at_block = a.block_at - 0.19;
    const auto tight =
        ideal.evaluate_volley({VolleyBall{at_home, 0.19, seen_at_block}, VolleyBall{away, 0.0, 0.0}}, dt);
    int a_inner = 0, b_inner = 0;
    while (!cell.inner.contains(away[static_cast<std::size_t>(a_inner)].position)) ++a_inner;
    while (!cell.inner.contains(at_home[static_cast<std::size_t>(b_inner)].position)) ++b_inner;
    ASSERT_GT(seen_at_block + b_inner * dt, a_inner * dt);
    EXPECT_TRUE(tight[1].blockable);
    EXPECT_FALSE(tight[0].blockable);
    // The same flight as A again, seen when A is stopped: from A's pose it is stopped at once.
    const auto again = ideal.evaluate_volley({VolleyBall{away, 0.0, 0.0}, VolleyBall{away, 0.0, a.block_at}}, dt);
    EXPECT_TRUE(again[1].blockable);
    EXPECT_LT(again[1].floor, 1e-5);
}

}  // namespace
