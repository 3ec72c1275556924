// The physical simulated ball (tools/sim/ball_contact, sim_cell's physical ball, adjudicator's
// kPhysical rule) against MuJoCo as the peer: its free flight against the RK4 drag flight, its
// bounce off the floor against e^2 h, its impulse on a held shield against m (1 + e) v, the
// referee's rules, and glancing, missing and far balls thrown at the shield held at home.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "../sim_cell_fixture.hpp"
#include "parry/kinematics.hpp"
#include "sim/ball_contact.hpp"
#include "sim/joint_reference.hpp"
#include "sim/sim_cell.hpp"

namespace {

using namespace parry;
using parry::sim::Outcome;

// ---- the contact law

// Brute force: the clamped spring-dashpot integrated finely from contact to release.
double integrated_restitution(double zeta) {
    const double w = 1.0, dt = 1e-6;
    double r = 0.0, v = 1.0;  // penetration and its rate, into the surface
    for (int i = 0; i < 100000000; ++i) {
        const double a = -w * w * r - 2.0 * zeta * w * v;
        if (i > 0 && w * w * r + 2.0 * zeta * w * v <= 0.0) break;  // the force would pull: released
        v += a * dt;
        r += v * dt;
    }
    return -v;
}

TEST(BallContact, RestitutionOfTheClampedLawMatchesItsIntegration) {
    for (const double zeta : {0.02, 0.1, 0.3, 0.6, 0.9}) {
        EXPECT_NEAR(sim::spring_dashpot_restitution(zeta), integrated_restitution(zeta), 1e-4) << zeta;
    }
    EXPECT_DOUBLE_EQ(sim::spring_dashpot_restitution(0.0), 1.0);
}

TEST(BallContact, DampingRatioInvertsTheRestitution) {
    for (const double e : {0.2, 0.35, 0.5, 0.7, 0.9, 1.0}) {
        EXPECT_NEAR(sim::spring_dashpot_restitution(sim::damping_ratio_for(e)), e, 1e-9) << e;
    }
    const sim::BallContactLaw law = sim::ball_contact_law(0.7);
    EXPECT_NEAR(std::sqrt(law.stiffness), std::numbers::pi / sim::kBallContactTime, 1e-9);
    EXPECT_NEAR(law.damping, 2.0 * sim::damping_ratio_for(0.7) * std::sqrt(law.stiffness), 1e-9);
}

// ---- the referee's physical rule

DomeConfig domes() {
    DomeConfig d;
    d.center = Eigen::Vector3d(0.0, 0.0, 1.0);
    d.inner_half = Eigen::Vector3d(0.3, 0.3, 0.3);
    d.outer_half = Eigen::Vector3d(1.0, 1.0, 1.0);
    return d;
}

sim::BallStep at(double t, double x, double speed, bool shield = false, bool arm = false) {
    return sim::BallStep{t, Eigen::Vector3d(x, 0.0, 1.0), speed, shield, arm};
}

TEST(PhysicalReferee, ATouchedBallThatLeavesTheOuterDomeIsBlockedWhenItLeaves) {
    sim::Adjudicator a(domes(), sim::RefereeRule::kPhysical);
    EXPECT_EQ(a.step(at(0.0, 3.0, 10.0)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.1, 0.8, 10.0)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.2, 0.5, 10.0, true)), Outcome::kPending);  // touched, still in D_o
    EXPECT_TRUE(a.shield_touched());
    EXPECT_DOUBLE_EQ(a.shield_touched_at(), 0.2);
    EXPECT_EQ(a.step(at(0.3, 0.9, 6.0)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.4, 1.2, 6.0)), Outcome::kBlocked);
    EXPECT_DOUBLE_EQ(a.decided_at(), 0.4);
}

