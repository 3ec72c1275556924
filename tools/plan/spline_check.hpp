#pragma once
// Certified collision check of a whole B-spline trajectory, in time: with clearance d at q(t),
// no robot point can move farther than sum_j reach_j * |q_j'|max * dt in the next dt (|q_j'|max
// from the velocity hull of the spline), so the next check may be d / that rate later and nothing
// in between can touch. Steps are also capped so no joint moves more than max_joint_step between
// two checks. The same guarantee as check_segment, for curved paths.
#include "plan/insat_trajopt.hpp"
#include "plan/straight_line_planner.hpp"

namespace parry::plan {

struct SplineCheck {
    bool free = false;
    double first_contact = 0.0;  // s, time of the first failing check
    int checks = 0;
};

[[nodiscard]] SplineCheck check_spline(const SplineTrajectory& trajectory, const ClearanceFunction& clearance,
                                       const SegmentCheckSettings& settings);

}  // namespace parry::plan
