// The six-joint synchronisation of include/parry/online_trajectory.hpp.
#include "parry/online_trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace parry::otg {

void Trajectory::sample(double t, JointVector& q, JointVector& qd, JointVector& qdd) const {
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

OtgResult plan(const JointVector& q0, const JointVector& qd0, const JointVector& qdd0, const JointVector& q_target,
               const JointVector& qd_target, const JointLimits& limits, Trajectory& out) {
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
