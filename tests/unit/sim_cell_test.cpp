// The simulated cell's world (tools/sim/sim_cell, adjudicator, sim_runner with the scripted
// sensor): the referee's rules, MuJoCo's contacts against the project's own collision model,
// kinematic balls thrown at a shield held at home, and lock-step determinism of both arm models
// (the physical one, with its physical ball, with and without a supervision stop).
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "../repo_file.hpp"
#include "parry/kinematics.hpp"
#include "sim/scripted_sensor.hpp"
#include "sim/sim_runner.hpp"

namespace {

using namespace parry;
using parry::sim::Outcome;

class SimCellTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
        model = sim::SimModel::load(cell, error);
        ASSERT_NE(model, nullptr) << error;
        motion.velocity_limit = cell.limits().velocity;
    }
    CellSetup cell;
    std::unique_ptr<sim::SimModel> model;
    sim::EgmMotionConfig motion;
};

// ---- the referee

// The kinematic ball's rule (the physical one: sim_ball_test.cpp).
sim::BallStep ball_at(double t, const Eigen::Vector3d& p, bool shield, bool arm) {
    return sim::BallStep{t, p, 10.0, shield, arm};
}

TEST(Adjudicator, ShieldTouchOutsideTheInnerDomeBlocks) {
    DomeConfig d;
    d.center = Eigen::Vector3d(0.1, 0.0, 1.0);
    d.inner_half = Eigen::Vector3d(0.3, 0.4, 0.5);
    sim::Adjudicator a(d, sim::RefereeRule::kFirstTouch);
    EXPECT_EQ(a.step(ball_at(0.1, Eigen::Vector3d(2.0, 0.0, 1.0), false, false)), Outcome::kPending);
    EXPECT_EQ(a.step(ball_at(0.2, Eigen::Vector3d(0.8, 0.0, 1.0), true, false)), Outcome::kBlocked);
    EXPECT_DOUBLE_EQ(a.decided_at(), 0.2);
    // Decided once: entering D_i afterwards changes nothing.
    EXPECT_EQ(a.step(ball_at(0.3, Eigen::Vector3d(0.1, 0.0, 1.0), false, false)), Outcome::kBlocked);
}

TEST(Adjudicator, EnteringTheInnerDomeFirstIsAHitEvenWithATouchInTheSameStep) {
    DomeConfig d;
    d.center = Eigen::Vector3d(0.1, 0.0, 1.0);
    d.inner_half = Eigen::Vector3d(0.3, 0.4, 0.5);
    sim::Adjudicator a(d, sim::RefereeRule::kFirstTouch);
    EXPECT_EQ(a.step(ball_at(0.1, Eigen::Vector3d(0.9, 0.0, 1.0), false, true)), Outcome::kPending);
    EXPECT_TRUE(a.arm_touched());
    EXPECT_EQ(a.step(ball_at(0.2, Eigen::Vector3d(0.39, 0.0, 1.0), true, false)), Outcome::kHit);
    a.reset();
    EXPECT_EQ(a.outcome(), Outcome::kPending);
    EXPECT_FALSE(a.arm_touched());
}

// ---- MuJoCo's contacts of the arm against the project's collision model (no margins)

TEST_F(SimCellTest, ArmContactsAgreeWithTheCollisionModel) {
    const std::vector<LinkPrimitive> primitives = link_primitives(cell.robot);
    CollisionModelInput input = collision_input_from_cell(cell.config, cell.geometry(), primitives);
    input.margin = 0.0;
    input.self_margin = 0.0;
    const auto reference = std::make_unique<CollisionModel>();
    ErrorText error;
    ASSERT_EQ(reference->build(input, error), CollisionModelStatus::kOk) << error.c_str();
    mjModel* m = model->model();
    mjData* d = model->data();
    std::mt19937_64 gen(17);
    int colliding = 0, free = 0, disagreements = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        JointVector q;
        for (int j = 0; j < kJointCount; ++j) {
            q[j] = std::uniform_real_distribution<double>(cell.limits().lower[j], cell.limits().upper[j])(gen);
        }
        for (int j = 0; j < kJointCount; ++j) d->qpos[model->joint_qpos[j]] = q[j];
        mj_kinematics(m, d);
        mj_collision(m, d);
        bool mujoco_contact = false;
        for (int i = 0; i < d->ncon; ++i) {
            const int role = model->contact_role(d->contact[i].geom1, d->contact[i].geom2);
            ASSERT_GE(role, 0);
            if (d->contact[i].dist <= 0.0 && role <= static_cast<int>(sim::PairRole::kObstacle)) mujoco_contact = true;
        }
        Eigen::Isometry3d frames[kArmFrameCount];
        forward_links(cell.geometry(), q, frames);
        const double clearance = reference->clearance_arm(frames);
        // Exact within 1 mm: MuJoCo's convex solver and the pole's cylinder (the model's capsule
        // hull) may disagree only on grazing poses.
        if (clearance > 1e-3) {
            ++free;
            if (mujoco_contact) ++disagreements;
        } else if (clearance == 0.0) {
            ++colliding;
            if (!mujoco_contact) ++disagreements;
        }
    }
    EXPECT_GT(colliding, 300);
    EXPECT_GT(free, 300);
    EXPECT_LE(disagreements, 3) << colliding << " colliding, " << free << " free";
}