TEST(PhysicalReferee, ATouchedBallThatStillEntersTheInnerDomeIsDeflectedButHit) {
    sim::Adjudicator a(domes(), sim::RefereeRule::kPhysical);
    (void)a.step(at(0.0, 0.8, 10.0));
    EXPECT_EQ(a.step(at(0.1, 0.5, 9.0, true)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.2, 0.29, 8.0)), Outcome::kDeflectedHit);
    // Entering D_i in the step of the first touch: touched before it was in.
    a.reset();
    EXPECT_EQ(a.step(at(0.1, 0.29, 8.0, true)), Outcome::kDeflectedHit);
    // Untouched (an arm link's touch is no shield touch): a hit.
    a.reset();
    EXPECT_EQ(a.step(at(0.1, 0.5, 8.0, false, true)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.2, 0.29, 8.0)), Outcome::kHit);
    EXPECT_TRUE(a.arm_touched());
}

TEST(PhysicalReferee, ATouchedBallAtRestOrPastTheTimeoutIsBlockedAnUntouchedOneStaysPending) {
    sim::Adjudicator a(domes(), sim::RefereeRule::kPhysical);
    (void)a.step(at(0.0, 0.5, 5.0, true));
    EXPECT_EQ(a.step(at(0.1, 0.6, 0.5 * sim::kRestSpeed)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.1 + 0.5 * sim::kRestTime, 0.6, 0.5 * sim::kRestSpeed)), Outcome::kPending);
    EXPECT_EQ(a.step(at(0.1 + sim::kRestTime, 0.6, 0.5 * sim::kRestSpeed)), Outcome::kBlocked);
    // A ball that keeps moving inside D_o (rolling): the time-out.
    a.reset();
    (void)a.step(at(0.0, 0.5, 5.0, false, true));
    EXPECT_EQ(a.step(at(0.9 * sim::kBlockTimeout, 0.6, 1.0)), Outcome::kPending);
    EXPECT_EQ(a.step(at(sim::kBlockTimeout, 0.6, 1.0)), Outcome::kBlocked);
    // Never touched by the arm, never in D_i: off the floor, at rest, out of D_o, long after: pending.
    a.reset();
    sim::BallStep floor = at(0.0, 0.5, 5.0);
    floor.touches_static = true;
    EXPECT_EQ(a.step(floor), Outcome::kPending);
    for (double t = 0.1; t < 3.0; t += 0.1) EXPECT_EQ(a.step(at(t, 0.5 + t, t < 1.0 ? 5.0 : 0.0)), Outcome::kPending);
    EXPECT_TRUE(a.static_touched());
    EXPECT_FALSE(a.arm_touched());
}

// ---- the ball in MuJoCo

using SimBallTest = parry::testing::SimCellFixture;
using parry::testing::HoldHome;

// The sensor holding the arm at home, one EGM cycle at a time.
TEST_F(SimBallTest, FreeFlightAgreesWithTheDragFlight) {
    auto model = load();
    sim::SimCell world(cell, *model, motion);
    const HoldHome hold(cell.config.robot.home);
    sim::Throw t;
    // Far behind the robot, well above the floor for the whole second.
    t.launch.position = Eigen::Vector3d(-4.0, 3.0, 3.0);
    t.launch.velocity = Eigen::Vector3d(-12.0, 4.0, 6.0);
    world.launch(t);
    const double drag = sim::drag_constant(cell.config.ball_radius, sim::kBallMass);
    const int steps = static_cast<int>(std::lround(1.0 / sim::kPhysicsStep));
    const sim::BallState rk4 = sim::ball_flight(t.launch, sim::kPhysicsStep, steps, drag).back();
    while (world.time() < 1.0 - 1e-9) hold.cycle(world);
    // MuJoCo's semi-implicit Euler step lags the exact flight by about (dt/2) |v(T) - v(0)| in
    // position and, the drag taken at the step's start, by about (dt/2) |a(T) - a(0)| in
    // velocity: within twice those.
    const double dt = sim::kPhysicsStep;
    const double position_bound = dt * (rk4.velocity - t.launch.velocity).norm();
    const double velocity_bound =
        dt * (sim::ball_acceleration(rk4.velocity, drag) - sim::ball_acceleration(t.launch.velocity, drag)).norm();
    EXPECT_LT((world.ball().position - rk4.position).norm(), position_bound) << position_bound;
    EXPECT_LT((world.ball().velocity - rk4.velocity).norm(), velocity_bound) << velocity_bound;
    EXPECT_EQ(world.adjudicator().outcome(), Outcome::kPending);
}

