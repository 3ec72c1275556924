#pragma once
// Firmware-grade online trajectory generation for the six joints: from any state (position,
// velocity, acceleration, possibly outside the limits) to a target position and velocity with
// zero acceleration, under per-joint velocity, acceleration and jerk limits. Every joint is
// re-timed to the slowest joint's minimum time so they all arrive together.
//
// No heap, no exceptions, bounded loops: a plan is a few hundred floating-point evaluations per
// joint, fit for the control thread. The single-joint maths is in otg_profile.hpp.
#include "parry/joints.hpp"
#include "parry/otg_profile.hpp"

namespace parry::otg {

inline AxisLimits axis_limits(const JointLimits& limits, int joint) {
    return {limits.velocity[joint], limits.acceleration[joint], limits.jerk[joint]};
}

struct Trajectory {
    JointProfile joints[kJointCount];
    double duration = 0.0;  // s

    // t below 0 is taken as 0; past the duration every joint moves on at its target velocity.
    void sample(double t, JointVector& q, JointVector& qd, JointVector& qdd) const;
};

// The synchronised plan: duration = the largest joint minimum time (or, when a joint with a moving
// target cannot be stretched to it, the first of a few longer ones that every joint meets); out is
// left untouched unless the result is kOk.
[[nodiscard]] OtgResult plan(const JointVector& q0, const JointVector& qd0, const JointVector& qdd0,
                             const JointVector& q_target, const JointVector& qd_target, const JointLimits& limits,
                             Trajectory& out);

}  // namespace parry::otg
