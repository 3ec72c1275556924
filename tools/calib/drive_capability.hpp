#pragma once
// What a cell's drive model ([robot.drives], board/README.md) implies for parry-calib limits:
// the largest excitation level (commanded peak acceleration, jerk 20 x it) at which the excited
// joint alone, driven by the cell's servo law (joint_servo.hpp) within its drive's torque,
// follows an excursion (limits_identify.hpp) within the shield's tolerance.
//
// The reduced model: one joint of the rigid arm, the others locked at the pose, so that
//   (M_jj(q) + armature_j) a = tau - g_j(q) - viscous_j v - coulomb_j sign(v)
// with M_jj and g_j MuJoCo's inverse dynamics of the arm where the joint is (no coupling into
// the other joints, no constraint solver), and tau the servo's torque saturated at
//   torque_j (1 - (1 - torque_at_max_speed_j) |v| / v_max_j),
// integrated at the physics step. What it follows is the EGM layer's motion (egm_motion.hpp)
// of the excursion (plan_excursion). So the figure counts the derating and the friction
// at the speeds the excursion reaches, gravity where the joint is, and how long the torque may
// fall short before the error leaves the tolerance; `exact` is the level up to which it never
// falls short at all (the EGM cycle's mean demand within the drive's torque).
//
// The search ends at the largest level an excursion reaches (excursion_reach): above it the
// excitation asks for less than it names.
#include "cell/cell_setup.hpp"
#include "sim/egm_motion.hpp"
#include "sim/sim_model.hpp"

namespace parry::calib {

struct DriveCapability {
    double acceleration = 0.0;   // rad/s^2: the largest level followed within the tolerance
    double exact = 0.0;          // rad/s^2: the largest level whose demand stays within the torque
    double speed = 0.0;          // rad/s: |v| where the torque first falls short just above `exact`
    bool bounded = false;        // false: followed within the tolerance up to excursion_reach()
    bool exact_bounded = false;  // false: never short of torque up to excursion_reach() (`speed` 0)
};

// `model`: the cell's model as SimModel::load gives it (the drives' armature is written in for
// the call and restored). `amplitude`: the excursion's signed amplitude (rad).
[[nodiscard]] DriveCapability drive_capability(const CellSetup& cell, sim::SimModel& model,
                                               const sim::EgmMotionConfig& egm, const JointVector& pose, int joint,
                                               double amplitude);

}  // namespace parry::calib
