#include "sim/joint_servo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace parry::sim {
namespace {
// rad/s: the reference speed over which the Coulomb compensation ramps in (a sign at rest would
// chatter).
constexpr double kCoulombRamp = 0.01;
}  // namespace

JointServo::JointServo(const DriveConfig& drives, const JointVector& velocity_limit, int dofs)
    : drives_(drives),
      velocity_limit_(velocity_limit),
      wanted_(static_cast<std::size_t>(dofs), 0.0),
      inertial_(static_cast<std::size_t>(dofs), 0.0) {
    const double w = 2.0 * std::numbers::pi * drives.servo_bandwidth;
    kp_ = w * w;
    kv_ = 2.0 * w;
}

double JointServo::available(int joint, double v) const {
    const double speed = std::min(std::abs(v) / velocity_limit_[joint], 1.0);
    return drives_.torque[joint] * (1.0 - (1.0 - drives_.torque_at_max_speed[joint]) * speed);
}

JointVector JointServo::torque(const mjModel* m, const mjData* d, const int (&dof)[6], const ServoReference& ref,
                               bool (&saturated)[6]) const {
    // The wanted acceleration in every dof (the ball's free joint gets none).
    std::fill(wanted_.begin(), wanted_.end(), 0.0);
    mjtNum* wanted = wanted_.data();
    mjtNum* inertial = inertial_.data();
    for (int j = 0; j < kJointCount; ++j) {
        const double q = d->qpos[m->jnt_qposadr[m->dof_jntid[dof[j]]]];
        const double v = d->qvel[dof[j]];
        wanted[dof[j]] = ref.acceleration[j] + kv_ * (ref.velocity[j] - v) + kp_ * (ref.position[j] - q);
    }
    mj_mulM(m, d, inertial, wanted);
    JointVector tau;
    for (int j = 0; j < kJointCount; ++j) {
        const double v_ref = ref.velocity[j];
        const double friction =
            drives_.viscous[j] * v_ref + drives_.coulomb[j] * std::clamp(v_ref / kCoulombRamp, -1.0, 1.0);
        const double wanted_torque = inertial[dof[j]] + d->qfrc_bias[dof[j]] + friction;
        const double limit = available(j, d->qvel[dof[j]]);
        tau[j] = std::clamp(wanted_torque, -limit, limit);
        saturated[j] = std::abs(wanted_torque) > limit;
    }
    return tau;
}

}  // namespace parry::sim
