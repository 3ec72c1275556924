#pragma once
// The IRC5's joint servo, as the physical simulated arm has it: below the EGM layer
// (egm_motion.hpp), which hands it a motor reference per physics step (position, speed and
// acceleration), it computes one torque per joint and saturates it at what the drive can give
// ([robot.drives] of the cell, board/README.md):
//
//   tau = M(q) (a_ref + Kv (v_ref - v) + Kp (q_ref - q)) + bias(q, v) + friction(v_ref)
//   |tau_j| <= torque_j (1 - (1 - torque_at_max_speed_j) min(|v_j| / v_max_j, 1))
//
// Modelling choices (assumptions, not ABB facts): a position + velocity loop of natural
// frequency servo_bandwidth, critically damped (Kp = w^2, Kv = 2 w), on a perfect rigid-body model
// (M and bias = gravity + Coriolis are MuJoCo's own: the IRC5's model-based control knows its
// arm) with the friction of the drives compensated from the reference speed. So a reference the
// drives can follow is tracked closely; one they cannot saturates the torque and shows as
// tracking error and lag, as on the real robot. The friction itself is MuJoCo's joint damping
// (viscous) and frictionloss (Coulomb), which the physical SimCell writes into the model.
#include <mujoco/mujoco.h>

#include <vector>

#include "parry/cell_config.hpp"
#include "parry/joints.hpp"

namespace parry::sim {

struct ServoReference {
    JointVector position = JointVector::Zero();      // rad
    JointVector velocity = JointVector::Zero();      // rad/s
    JointVector acceleration = JointVector::Zero();  // rad/s^2
};

class JointServo {
public:
    // `dofs`: the model's nv.
    JointServo(const DriveConfig& drives, const JointVector& velocity_limit, int dofs);

    // The saturated torque (Nm) for the arm's state in `d` (MuJoCo's qM and qfrc_bias computed
    // at that state, i.e. after mj_step1). `dof` gives each joint's dof address; `saturated`
    // tells which joints hit their limit.
    [[nodiscard]] JointVector torque(const mjModel* m, const mjData* d, const int (&dof)[6], const ServoReference& ref,
                                     bool (&saturated)[6]) const;

    // The torque the drive can give at joint speed v (rad/s).
    [[nodiscard]] double available(int joint, double v) const;

private:
    DriveConfig drives_;
    JointVector velocity_limit_;
    double kp_;
    double kv_;
    mutable std::vector<mjtNum> wanted_;  // per dof, scratch
    mutable std::vector<mjtNum> inertial_;
};

}  // namespace parry::sim
