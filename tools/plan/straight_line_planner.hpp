#pragma once
// The straight-line planner: for one goal configuration, the minimum-time rest-to-rest trajectory along the
// straight joint-space segment from home (rest_to_rest_profile.hpp), rejected if any point of
// the segment collides.
//
// Collision checking is certified, not just sampled: at a configuration with clearance d, no
// robot point can move farther than sum_j |dq_j| * reach_j while the joints move by dq, so the
// next check may be that far along the segment and nothing in between can touch. Steps are also
// capped so that no joint moves more than max_joint_step between two checks.
#include <functional>
#include <vector>

#include "parry/joints.hpp"
#include "plan/rest_to_rest_profile.hpp"

namespace parry::plan {

// Clearance of the robot and shield at a configuration, in metres; 0 when in collision.
using ClearanceFunction = std::function<double(const JointVector&)>;

struct SegmentCheckSettings {
    JointVector reach = JointVector::Constant(2.0);  // m, bound on any distal point's distance from joint j
    double max_joint_step = 0.02;                    // rad
    double min_clearance = 1e-3;                     // m, below this counts as contact
};

struct SegmentCheck {
    bool free = false;
    double first_contact = 0.0;  // fraction along the segment of the first failing check
    int checks = 0;
};

[[nodiscard]] SegmentCheck check_segment(const JointVector& from, const JointVector& to,
                                         const ClearanceFunction& clearance, const SegmentCheckSettings& settings);

struct StraightTrajectory {
    std::vector<JointVector> control_points;  // degree kProfileDegree, clamped uniform knots
    double duration = 0.0;
};

[[nodiscard]] StraightTrajectory straight_trajectory(const JointVector& from, const JointVector& to,
                                                     const RestToRestProfiles& profiles, const JointLimits& limits);

}  // namespace parry::plan
