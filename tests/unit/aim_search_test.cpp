// Continuous interception's aim (src/predict/aim_search, reaim_planner) on the simulated cell:
// the aim's plate stops the predicted ball (checked by forward kinematics against the path),
// its motion starts where the arm is and arrives when it says; certification refusals and
// late balls are reported; the re-aim planner sends the first motion, keeps an aim that still
// stops the ball, holds back a fit that moves the prediction beyond its uncertainty and re-aims
// when the next agrees, builds only on motions it sent; a new ball's first motion starts exactly
// from the motion under way (moving, at rest at the aim, mid-way home) and stays within the limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "../repo_file.hpp"
#include "cell/cell_setup.hpp"
#include "execute/collision_certifier.hpp"
#include "execute/safety_filter.hpp"
#include "parry/irb1600_collision.hpp"
#include "predict/reaim_planner.hpp"

namespace {

using parry::JointVector;
using parry::predict::AimDecision;
using parry::predict::AimStatus;

class AimTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
        parry::LinkPrimitive primitives[parry::kIrb1600PrimitiveCount];
        const int n = parry::irb1600_6_12_primitives(primitives);
        parry::ErrorText e;
        ASSERT_EQ(model.build(parry::collision_input_from_cell(cell.config, parry::irb1600_6_12_geometry(),
                                                               std::span<const parry::LinkPrimitive>(primitives, n)),
                              e),
                  parry::CollisionModelStatus::kOk)
            << e.c_str();
        certifier = std::make_unique<parry::execute::CollisionCertifier>(model, 1e-3, cell.limits().velocity);
        settings.shield_offset = cell.config.shield.offset;
        settings.plate_reach = 0.5 * cell.config.shield.side - cell.config.ball_radius;
        settings.home = cell.config.robot.home;
        search = std::make_unique<parry::predict::AimSearch>(parry::irb1600_6_12_geometry(), cell.limits(), settings,
                                                             certifier.get());
    }
    // A drag flight (base frame) from `from` (world) toward the protected object at `speed`.
    parry::fit::TrajectoryEstimate flight(const Eigen::Vector3d& from_world, const Eigen::Vector3d& to_world,
                                          double speed) const {
        parry::fit::TrajectoryEstimate e;
        const Eigen::Isometry3d T_base_world = cell.T_world_base.inverse();
        e.start.p = T_base_world * from_world;
        e.start.v = T_base_world.linear() * (to_world - from_world).normalized() * speed;
        e.start.v +=
            T_base_world.linear() * Eigen::Vector3d(0.0, 0.0, 0.5 * 9.81 * (to_world - from_world).norm() / speed);
        e.k = 0.0221;
        e.gravity = T_base_world.linear() * Eigen::Vector3d(0.0, 0.0, -9.81);
        e.t_ref = 0.0;
        return e;
    }
    // D_o and D_i entry times of a flight, marched at 1 ms.
    // and where it enters D_i (world).
    void domes(const parry::fit::TrajectoryEstimate& e, double& from, double& until,
               Eigen::Vector3d* at_inner = nullptr) const {
        parry::fit::BallState x = e.start;
        from = until = -1.0;
        for (int i = 0; i < 3000 && until < 0.0; ++i) {
            const Eigen::Vector3d w = cell.T_world_base * x.p;
            if (from < 0.0 && cell.outer.contains(w)) from = 0.001 * i;
            if (cell.inner.contains(w)) {
                until = 0.001 * i;
                if (at_inner != nullptr) *at_inner = w;
            }
            e.model().step(0.001, x);
        }
    }
    parry::CellSetup cell;
    parry::CollisionModel model;
    std::unique_ptr<parry::execute::CollisionCertifier> certifier;
    parry::predict::AimSettings settings;
    std::unique_ptr<parry::predict::AimSearch> search;
};

