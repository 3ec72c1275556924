// The launcher of the simulated cell (tools/sim/launcher, ball_flight): the drag flight against an
// independent fine-step integrator, aiming, the protocols' distributions, and dome crossings
// checked again with the dome grids the firmware uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../repo_file.hpp"
#include "parry/dome.hpp"
#include "sim/launcher.hpp"
#include "sim/sim_model.hpp"

namespace {

using parry::sim::BallState;
using parry::sim::Launcher;
using parry::sim::Protocol;

// Semi-implicit Euler at 1 us (by default): a different method and step from the simulator's
// RK4 at 1 ms.
void fine_advance(Eigen::Vector3d& p, Eigen::Vector3d& v, double duration, double k, double dt = 1e-6) {
    const long steps = std::lround(duration / dt);
    for (long i = 0; i < steps; ++i) {
        const Eigen::Vector3d a = Eigen::Vector3d(0.0, 0.0, -9.81) - k * v.norm() * v;
        v += a * dt;
        p += v * dt;
    }
}
Eigen::Vector3d fine_flight_end(Eigen::Vector3d p, Eigen::Vector3d v, double duration, double k) {
    fine_advance(p, v, duration, k);
    return p;
}

class LauncherTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
    }
    parry::CellSetup cell;
};

TEST(BallFlight, DragConstantIsThePapersBall) { EXPECT_NEAR(parry::sim::drag_constant(0.05, 0.1), 0.0221, 0.00005); }

TEST(BallFlight, Rk4FlightMatchesAFineStepIntegratorAndDragMatters) {
    const double k = parry::sim::drag_constant(0.05, 0.1);
    const BallState start{Eigen::Vector3d(8.0, 1.0, 1.5), Eigen::Vector3d(-15.0, -2.0, 4.0)};
    const std::vector<BallState> flight = parry::sim::ball_flight(start, 0.001, 900, k);
    const Eigen::Vector3d fine = fine_flight_end(start.position, start.velocity, 0.9, k);
    EXPECT_LT((flight.back().position - fine).norm(), 2e-5);
    // Without drag the ball would be more than 0.1 m further along.
    const Eigen::Vector3d drag_free = fine_flight_end(start.position, start.velocity, 0.9, 0.0);
    EXPECT_GT((drag_free - fine).norm(), 0.1);
}

TEST(BallFlight, AimReachesTheTargetUnderDrag) {
    const double k = parry::sim::drag_constant(0.05, 0.1);
    const Eigen::Vector3d from(10.0, -3.0, 1.2);
    const Eigen::Vector3d target(0.2, 0.1, 1.1);
    const Eigen::Vector3d v = parry::sim::aim(from, target, 0.8, k);
    EXPECT_LT((fine_flight_end(from, v, 0.8, k) - target).norm(), 2e-5);
}

TEST_F(LauncherTest, SimProtocolSpansItsRangesAndEveryThrowCrossesBothDomes) {
    const auto d = parry::sim::protocol_distribution(Protocol::kSim);
    Launcher launcher(cell.config, d, 7);
    double dmin = 1e9, dmax = 0.0, tmin = 1e9, tmax = 0.0;
    const parry::DomeGrid& outer = cell.outer;
    const parry::DomeGrid& inner = cell.inner;
    for (int i = 0; i < 200; ++i) {
        const parry::sim::Throw t = launcher.next();
        EXPECT_EQ(t.index, i);
        dmin = std::min(dmin, t.distance);
        dmax = std::max(dmax, t.distance);
        tmin = std::min(tmin, t.flight_time);
        tmax = std::max(tmax, t.flight_time);
        ASSERT_TRUE(t.crossing.crosses_both);
        // Independently: sampled every 0.1 ms with the fine integrator, the ball is outside D_o at
        // launch, inside D_o before D_i, and enters each through a face that is cut.
        EXPECT_FALSE(outer.contains(t.launch.position));
        Eigen::Vector3d p = t.launch.position, v = t.launch.velocity;
        double t_outer = -1.0, t_inner = -1.0;
        for (int s = 1; s * 1e-4 <= t.flight_time + 1e-9 && t_inner < 0.0; ++s) {
            const Eigen::Vector3d before = p;
            fine_advance(p, v, 1e-4, launcher.drag(), 1e-5);
            if (t_outer < 0.0 && outer.contains(p)) {
                t_outer = s * 1e-4;
                bool cut = false;
                for (int f = 0; f < parry::kFaceCount; ++f) {
                    const int a = parry::face_axis(f);
                    const double plane = outer.center[a] + parry::face_sign(f) * outer.half[a];
                    if ((before[a] - plane) * parry::face_sign(f) > 0.0 && outer.face_is_cut(f)) cut = true;
                }
                EXPECT_TRUE(cut) << "throw " << i;
            }
            if (inner.contains(p)) t_inner = s * 1e-4;
        }
        EXPECT_GT(t_outer, 0.0) << "throw " << i;
        EXPECT_GT(t_inner, t_outer) << "throw " << i;
        EXPECT_NEAR(t_inner, t.crossing.inner_time, 0.002) << "throw " << i;
    }
    EXPECT_GE(dmin, d.distance_min);
    EXPECT_LE(dmax, d.distance_max);
    EXPECT_LT(dmin, d.distance_min + 0.5);
    EXPECT_GT(dmax, d.distance_max - 0.5);
    EXPECT_GE(tmin, d.flight_time_min - 0.0005);
    EXPECT_LE(tmax, d.flight_time_max + 0.0005);
}

TEST_F(LauncherTest, HardwareProtocolIs6To8MetresAndAbout350Ms) {
    Launcher launcher(cell.config, parry::sim::protocol_distribution(Protocol::kHardware), 3);
    double sum = 0.0;
    for (int i = 0; i < 200; ++i) {
        const parry::sim::Throw t = launcher.next();
        EXPECT_GE(t.distance, 6.0);
        EXPECT_LE(t.distance, 8.0);
        EXPECT_GE(t.flight_time, 0.2995);
        EXPECT_LE(t.flight_time, 0.4005);
        sum += t.flight_time;
    }
    EXPECT_NEAR(sum / 200.0, 0.35, 0.01);
}

TEST_F(LauncherTest, SameSeedSameThrowsOtherSeedOthers) {
    const auto d = parry::sim::protocol_distribution(Protocol::kSim);
    Launcher a(cell.config, d, 42), b(cell.config, d, 42), c(cell.config, d, 43);
    for (int i = 0; i < 20; ++i) {
        const auto ta = a.next(), tb = b.next(), tc = c.next();
        EXPECT_EQ(ta.launch.position, tb.launch.position);
        EXPECT_EQ(ta.launch.velocity, tb.launch.velocity);
        EXPECT_NE(ta.launch.position, tc.launch.position);
    }
}

}  // namespace
