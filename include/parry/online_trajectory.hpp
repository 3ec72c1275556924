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
    void sample(double t, JointVector& q, JointVector& qd, JointVector& qdd) const {
        for (int j = 0; j < kJointCount; ++j) {
            const JointProfile& p = joints[j];
            // A joint's own end may differ from the common one by the re-timing's tolerance.
            if (t >= duration) {
                q[j] = p.target_p + p.target_v * (t - duration);
                qd[j] = p.target_v;
                qdd[j] = 0.0;
            } else {
                p.sample(t, q[j], qd[j], qdd[j]);
            }
        }
    }
};

// The synchronised plan: duration = the largest joint minimum time (or, when a joint with a moving
// target cannot be stretched to it, the first of a few longer ones that every joint meets); out is
// left untouched unless the result is kOk.
[[nodiscard]] inline OtgResult plan(const JointVector& q0, const JointVector& qd0, const JointVector& qdd0,
                                    const JointVector& q_target, const JointVector& qd_target,
                                    const JointLimits& limits, Trajectory& out) {
    AxisPlan axes[kJointCount];
    double duration = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        const OtgResult r =
            prepare_axis({q0[j], qd0[j], qdd0[j]}, q_target[j], qd_target[j], axis_limits(limits, j), axes[j]);
        if (r != OtgResult::kOk) return r;
        duration = std::max(duration, axes[j].min_duration());
    }
    // A joint that must end moving cannot always be stretched to every longer duration (a
    // slower cruise may not fit); a few longer common durations are tried before giving up.
    JointProfile profiles[kJointCount];
    OtgResult r = OtgResult::kOk;
    for (int attempt = 0; attempt < 6; ++attempt) {
        const double t = attempt == 0 ? duration : duration * (1.0 + 0.05 * std::ldexp(1.0, attempt - 1));
        for (int j = 0; j < kJointCount && (r = retime_axis(axes[j], t, profiles[j])) == OtgResult::kOk; ++j) {
        }
        if (r == OtgResult::kOk) {
            for (int j = 0; j < kJointCount; ++j) out.joints[j] = profiles[j];
            out.duration = t;
            return r;
        }
        if (r != OtgResult::kDurationInfeasible) return r;
    }
    return r;
}

}  // namespace parry::otg