// ---- kinematic balls at a shield held at home (the physical ball: sim_ball_test.cpp)

struct HoldHome : sim::EgmPeer {
    explicit HoldHome(const JointVector& home) : home_(home) {}
    bool send(const EgmRobot&) override { return true; }
    bool receive_newest(EgmSensor& out, double) override {
        out = EgmSensor{};
        out.has_planned = true;
        out.planned.has_joints = true;
        out.planned.joints = egm_joints_to_degrees(home_);
        return true;
    }
    JointVector home_;
};

Outcome throw_at(sim::SimCell& world, const CellSetup& cell, const Eigen::Vector3d& target, const sim::Throw& base,
                 bool* touched_arm = nullptr) {
    sim::Throw t = base;
    t.launch.position = Eigen::Vector3d(6.0, target.y(), target.z() + 0.5);
    t.flight_time = 0.5;
    t.launch.velocity =
        sim::aim(t.launch.position, target, t.flight_time, sim::drag_constant(cell.config.ball_radius, sim::kBallMass));
    HoldHome peer(cell.config.robot.home);
    world.launch(t);
    for (int i = 0; i < 200 && world.adjudicator().outcome() == Outcome::kPending; ++i) {
        EgmSensor s;
        (void)peer.receive_newest(s, 0.0);
        (void)world.apply_sensor(s, world.time());
        world.advance_cycle();
    }
    if (touched_arm != nullptr) *touched_arm = world.adjudicator().arm_touched();
    world.park_ball();
    return world.adjudicator().outcome();
}

TEST_F(SimCellTest, KinematicBallsAtTheShieldAreBlockedBallsBesideItHit) {
    sim::SimCell world(cell, *model, motion, sim::ArmModel::kKinematic);
    const Eigen::Isometry3d T_home = cell.T_world_base * forward_tool0(cell.geometry(), cell.config.robot.home);
    const Eigen::Vector3d shield_centre = T_home.translation();
    const sim::Throw base;
    // Aimed through the shield's centre at a point of the protected object behind it.
    const Eigen::Vector3d behind(0.2, shield_centre.y(), shield_centre.z());
    EXPECT_EQ(throw_at(world, cell, behind, base), Outcome::kBlocked);
    // Low on the side, far from the shield and the arm.
    bool touched = true;
    EXPECT_EQ(throw_at(world, cell, Eigen::Vector3d(0.2, -0.3, 0.65), base, &touched), Outcome::kHit);
    EXPECT_FALSE(touched);
    // Just outside the plate's edge (half side 0.15 + ball radius 0.05 + 2 cm): passes.
    const Eigen::Vector3d past_edge(0.2, shield_centre.y() - 0.22, shield_centre.z());
    EXPECT_EQ(throw_at(world, cell, past_edge, base), Outcome::kHit);
    // Just inside it (0.15 + 0.05 - 2 cm): grazes the plate's edge, blocked.
    const Eigen::Vector3d on_edge(0.2, shield_centre.y() - 0.18, shield_centre.z());
    EXPECT_EQ(throw_at(world, cell, on_edge, base), Outcome::kBlocked);
    // The arm held still at home: no contact with anything, gravity-only torques.
    EXPECT_EQ(world.contacts().total(), 0);
    EXPECT_LT(world.torques().throw_window.rms_dynamic().maxCoeff(), 1e-6);
    EXPECT_GT(world.torques().throw_window.rms_total()[1], 1.0);
    EXPECT_EQ(world.torques().moving.samples, 0);
}

// ---- lock-step determinism

struct RunResult {
    std::vector<sim::ThrowRecord> records;
    sim::ControllerStop stop;
    JointVector joints;
};