TEST_F(AimTest, TheAimsPlateStopsThePredictedBallWhenItSaysAndItsMotionIsCertified) {
    const JointVector home = cell.config.robot.home, rest = JointVector::Zero();
    const Eigen::Vector3d target = cell.config.protected_object.center;
    int found = 0;
    for (const double y : {-1.0, 0.0, 1.0}) {
        const auto e = flight(Eigen::Vector3d(8.0, y, 1.3), target, 10.0);
        double from = 0.0, until = 0.0;
        domes(e, from, until);
        ASSERT_GT(from, 0.0);
        ASSERT_GT(until, from);
        parry::predict::Aim aim;
        search->search(e, from, until, 0.01, home, rest, rest, 0.1, aim);
        ASSERT_EQ(aim.status, AimStatus::kFound) << parry::predict::aim_status_name(aim.status) << " y " << y;
        ++found;
        // The plate at the target pose stops the path, at the aim's ball time.
        const parry::predict::PlateCheck check = search->check_plate(e, from, until, aim.target);
        EXPECT_TRUE(check.stops);
        EXPECT_NEAR(check.ball_time, aim.ball_time, 0.006);  // one sample step
        EXPECT_GE(aim.slack, 0.0);
        EXPECT_NEAR(aim.arrival + aim.slack, aim.ball_time, 1e-12);
        // The motion starts at home at rest and passes the target at the arrival.
        JointVector q, qd, qdd;
        aim.motion.sample(0.0, q, qd, qdd);
        EXPECT_LT((q - home).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT(qd.cwiseAbs().maxCoeff(), 1e-9);
        aim.motion.sample(aim.arrival - aim.start_time, q, qd, qdd);
        EXPECT_LT((q - aim.target).cwiseAbs().maxCoeff(), 1e-8);
        EXPECT_EQ(certifier->certify(aim.motion), parry::execute::Certification::kCertified);
    }
    EXPECT_EQ(found, 3);
}

// A moving arrival is the approach and then the brake, played one after the other: at the seam
// the acceleration carries on, and the whole motion sampled at jittered EGM times (late replies,
// early ones after them) passes the safety filter, jerk rule included.
TEST_F(AimTest, AMovingArrivalsApproachAndBrakeJoinWithoutAJerk) {
    const JointVector home = cell.config.robot.home, rest = JointVector::Zero();
    const Eigen::Vector3d target = cell.config.protected_object.center;
    std::mt19937 rng(17);
    int moving = 0;
    double worst_seam = 0.0;
    for (double y = -1.2; y <= 1.2; y += 0.1) {
        for (double speed = 10.0; speed <= 20.0; speed += 2.0) {
            // A first aim from home; then, part of the way there, a ball from elsewhere that the
            // arm, already moving, can only reach moving (re-aims from the commanded state).
            const auto first = flight(Eigen::Vector3d(8.0, y, 1.3), target, 10.0);
            double first_from = 0.0, first_until = 0.0;
            domes(first, first_from, first_until);
            parry::predict::Aim first_aim;
            search->search(first, first_from, first_until, 0.01, home, rest, rest, 0.0, first_aim);
            if (first_aim.status != AimStatus::kFound) continue;
            const auto e = flight(Eigen::Vector3d(8.0, -y, 1.0), target, speed);
            double from = 0.0, until = 0.0;
            domes(e, from, until);
            for (double start = 0.02; start < std::min(from, first_aim.motion.duration()); start += 0.005) {
                JointVector q, qd, qdd;
                first_aim.motion.sample(start, q, qd, qdd);
                parry::predict::Aim aim;
                search->search(e, from, until, 0.01, q, qd, qdd, start, aim);
                if (aim.status != AimStatus::kFound || !aim.motion.has_brake) continue;
                ++moving;
                const parry::execute::AimMotion& m = aim.motion;
                // The approach as played up to the seam (its segments' end), and the brake after it.
                JointVector q0, v0, a0, q1, v1, a1;
                for (int j = 0; j < parry::kJointCount; ++j) m.approach.joints[j].end_state(q0[j], v0[j], a0[j]);
                m.brake.sample(0.0, q1, v1, a1);
                EXPECT_LT((q1 - q0).cwiseAbs().maxCoeff(), 1e-9);
                EXPECT_LT((v1 - v0).cwiseAbs().maxCoeff(), 1e-9);
                worst_seam = std::max(worst_seam, (a1 - a0).cwiseAbs().maxCoeff());
                EXPECT_LT((a1 - a0).cwiseAbs().maxCoeff(), 1e-9) << "the acceleration jumps at the seam";
                // From the seam's neighbourhood on, as the control thread plays it: the filter
                // starts at rest at a cycle before the seam would be unfair, so it follows the
                // whole motion from its start state, played from home by the first aim.
                parry::execute::SafetyFilter filter(cell.limits());
                ASSERT_EQ(filter.reset(home), parry::execute::SafetyInit::kOk);
                double t = 0.0, last = 0.0;
                for (int k = 0; t < start + m.duration() + 0.02; ++k) {
                    const double late = std::uniform_real_distribution<double>(0.0, 0.003)(rng);
                    t += k % 5 == 3 ? 0.004 + late : k % 5 == 4 ? 0.004 - late : 0.004;
                    parry::execute::Setpoint in, out;
                    JointVector acceleration;
                    if (t < start)
                        first_aim.motion.sample(t, in.position, in.velocity, acceleration);
                    else
                        m.sample(t - start, in.position, in.velocity, acceleration);
                    const parry::execute::SafetyFault fault = filter.filter(in, t, std::max(t - last, 0.004), out);
                    last = t;
                    ASSERT_TRUE(fault.ok())
                        << parry::execute::safety_rule_name(fault.rule) << " joint " << fault.joint << " at "
                        << t - start << " s of " << m.duration() << " (brake from " << m.approach.duration << " s)";
                }
            }
        }
    }
    std::printf("moving arrivals checked: %d, largest acceleration step at the seam %.3g rad/s^2\n", moving,
                worst_seam);
    EXPECT_GT(moving, 5);  // the re-aims did ask for moving arrivals
}

TEST_F(AimTest, RefusalsAndLateBallsAreReported) {
    const JointVector home = cell.config.robot.home, rest = JointVector::Zero();
    const auto e = flight(Eigen::Vector3d(8.0, 0.5, 1.3), cell.config.protected_object.center, 10.0);
    double from = 0.0, until = 0.0;
    domes(e, from, until);
    class Never final : public parry::execute::MotionCertifier {
    public:
        parry::execute::Certification certify(const parry::execute::AimMotion&) const override {
            return parry::execute::Certification::kColliding;
        }
        bool pose_clear(const JointVector&) const override { return true; }
    } never;
    const parry::predict::AimSearch refusing(parry::irb1600_6_12_geometry(), cell.limits(), settings, &never);
    parry::predict::Aim aim;
    refusing.search(e, from, until, 0.01, home, rest, rest, 0.1, aim);
    EXPECT_EQ(aim.status, AimStatus::kNotCertified);
    EXPECT_EQ(aim.refused, parry::predict::AimSearch::kCertifyAttempts);
    // Starting as the ball enters D_o: found, but too late.
    search->search(e, from, until, 0.01, home, rest, rest, from, aim);
    ASSERT_EQ(aim.status, AimStatus::kFound);
    EXPECT_LT(aim.slack, 0.0);
    // Starting after it: no window.
    search->search(e, from, until, 0.01, home, rest, rest, until + 0.01, aim);
    EXPECT_EQ(aim.status, AimStatus::kNoWindow);
}

TEST_F(AimTest, ThePlannerSendsTheFirstMotionKeepsAGoodAimAndReaimsOnAgreement) {
    const JointVector home = cell.config.robot.home;
    parry::predict::ReaimPlanner planner(*search, home, cell.config.perception.reaim_threshold);
    parry::predict::AimUpdate update;
    const parry::predict::TableCandidate none;
    const Eigen::Vector3d target = cell.config.protected_object.center;
    const auto e = flight(Eigen::Vector3d(8.0, 0.0, 1.3), target, 10.0);
    double from = 0.0, until = 0.0;
    Eigen::Vector3d at = Eigen::Vector3d::Zero(), at2 = Eigen::Vector3d::Zero();
    domes(e, from, until, &at);
    ASSERT_EQ(planner.on_fit(e, from, until, at, 0.01, 1, 0, 0.1, none, update), AimDecision::kFirst);
    EXPECT_EQ(update.base, 0u);
    const std::uint32_t first = update.serial;
    const parry::predict::AimUpdate first_update = update;
    // The same prediction again, from the motion the control thread took: kept.
    EXPECT_EQ(planner.on_fit(e, from, until, at, 0.01, 1, first, 0.15, none, update), AimDecision::kKeep);
    // A motion it never sent: not built on.
    EXPECT_EQ(planner.on_fit(e, from, until, at, 0.01, 1, first + 100, 0.15, none, update), AimDecision::kUnknownBase);
    // The ball now flies 0.3 m to the side: the first fit that says so is held back, the next re-aims.
    const auto moved = flight(Eigen::Vector3d(8.0, 0.0, 1.3), target + Eigen::Vector3d(0.0, 0.3, 0.0), 10.0);
    double from2 = 0.0, until2 = 0.0;
    domes(moved, from2, until2, &at2);
    ASSERT_GT(until2, from2);
    EXPECT_EQ(planner.on_fit(moved, from2, until2, at2, 0.01, 1, first, 0.2, none, update), AimDecision::kOutlier);
    ASSERT_EQ(planner.on_fit(moved, from2, until2, at2, 0.01, 1, first, 0.21, none, update), AimDecision::kReaim);
    EXPECT_EQ(update.base, first);
    EXPECT_GT(update.serial, first);
    EXPECT_GE(update.slack, 0.0);
    // The re-aim starts from the state of the first motion at its switch time.
    JointVector q, qd, qdd, q1, qd1, qdd1;
    update.motion.sample(0.0, q, qd, qdd);
    first_update.motion.sample(0.21 - first_update.switch_time, q1, qd1, qdd1);
    EXPECT_LT((q - q1).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((qd - qd1).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((qdd - qdd1).cwiseAbs().maxCoeff(), 1e-9);
    planner.reset();
    EXPECT_EQ(planner.on_fit(moved, from2, until2, at2, 0.01, 1, first, 0.22, none, update), AimDecision::kUnknownBase);
}

TEST_F(AimTest, TheTablesTrajectoryIsTheFirstMotionWhenItArrivesWithMoreSlack) {
    const JointVector home = cell.config.robot.home;
    parry::predict::ReaimPlanner planner(*search, home, cell.config.perception.reaim_threshold);
    const auto e = flight(Eigen::Vector3d(8.0, 0.0, 1.3), cell.config.protected_object.center, 10.0);
    double from = 0.0, until = 0.0;
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    domes(e, from, until, &at);
    // A table trajectory from home that holds its pose from 10 ms on (it stays at home).
    parry::table::ControlPoint points[4];
    for (parry::table::ControlPoint& p : points)
        for (int j = 0; j < 6; ++j) p.q[j] = home[j];
    parry::table::TrajectoryRecord record{};
    record.control_point_count = 4;
    record.degree = 3;
    record.duration = 0.5;
    record.block_time = 0.01;
    for (int j = 0; j < 6; ++j) record.goal[j] = home[j];
    parry::predict::AimUpdate update;
    const parry::predict::TableCandidate table{&record, points, until - 0.01};
    ASSERT_EQ(planner.on_fit(e, from, until, at, 0.01, 1, 0, 0.1, table, update), AimDecision::kFirst);
    EXPECT_TRUE(update.motion.from_table);
    EXPECT_NEAR(update.slack, until - 0.01 - (0.1 + 0.01), 1e-12);
    JointVector q, qd, qdd;
    update.motion.sample(0.2, q, qd, qdd);
    EXPECT_LT((q - home).cwiseAbs().maxCoeff(), 1e-12);
    // Too slow a table trajectory loses to the generated aim.
    record.block_time = 5.0;
    parry::predict::ReaimPlanner fresh(*search, home, cell.config.perception.reaim_threshold);
    ASSERT_EQ(fresh.on_fit(e, from, until, at, 0.01, 1, 0, 0.1, table, update), AimDecision::kFirst);
    EXPECT_FALSE(update.motion.from_table);
}

// A new ball's first motion, from the state the arm will be in at its switch: the previous ball's
// aim still moving, the arm at rest at that aim (HOLD), and the way home the control thread started
// (published to the planner), mid-way. Position, velocity and acceleration carry on exactly; the new
// motion stays inside the joint limits; eq. (1) holds from that state (slack >= 0, and a ball seen
// too late for it is kTooLate); the ball's next fit is its own re-aim or keep, not a new ball.
TEST_F(AimTest, ANewBallsFirstMotionStartsFromTheMotionUnderWay) {
    const JointVector home = cell.config.robot.home;
    const parry::JointLimits limits = cell.limits();
    const parry::predict::TableCandidate none;
    const Eigen::Vector3d target = cell.config.protected_object.center;
    const auto first_ball = flight(Eigen::Vector3d(8.0, 0.0, 1.3), target, 10.0);
    double from1 = 0.0, until1 = 0.0;
    Eigen::Vector3d at1 = Eigen::Vector3d::Zero();
    domes(first_ball, from1, until1, &at1);
    // The second ball comes from another side, seen `seen` s into the first one's flight.
    auto second_ball = [&](double seen, double& from, double& until, Eigen::Vector3d& at) {
        auto e = flight(Eigen::Vector3d(6.0, -5.0, 1.3), target, 10.0);
        domes(e, from, until, &at);
        e.t_ref = seen;
        from += seen;
        until += seen;
        return e;
    };
    auto continuous = [](const parry::execute::AimMotion& before, double t_before,
                         const parry::execute::AimMotion& after) {
        JointVector q0, qd0, qdd0, q1, qd1, qdd1;
        before.sample(t_before, q0, qd0, qdd0);
        after.sample(0.0, q1, qd1, qdd1);
        EXPECT_LT((q1 - q0).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((qd1 - qd0).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LT((qdd1 - qdd0).cwiseAbs().maxCoeff(), 1e-9);
    };
    auto within_limits = [&](const parry::execute::AimMotion& m) {
        for (double t = 0.0; t <= m.duration() + 1e-9; t += 0.001) {
            JointVector q, qd, qdd;
            m.sample(t, q, qd, qdd);
            for (int j = 0; j < 6; ++j) {
                EXPECT_GE(q[j], limits.lower[j] - 1e-9) << "joint " << j + 1 << " at " << t;
                EXPECT_LE(q[j], limits.upper[j] + 1e-9) << "joint " << j + 1 << " at " << t;
                EXPECT_LE(std::abs(qd[j]), limits.velocity[j] * (1 + 1e-6)) << "joint " << j + 1 << " at " << t;
                EXPECT_LE(std::abs(qdd[j]), limits.acceleration[j] * (1 + 1e-6)) << "joint " << j + 1 << " at " << t;
            }
        }
    };
    enum class From { kMoving, kAtRest, kWayHome };
    for (const From from_state : {From::kMoving, From::kAtRest, From::kWayHome}) {
        const char* name = from_state == From::kMoving   ? "moving"
                           : from_state == From::kAtRest ? "at rest"
                                                         : "way home";
        parry::predict::ReaimPlanner planner(*search, home, cell.config.perception.reaim_threshold);
        parry::predict::AimUpdate first, next;
        ASSERT_EQ(planner.on_fit(first_ball, from1, until1, at1, 0.01, 1, 0, 0.1, none, first), AimDecision::kFirst);
        ASSERT_GT(first.motion.arrival(), 0.05);
        std::uint32_t taken = first.serial;
        const parry::execute::AimMotion* under_way = &first.motion;
        double under_way_start = first.switch_time;
        double switch_time = first.switch_time + 0.5 * first.motion.arrival();
        parry::predict::ControlMotion way_home;
        if (from_state == From::kAtRest) switch_time = first.switch_time + first.motion.duration() + 0.2;
        if (from_state == From::kWayHome) {
            way_home.serial = 0x80000001u;
            way_home.start_time = first.switch_time + first.motion.duration() + 0.5;
            ASSERT_EQ(parry::otg::plan(first.motion.end(), JointVector::Zero(), JointVector::Zero(), home,
                                       JointVector::Zero(), limits, way_home.motion.approach),
                      parry::otg::OtgResult::kOk);
            // Not published yet: not built on.
            double f = 0.0, u = 0.0;
            Eigen::Vector3d a = Eigen::Vector3d::Zero();
            const auto e = second_ball(way_home.start_time, f, u, a);
            EXPECT_EQ(planner.on_fit(e, f, u, a, 0.01, 2, way_home.serial, way_home.start_time + 0.05, none, next),
                      AimDecision::kUnknownBase);
            planner.add_motion(way_home);
            taken = way_home.serial;
            under_way = &way_home.motion;
            under_way_start = way_home.start_time;
            switch_time = way_home.start_time + 0.5 * way_home.motion.duration();
        }
        double from2 = 0.0, until2 = 0.0;
        Eigen::Vector3d at2 = Eigen::Vector3d::Zero();
        const auto e2 = second_ball(switch_time - 0.02, from2, until2, at2);
        ASSERT_EQ(planner.on_fit(e2, from2, until2, at2, 0.01, 2, taken, switch_time, none, next),
                  AimDecision::kNextBall)
            << name;
        EXPECT_EQ(next.base, taken) << name;
        EXPECT_EQ(next.ball, 2u);
        EXPECT_TRUE(next.new_ball);
        EXPECT_GT(next.serial, first.serial);
        EXPECT_FALSE(next.motion.from_table);
        EXPECT_GE(next.slack, 0.0) << name;
        EXPECT_NEAR(next.slack, next.ball_time - (switch_time + next.motion.arrival()), 1e-9) << name;
        {
            SCOPED_TRACE(name);
            continuous(*under_way, switch_time - under_way_start, next.motion);
            within_limits(next.motion);
        }
        JointVector q, qd, qdd;
        under_way->sample(switch_time - under_way_start, q, qd, qdd);
        if (from_state == From::kAtRest) {
            EXPECT_LT((q - first.motion.end()).cwiseAbs().maxCoeff(), 1e-12);
            EXPECT_EQ(qd.norm(), 0.0);
        } else {
            EXPECT_GT(qd.norm(), 0.1) << name << ": the arm is moving at the switch";
        }
        // The second ball's next fit builds on its own aim: kept (the same prediction).
        EXPECT_EQ(planner.on_fit(e2, from2, until2, at2, 0.01, 2, next.serial, switch_time + 0.01, none, first),
                  AimDecision::kKeep)
            << name;
    }
    // Seen too late for the arm at the first ball's aim: eq. (1) fails from that state.
    parry::predict::ReaimPlanner planner(*search, home, cell.config.perception.reaim_threshold);
    parry::predict::AimUpdate first, next;
    ASSERT_EQ(planner.on_fit(first_ball, from1, until1, at1, 0.01, 1, 0, 0.1, none, first), AimDecision::kFirst);
    double from2 = 0.0, until2 = 0.0;
    Eigen::Vector3d at2 = Eigen::Vector3d::Zero();
    const double seen = first.switch_time + first.motion.duration() + 0.2;
    const auto e2 = second_ball(seen, from2, until2, at2);
    const double late = until2 - 0.06;
    EXPECT_EQ(planner.on_fit(e2, from2, until2, at2, 0.01, 2, first.serial, late, none, next), AimDecision::kTooLate);
}

}  // namespace