// The apex after one bounce off the floor of a ball dropped from `height` (its bottom above the
// floor), by the drag flight (RK4) down, e times the speed up, the drag flight up.
double expected_apex(double height, double restitution, double drag) {
    sim::BallState s;
    s.position = Eigen::Vector3d(0.0, 0.0, height);
    const double dt = 1e-5;
    while (s.position.z() > 0.0) s = sim::ball_step(s, dt, drag);
    s.velocity = -restitution * s.velocity;
    s.position.z() = 0.0;
    while (s.velocity.z() > 0.0) s = sim::ball_step(s, dt, drag);
    return s.position.z();
}

TEST_F(SimBallTest, ADroppedBallReboundsToRestitutionSquaredTimesItsHeight) {
    const double height = 1.0;  // m, the ball's bottom above the floor
    const double r = cell.config.ball_radius;
    for (const double e : {0.5, 0.7, 0.9}) {
        cell.config.ball_contact.restitution = e;
        auto model = load();
        sim::SimCell world(cell, *model, motion);
        const HoldHome hold(cell.config.robot.home);
        sim::Throw t;
        t.launch.position = Eigen::Vector3d(-3.0, 3.0, r + height);
        world.launch(t);
        bool bounced = false;
        double apex = 0.0;
        for (int i = 0; i < 500; ++i) {
            hold.cycle(world);
            const sim::BallState& b = world.ball();
            if (!bounced && b.velocity.z() > 0.0) bounced = true;
            if (bounced) apex = std::max(apex, b.position.z() - r);
            if (bounced && b.velocity.z() < 0.0) break;
        }
        ASSERT_TRUE(bounced) << e;
        const double drag = sim::drag_constant(r, sim::kBallMass);
        // e^2 h without drag; the drag takes about 4 % off the 1 m drop and the climb.
        const double want = expected_apex(height, e, drag);
        EXPECT_LT(want, e * e * height);
        EXPECT_NEAR(apex / want, 1.0, 0.02) << "e " << e << ": apex " << apex << " m, want " << want;
        EXPECT_EQ(world.adjudicator().outcome(), Outcome::kPending);  // the floor is no block
    }
}

TEST_F(SimBallTest, ABallThrownSquareAtTheHeldShieldComesBackWithImpulseMOnePlusEV) {
    auto model = load();
    sim::SimCell world(cell, *model, motion);
    const HoldHome hold(cell.config.robot.home);
    const Eigen::Isometry3d T_home = cell.T_world_base * forward_tool0(cell.geometry(), cell.config.robot.home);
    const Eigen::Vector3d normal = T_home.linear().col(2);  // the plate's front face looks along tool0 z
    const Eigen::Vector3d face = T_home * Eigen::Vector3d(0.0, 0.0, cell.config.shield.offset);
    const Eigen::Vector3d contact = face + cell.config.ball_radius * normal;
    const double drag = sim::drag_constant(cell.config.ball_radius, sim::kBallMass);
    sim::Throw t;
    t.launch.position = face + 1.5 * normal;
    t.flight_time = 0.1;
    t.launch.velocity = sim::aim(t.launch.position, contact, t.flight_time, drag);
    world.launch(t);
    for (int i = 0; i < 250 && world.adjudicator().outcome() == Outcome::kPending; ++i) hold.cycle(world);
    EXPECT_EQ(world.adjudicator().outcome(), Outcome::kBlocked);
    const sim::BallImpact& impact = world.impact();
    ASSERT_TRUE(impact.rebounded);
    const double e = cell.config.ball_contact.restitution;
    const double v_in = -impact.incoming.dot(normal);
    ASSERT_GT(v_in, 10.0);
    // The impulse pushes the plate back along -normal; the shield, held by a servo of finite
    // stiffness on an arm of some kilograms of effective mass, recoils a little (the ball's mass
    // over the arm's reduced mass, about 1-2 %): within 5 %.
    EXPECT_NEAR(-impact.shield_impulse.dot(normal) / (sim::kBallMass * (1.0 + e) * v_in), 1.0, 0.05);
    EXPECT_LT((impact.shield_impulse + impact.shield_impulse.dot(normal) * -normal).norm(),
              0.1 * impact.shield_impulse.norm());  // nearly all normal
    EXPECT_GT(impact.rebound_direction().dot(normal), 0.98);
    EXPECT_GT(impact.rebound_angle(), 0.9 * std::numbers::pi);
    EXPECT_GT(impact.peak_torque.head<3>().maxCoeff(), 1.0);
}