RunResult scripted_run(const CellSetup& cell, std::uint64_t seed, int throws, sim::ArmModel arm) {
    std::string error;
    auto m = sim::SimModel::load(cell, error);
    sim::EgmMotionConfig motion;
    motion.velocity_limit = cell.limits().velocity;
    sim::SimCell world(cell, *m, motion, arm);
    sim::ScriptedSensor sensor(cell);
    sim::RunConfig config;
    config.throws = throws;
    config.seed = seed;
    config.lockstep = true;
    config.distribution = sim::protocol_distribution(sim::Protocol::kSim);
    sim::SimRunner::Hooks hooks;
    hooks.perception = [&](const std::string& line) { EXPECT_TRUE(sensor.perceive(line)); };
    sim::SimRunner runner(cell, world, sensor, config, hooks);
    const bool ran = runner.run();
    EXPECT_EQ(ran, !runner.stats().stop.stopped);
    EXPECT_EQ(runner.stats().missing, 0u);
    return {runner.records(), runner.stats().stop, world.joints()};
}

TEST_F(SimCellTest, LockStepRunsAreDeterministicThrowByThrow) {
    // The kinematic arm: the scripted sensor checks no collisions and drives some throws' shield
    // into the pole, which stops the physical controller (below).
    const auto a = scripted_run(cell, 5, 8, sim::ArmModel::kKinematic).records;
    const auto b = scripted_run(cell, 5, 8, sim::ArmModel::kKinematic).records;
    const auto c = scripted_run(cell, 6, 8, sim::ArmModel::kKinematic).records;
    ASSERT_EQ(a.size(), 8u);
    ASSERT_EQ(b.size(), 8u);
    int blocked = 0, differ = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].outcome, b[i].outcome) << i;
        EXPECT_EQ(a[i].decided_after, b[i].decided_after) << i;
        EXPECT_EQ(a[i].torques.throw_window.rms_total(), b[i].torques.throw_window.rms_total()) << i;
        EXPECT_EQ(a[i].torques.moving.samples, b[i].torques.moving.samples) << i;
        EXPECT_EQ(a[i].contacts.total(), b[i].contacts.total()) << i;
        EXPECT_EQ(a[i].prediction.line, b[i].prediction.line) << i;
        blocked += a[i].outcome == Outcome::kBlocked;
        differ += a[i].prediction.line != c[i].prediction.line;
    }
    // Both outcomes occur (the scripted sensor blocks some, not all), and another seed throws others.
    EXPECT_GT(blocked, 0);
    EXPECT_LT(blocked, 8);
    EXPECT_EQ(differ, 8);
}

TEST_F(SimCellTest, PhysicalLockStepRunsRepeatExactly) {
    // The scripted sensor checks no collisions: with the pole standing, some throws drive the
    // shield into it, which stops the physical controller (the run below shows it, twice alike).
    const int obstacles = cell.config.obstacle_count;
    cell.config.obstacle_count = 0;
    const RunResult a = scripted_run(cell, 5, 6, sim::ArmModel::kPhysical);
    const RunResult b = scripted_run(cell, 5, 6, sim::ArmModel::kPhysical);
    cell.config.obstacle_count = obstacles;
    ASSERT_FALSE(a.stop.stopped) << a.stop.describe();
    ASSERT_EQ(a.records.size(), 6u);
    ASSERT_EQ(b.records.size(), 6u);
    int moved = 0;
    for (std::size_t i = 0; i < a.records.size(); ++i) {
        EXPECT_EQ(a.records[i].outcome, b.records[i].outcome) << i;
        EXPECT_EQ(a.records[i].decided_after, b.records[i].decided_after) << i;
        EXPECT_EQ(a.records[i].decided_joints, b.records[i].decided_joints) << i;
        EXPECT_EQ(a.records[i].tracking_error_max, b.records[i].tracking_error_max) << i;
        EXPECT_EQ(a.records[i].torques.moving.rms_total(), b.records[i].torques.moving.rms_total()) << i;
        EXPECT_EQ(a.records[i].impact.shield_impulse, b.records[i].impact.shield_impulse) << i;
        EXPECT_EQ(a.records[i].impact.peak_torque, b.records[i].impact.peak_torque) << i;
        EXPECT_EQ(a.records[i].impact.rebound, b.records[i].impact.rebound) << i;
        moved += a.records[i].tracking_error_max > 1e-4;
    }
    EXPECT_GT(moved, 0);  // the servo had something to track
    EXPECT_EQ(a.joints, b.joints);

    const RunResult stopped_a = scripted_run(cell, 5, 4, sim::ArmModel::kPhysical);
    const RunResult stopped_b = scripted_run(cell, 5, 4, sim::ArmModel::kPhysical);
    ASSERT_TRUE(stopped_a.stop.stopped);
    EXPECT_EQ(stopped_a.stop.describe(), stopped_b.stop.describe());
    EXPECT_EQ(stopped_a.joints, stopped_b.joints);
}

}  // namespace
