#include "plan/straight_line_planner.hpp"

#include <algorithm>
#include <cmath>

namespace parry::plan {

SegmentCheck check_segment(const JointVector& from, const JointVector& to, const ClearanceFunction& clearance,
                           const SegmentCheckSettings& settings) {
    SegmentCheck result;
    const JointVector delta = to - from;
    const double largest_joint_move = delta.cwiseAbs().maxCoeff();
    // Metres any robot point can move per unit of segment fraction.
    const double sweep_per_fraction = delta.cwiseAbs().dot(settings.reach);
    const double capped_step = largest_joint_move > 0.0 ? settings.max_joint_step / largest_joint_move : 1.0;
    double s = 0.0;
    for (;;) {
        const double d = clearance(from + s * delta);
        ++result.checks;
        if (!(d >= settings.min_clearance)) {
            result.first_contact = s;
            return result;
        }
        if (s >= 1.0) break;
        double step = capped_step;
        if (sweep_per_fraction > 0.0) step = std::min(step, d / sweep_per_fraction);
        s = std::min(1.0, s + step);
    }
    result.free = true;
    return result;
}

StraightTrajectory straight_trajectory(const JointVector& from, const JointVector& to,
                                       const RestToRestProfiles& profiles, const JointLimits& limits) {
    StraightTrajectory trajectory;
    const JointVector delta = to - from;
    const RestToRestProfiles::Choice choice = profiles.fastest(delta, limits);
    trajectory.duration = choice.duration;
    trajectory.control_points.reserve(choice.shape->control_points.size());
    for (double c : choice.shape->control_points) trajectory.control_points.push_back(from + c * delta);
    return trajectory;
}

}  // namespace parry::plan