Outcome throw_at(sim::SimCell& world, const CellSetup& cell, const Eigen::Vector3d& target,
                 bool* touched_shield = nullptr) {
    sim::Throw t;
    t.launch.position = Eigen::Vector3d(6.0, target.y(), target.z() + 0.5);
    t.flight_time = 0.5;
    t.launch.velocity =
        sim::aim(t.launch.position, target, t.flight_time, sim::drag_constant(cell.config.ball_radius, sim::kBallMass));
    const HoldHome hold(cell.config.robot.home);
    world.launch(t);
    for (int i = 0; i < 300 && world.adjudicator().outcome() == Outcome::kPending; ++i) hold.cycle(world);
    if (touched_shield != nullptr) *touched_shield = world.adjudicator().shield_touched();
    world.park_ball();
    return world.adjudicator().outcome();
}

TEST_F(SimBallTest, GlancingBallsAreDeflectedButHitMissingOnesHitFarOnesStayPending) {
    auto model = load();
    sim::SimCell world(cell, *model, motion);
    const Eigen::Vector3d centre =
        (cell.T_world_base * forward_tool0(cell.geometry(), cell.config.robot.home)).translation();
    bool touched = false;
    // Through the plate's centre at the protected object behind it: back off the shield.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, centre.y(), centre.z()), &touched), Outcome::kBlocked);
    EXPECT_TRUE(touched);
    // 2 cm over the plate's edge (0.15 + ball radius 0.05 - 0.02): the edge throws it sideways,
    // more than a radian, out of D_o past D_i: blocked.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, centre.y() - 0.18, centre.z()), &touched), Outcome::kBlocked);
    EXPECT_TRUE(touched);
    EXPECT_GT(world.impact().rebound_angle(), 1.0);
    // 5 mm over it: it grazes the edge and flies on into D_i.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, centre.y() - 0.195, centre.z()), &touched),
              Outcome::kDeflectedHit);
    EXPECT_TRUE(touched);
    EXPECT_TRUE(world.impact().rebounded);
    EXPECT_LT(world.impact().rebound_angle(), 0.5);  // on, not back
    // 2 cm past the edge: untouched, a hit.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, centre.y() - 0.22, centre.z()), &touched), Outcome::kHit);
    EXPECT_FALSE(touched);
    // Low on the side, far from the shield and the arm: a hit.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, -0.3, 0.65), &touched), Outcome::kHit);
    EXPECT_FALSE(touched);
    // At the pole beside the shield: it bounces off the pole, pending, the pole's touch recorded.
    const Obstacle& pole = cell.config.obstacles[0];
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, pole.center.y(), centre.z()), &touched), Outcome::kPending);
    EXPECT_FALSE(touched);
    EXPECT_TRUE(world.adjudicator().static_touched());
    EXPECT_FALSE(world.adjudicator().arm_touched());
    // High over both domes: never near anything, pending.
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, 0.0, 3.5), &touched), Outcome::kPending);
    EXPECT_FALSE(touched);
    EXPECT_TRUE(world.impact().shield_impulse.isZero());
}

}  // namespace
