// The generated MuJoCo model of the simulated cell (tools/sim/sim_model) against the project's
// own models: masses and inertias against the URDF, MuJoCo's tool0 site against the closed-form
// FK (kinematics.hpp), MuJoCo's inverse-dynamics gravity torques against a direct sum over the
// links (torque about each joint axis of every link's weight beyond it).
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "../repo_file.hpp"
#include "parry/kinematics.hpp"
#include "sim/sim_model.hpp"

namespace {

using parry::JointVector;
using parry::kJointCount;

class SimModelTest : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
        sim = parry::sim::SimModel::load(cell, error);
        ASSERT_NE(sim, nullptr) << error;
    }
    void set_joints(const JointVector& q) {
        for (int j = 0; j < kJointCount; ++j) sim->data()->qpos[sim->joint_qpos[j]] = q[j];
    }
    JointVector random_q(std::mt19937_64& gen) {
        JointVector q;
        for (int j = 0; j < kJointCount; ++j) {
            q[j] = std::uniform_real_distribution<double>(cell.limits().lower[j], cell.limits().upper[j])(gen);
        }
        return q;
    }
    parry::CellSetup cell;
    std::unique_ptr<parry::sim::SimModel> sim;
};

TEST_F(SimModelTest, LoadsWithTheCellsBodiesJointsAndPairs) {
    const mjModel* m = sim->model();
    EXPECT_EQ(m->nq, 6 + 7);  // six hinges + the ball's free joint
    EXPECT_EQ(m->nv, 6 + 6);
    EXPECT_GE(sim->tool0_site, 0);
    EXPECT_GE(sim->shield_geom, 0);
    EXPECT_GE(sim->balls[0].body, 0);
    EXPECT_GT(m->npair, 20);
    for (int j = 0; j < kJointCount; ++j) {
        const int joint = m->dof_jntid[sim->joint_dof[j]];
        EXPECT_DOUBLE_EQ(m->jnt_range[2 * joint], cell.limits().lower[j]);
        EXPECT_DOUBLE_EQ(m->jnt_range[2 * joint + 1], cell.limits().upper[j]);
    }
    // The ball.
    EXPECT_DOUBLE_EQ(m->body_mass[sim->balls[0].body], parry::sim::kBallMass);
    EXPECT_DOUBLE_EQ(m->geom_size[3 * mj_name2id(m, mjOBJ_GEOM, "ball")], cell.config.ball_radius);
}

TEST_F(SimModelTest, MassesAndInertiasAreTheUrdfs) {
    const mjModel* m = sim->model();
    for (int i = 0; i < kJointCount; ++i) {
        const parry::LinkInertial& in = cell.robot.arm_links[static_cast<std::size_t>(i)].inertial;
        const int b = sim->link_body[i];
        EXPECT_NEAR(m->body_mass[b], in.mass, 1e-12) << "link_" << i + 1;
        const Eigen::Vector3d com(m->body_ipos[3 * b], m->body_ipos[3 * b + 1], m->body_ipos[3 * b + 2]);
        EXPECT_LT((com - in.com).norm(), 1e-12) << "link_" << i + 1;
        // MuJoCo stores principal inertias and the principal frame: R diag(I) R^T is the tensor.
        const Eigen::Quaterniond q(m->body_iquat[4 * b], m->body_iquat[4 * b + 1], m->body_iquat[4 * b + 2],
                                   m->body_iquat[4 * b + 3]);
        const Eigen::Matrix3d R = q.toRotationMatrix();
        const Eigen::Vector3d principal(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]);
        const Eigen::Matrix3d tensor = R * principal.asDiagonal() * R.transpose();
        EXPECT_LT((tensor - in.inertia).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + in.inertia.norm())) << "link_" << i + 1;
    }
    // The shield's mass on tool0.
    const int tool0 = sim->link_body[6];
    EXPECT_NEAR(m->body_mass[tool0], cell.config.shield.mass, 1e-12);
}

