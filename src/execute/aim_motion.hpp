#pragma once
// One motion of continuous interception: the approach, from wherever the arm is to the aimed
// plate pose — at rest, or still moving when resting there would come too late — and, after a
// moving arrival, the brake that brings the arm to rest beyond it. Both are plans of the online
// trajectory generator (include/parry/online_trajectory.hpp), played one after the other.
#include "parry/online_trajectory.hpp"

namespace parry::execute {

struct AimMotion {
    otg::Trajectory approach;
    otg::Trajectory brake;  // valid when has_brake
    bool has_brake = false;

    [[nodiscard]] double duration() const { return approach.duration + (has_brake ? brake.duration : 0.0); }
    // Past the end the arm rests where the motion ends.
    void sample(double t, JointVector& q, JointVector& qd, JointVector& qdd) const {
        if (has_brake && t >= approach.duration) {
            brake.sample(std::min(t - approach.duration, brake.duration), q, qd, qdd);
        } else {
            approach.sample(has_brake ? t : std::min(t, approach.duration), q, qd, qdd);
        }
    }
    [[nodiscard]] JointVector end() const {
        JointVector q, qd, qdd;
        sample(duration(), q, qd, qdd);
        return q;
    }
};

}  // namespace parry::execute
