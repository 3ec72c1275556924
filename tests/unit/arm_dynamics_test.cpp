// The physical simulated arm (tools/sim/sim_cell in ArmModel::kPhysical, joint_servo) against
// MuJoCo itself as the peer: the held arm's drive torques are the gravity torques of
// mj_inverse, a torque-saturated joint accelerates no faster than (torque - friction) / M_ii of
// MuJoCo's mass matrix and reaches a step later than the kinematic arm, a tracking error beyond
// the limit stops the controller for good (motors off, the arm held). (Lock-step determinism of
// the physical arm: sim_cell_test.)
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "../sim_cell_fixture.hpp"
#include "sim/joint_reference.hpp"
#include "sim/sim_runner.hpp"

namespace {

using namespace parry;

class ArmDynamicsTest : public parry::testing::SimCellFixture {
protected:
    void SetUp() override {
        SimCellFixture::SetUp();
        ASSERT_TRUE(cell.config.robot.drives.present);
    }
};

EgmSensor reference(const JointVector& q, const JointVector& speed) { return sim::joint_reference(q, speed); }

// Streams references gliding linearly (with speedRef) from the arm's pose to `to` in `duration`
// s, then holds `to` for `hold` s: one reference per EGM cycle, as a sensor in lock-step does.
void glide(sim::SimCell& world, const JointVector& to, double duration, double hold) {
    const JointVector from = world.motion().reference();
    const int cycles = static_cast<int>(std::lround(duration / sim::kEgmCycle));
    const JointVector speed = (to - from) / duration;
    for (int i = 1; i <= cycles; ++i) {
        (void)world.apply_sensor(reference(from + (to - from) * (double(i) / cycles), speed), world.time());
        world.advance_cycle();
    }
    for (int i = 0; i < static_cast<int>(std::lround(hold / sim::kEgmCycle)); ++i) {
        (void)world.apply_sensor(reference(to, JointVector::Zero()), world.time());
        world.advance_cycle();
    }
}

// MuJoCo's inverse dynamics of the arm at rest at q (contacts off): the gravity torque.
JointVector mj_gravity(const CellSetup& cell, const JointVector& q) {
    std::string error;
    auto peer = sim::SimModel::load(cell, error);
    mjModel* m = peer->model();
    mjData* d = peer->data();
    m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
    for (int j = 0; j < kJointCount; ++j) d->qpos[peer->joint_qpos[j]] = q[j];
    mj_inverse(m, d);
    JointVector tau;
    for (int j = 0; j < kJointCount; ++j) tau[j] = d->qfrc_inverse[peer->joint_dof[j]];
    return tau;
}

TEST_F(ArmDynamicsTest, HeldArmCarriesExactlyItsGravityTorque) {
    // Without Coulomb friction (which may take part of a static load) the held arm's drives
    // carry gravity alone.
    cell.config.robot.drives.coulomb.setZero();
    auto model = load();
    sim::SimCell world(cell, *model, motion);
    JointVector stretched = cell.config.robot.home;
    stretched[1] = 0.9;   // the upper arm leaning forward
    stretched[2] = -0.2;  // the forearm level with it
    stretched[4] = -0.7;
    glide(world, stretched, 2.0, 1.0);
    ASSERT_FALSE(world.stop().stopped) << world.stop().describe();
    EXPECT_LT((world.joints() - stretched).cwiseAbs().maxCoeff(), 1e-4);
    const JointVector expected = mj_gravity(cell, world.joints());
    EXPECT_GT(std::abs(expected[1]), 50.0);  // a load worth comparing
    for (int j = 0; j < kJointCount; ++j) {
        EXPECT_NEAR(world.drive_torque()[j], expected[j], 1e-3 * std::abs(expected[1])) << "joint " << j + 1;
    }
}

// A 1 rad reference step on J1 (a sensor jumping there with no speedRef): the peak
// acceleration, the mean acceleration up to half the velocity limit and the time to 90 % of the
// step, physical with a weak J1 drive against kinematic.
struct StepResponse {
    double peak_acceleration = 0.0;  // over 4 ms
    double mean_acceleration = 0.0;  // half the velocity limit / time to it from the first motion
    double reached_90 = -1.0;        // s after the step
    double mass_j1 = 0.0;            // M_11 at the start, MuJoCo's
};

StepResponse step_on_j1(const CellSetup& cell, const sim::EgmMotionConfig& motion, sim::ArmModel arm) {
    std::string error;
    auto model = sim::SimModel::load(cell, error);
    sim::SimCell world(cell, *model, motion, arm);
    StepResponse r;
    mj_forward(model->model(), model->data());
    const int dof = model->joint_dof[0];
    r.mass_j1 = model->data()->qM[model->model()->dof_Madr[dof]];
    JointVector goal = cell.config.robot.home;
    goal[0] += 1.0;
    const double start = world.time();
    double previous_speed = 0.0;
    double moving_since = -1.0;  // the control lag passes before anything moves
    for (int i = 0; i < 500; ++i) {
        (void)world.apply_sensor(reference(goal, JointVector::Zero()), world.time());
        world.advance_cycle();
        const double speed = world.joint_speeds()[0];
        r.peak_acceleration = std::max(r.peak_acceleration, std::abs(speed - previous_speed) / sim::kEgmCycle);
        previous_speed = speed;
        const double half = 0.5 * cell.limits().velocity[0];
        if (moving_since < 0.0 && speed > 1e-3) moving_since = world.time() - sim::kEgmCycle;
        if (r.mean_acceleration == 0.0 && speed >= half) r.mean_acceleration = half / (world.time() - moving_since);
        if (r.reached_90 < 0.0 && world.joints()[0] - cell.config.robot.home[0] >= 0.9) {
            r.reached_90 = world.time() - start;
        }
    }
    return r;
}

TEST_F(ArmDynamicsTest, TorqueSaturatedStepIsSlowerThanTheKinematicOneAndBoundByTheMassMatrix) {
    cell.config.robot.drives.torque[0] = 100.0;                // Nm: a weak J1 drive
    cell.config.robot.drives.tracking_limit.setConstant(3.0);  // no supervision stop here
    motion.level = sim::EgmFilterLevel::kRaw;                  // the raw step reaches the servo
    motion.position_gain = 20.0;
    const StepResponse kinematic = step_on_j1(cell, motion, sim::ArmModel::kKinematic);
    const StepResponse physical = step_on_j1(cell, motion, sim::ArmModel::kPhysical);
    ASSERT_GT(kinematic.reached_90, 0.0);
    ASSERT_GT(physical.reached_90, 0.0);
    EXPECT_GT(physical.reached_90, kinematic.reached_90 + 0.05)
        << "physical " << physical.reached_90 << " s, kinematic " << kinematic.reached_90 << " s";
    // J1's axis is vertical: no gravity, the drive's torque less its Coulomb friction (at most;
    // viscous friction and the speed derating take more) goes into M_11 (which J1 does not
    // change), as long as the other joints' servos hold them (M qdd = tau with
    // qdd_k = 0 for k != 1 leaves M_11 qdd_1 = tau_1). They hold them only within their
    // bandwidth, so the 4 ms peak may exceed the bound; the mean may not.
    const DriveConfig& drives = cell.config.robot.drives;
    const double bound = (drives.torque[0] - drives.coulomb[0]) / physical.mass_j1;
    EXPECT_LE(physical.mean_acceleration, 1.05 * bound)
        << "M_11 " << physical.mass_j1 << " peak " << physical.peak_acceleration;
    EXPECT_GE(physical.mean_acceleration, 0.6 * bound);
    EXPECT_GT(kinematic.peak_acceleration, 3.0 * bound);
}

TEST_F(ArmDynamicsTest, TrackingErrorBeyondTheLimitStopsTheControllerAndHoldsTheArm) {
    cell.config.robot.drives.torque[0] = 40.0;
    cell.config.robot.drives.tracking_limit[0] = 0.05;
    motion.level = sim::EgmFilterLevel::kRaw;
    motion.position_gain = 20.0;
    auto model = load();
    sim::SimCell world(cell, *model, motion);
    JointVector goal = cell.config.robot.home;
    goal[0] += 0.4;
    int cycles = 0;
    while (!world.stop().stopped && cycles++ < 500) {
        (void)world.apply_sensor(reference(goal, JointVector::Zero()), world.time());
        world.advance_cycle();
    }
    ASSERT_TRUE(world.stop().stopped);
    EXPECT_EQ(world.stop().joint, 0);
    EXPECT_GT(std::abs(world.stop().error), 0.05);
    EXPECT_LT(std::abs(world.stop().error), 0.06);  // caught within a step of crossing
    const EgmRobot r = world.robot_message();
    EXPECT_EQ(r.motor_state, EgmMotorState::kOff);
    EXPECT_EQ(r.mci_state, EgmMciState::kError);
    EXPECT_EQ(r.rapid_exec_state, EgmRapidExecState::kStopped);
    // Held: nothing moves any more, whatever the sensor asks.
    const JointVector held = world.joints();
    const JointVector planned = world.motion().reference();
    for (int i = 0; i < 100; ++i) {
        (void)world.apply_sensor(reference(cell.config.robot.home, JointVector::Zero()), world.time());
        world.advance_cycle();
    }
    EXPECT_EQ(world.joints(), held);
    EXPECT_EQ(world.joint_speeds(), JointVector::Zero());
    EXPECT_EQ(world.motion().reference(), planned);
    EXPECT_TRUE(world.stop().stopped);
}

TEST_F(ArmDynamicsTest, KinematicArmIsTheMotorReference) {
    auto model = load();
    sim::SimCell world(cell, *model, motion, sim::ArmModel::kKinematic);
    JointVector goal = cell.config.robot.home;
    goal[1] += 0.3;
    glide(world, goal, 0.5, 0.2);
    EXPECT_EQ(world.joints(), world.motion().position());
    EXPECT_EQ(world.tracking_error(), JointVector::Zero());
}

TEST_F(ArmDynamicsTest, ACellWithoutDrivesCannotHaveThePhysicalArm) {
    cell.config.robot.drives = DriveConfig{};
    auto model = load();
    EXPECT_NE(sim::physical_arm_missing(cell).find("[robot.drives]"), std::string::npos);
    EXPECT_THROW(sim::SimCell(cell, *model, motion), std::invalid_argument);
}

}  // namespace