TEST_F(SimModelTest, Tool0SiteMatchesClosedFormFkFor2000RandomJointVectors) {
    std::mt19937_64 gen(11);
    const Eigen::Isometry3d T_world_base = cell.T_world_base;
    double worst_position = 0.0;
    double worst_rotation = 0.0;
    for (int trial = 0; trial < 2000; ++trial) {
        const JointVector q = random_q(gen);
        set_joints(q);
        mj_kinematics(sim->model(), sim->data());
        const Eigen::Isometry3d expected = T_world_base * parry::forward_tool0(cell.geometry(), q);
        const double* p = sim->data()->site_xpos + 3 * sim->tool0_site;
        const double* R = sim->data()->site_xmat + 9 * sim->tool0_site;
        Eigen::Matrix3d rotation;
        rotation << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];  // row-major
        worst_position = std::max(worst_position, (Eigen::Vector3d(p[0], p[1], p[2]) - expected.translation()).norm());
        worst_rotation = std::max(worst_rotation, (rotation - expected.linear()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst_position, 1e-9);
    EXPECT_LT(worst_rotation, 1e-9);
}

// Gravity torque about joint j: axis_j . sum over bodies k >= j of (c_k - o_j) x (m_k g), with
// the link frames of the closed-form FK, the URDF's COMs and masses, and the shield on tool0.
TEST_F(SimModelTest, InverseDynamicsGravityTorquesMatchADirectSumOverTheLinks) {
    std::mt19937_64 gen(5);
    mjModel* m = sim->model();
    mjData* d = sim->data();
    m->opt.disableflags |= mjDSBL_CONSTRAINT;
    const Eigen::Vector3d g(0.0, 0.0, -9.81);
    const Eigen::Vector3d axes[kJointCount] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
                                               Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                               Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
    double largest_j2 = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
        const JointVector q = random_q(gen);
        set_joints(q);
        mju_zero(d->qvel, m->nv);
        mju_zero(d->qacc, m->nv);
        mj_inverse(m, d);
        Eigen::Isometry3d frames[parry::kArmFrameCount];
        parry::forward_links(cell.geometry(), q, frames);
        Eigen::Vector3d com_world[7];
        double mass[7];
        for (int k = 0; k < 6; ++k) {
            const parry::LinkInertial& in = cell.robot.arm_links[static_cast<std::size_t>(k)].inertial;
            com_world[k] = cell.T_world_base * (frames[k] * in.com);
            mass[k] = in.mass;
        }
        com_world[6] = cell.T_world_base *
                       (frames[parry::kTool0Frame] *
                        Eigen::Vector3d(0.0, 0.0, cell.config.shield.offset - 0.5 * cell.config.shield.thickness));
        mass[6] = cell.config.shield.mass;
        for (int j = 0; j < kJointCount; ++j) {
            const Eigen::Vector3d origin = cell.T_world_base * frames[j].translation();
            const Eigen::Vector3d axis = cell.T_world_base.linear() * frames[j].linear() * axes[j];
            Eigen::Vector3d moment = Eigen::Vector3d::Zero();
            for (int k = j; k < 7; ++k) moment += (com_world[k] - origin).cross(mass[k] * g);
            // The actuator must supply the opposite of gravity's moment.
            const double expected = -axis.dot(moment);
            EXPECT_NEAR(d->qfrc_inverse[sim->joint_dof[j]], expected, 1e-9 * (1.0 + std::abs(expected)))
                << "joint " << j + 1 << " trial " << trial;
            if (j == 1) largest_j2 = std::max(largest_j2, std::abs(expected));
        }
    }
    // Plausible for the paper's ~72 kg arm: J2 holds at most a few hundred Nm.
    EXPECT_GT(largest_j2, 50.0);
    EXPECT_LT(largest_j2, 400.0);
}

}  // namespace
