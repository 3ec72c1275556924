// RNEA against MuJoCo: the same URDF loaded by MuJoCo (contacts, limits, damping and armature
// off, so only rigid-body dynamics remain) gives the same joint torques through mj_inverse for
// random states, and the static torques match gravity alone.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <random>

#include "../repo_file.hpp"
#include "cell/robot_model.hpp"
#include "dynamics/rnea.hpp"

namespace {

using parry::JointVector;

TEST(Rnea, MatchesMujocoInverseDynamicsOnTheUrdf) {
    const std::string urdf = parry::testing::repo_file("board/robots/irb1600_6_12.urdf");
    parry::RobotModel robot;
    std::string error;
    ASSERT_TRUE(parry::load_robot_model(urdf, robot, error)) << error;
    char load_error[1000] = "";
    mjModel* m = mj_loadXML(urdf.c_str(), nullptr, load_error, sizeof load_error);
    ASSERT_NE(m, nullptr) << load_error;
    ASSERT_EQ(m->nv, parry::kJointCount);
    m->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_PASSIVE;
    for (int i = 0; i < m->nv; ++i) m->dof_armature[i] = 0.0;
    mjData* d = mj_makeData(m);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
        JointVector q, qd, qdd;
        for (int j = 0; j < parry::kJointCount; ++j) {
            q[j] = 0.5 * (robot.limits.lower[j] + robot.limits.upper[j]) +
                   0.4 * unit(rng) * (robot.limits.upper[j] - robot.limits.lower[j]);
            qd[j] = 2.0 * unit(rng);
            qdd[j] = 20.0 * unit(rng);
        }
        if (trial == 0) {  // statics: gravity alone
            qd.setZero();
            qdd.setZero();
        }
        for (int j = 0; j < parry::kJointCount; ++j) {
            d->qpos[j] = q[j];
            d->qvel[j] = qd[j];
            d->qacc[j] = qdd[j];
        }
        mj_inverse(m, d);
        const JointVector tau = parry::dynamics::inverse_dynamics(robot, q, qd, qdd, -m->opt.gravity[2]);
        for (int j = 0; j < parry::kJointCount; ++j) {
            EXPECT_NEAR(tau[j], d->qfrc_inverse[j], 1e-6 * (1.0 + std::abs(d->qfrc_inverse[j])))
                << "trial " << trial << " joint " << j;
            worst = std::max(worst, std::abs(tau[j] - d->qfrc_inverse[j]));
        }
    }
    std::printf("largest |RNEA - mj_inverse| over 200 states: %.3g Nm\n", worst);
    mj_deleteData(d);
    mj_deleteModel(m);
}

}  // namespace
