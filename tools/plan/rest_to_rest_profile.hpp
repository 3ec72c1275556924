#pragma once
// The straight-line planner's time law: a straight joint-space segment q(t) = q0 + (q1 - q0) s(t / T), where
// s is a normalised clamped cubic B-spline profile from 0 to 1 that starts and ends at rest
// (zero velocity and acceleration). All joints share s, so the path stays on the segment and the
// trajectory is itself a clamped B-spline in joint space with control points q0 + (q1 - q0) c_i.
//
// Limits hold everywhere, not only at samples: by the convex-hull property, |s^(k)| is bounded
// by the largest |control point| of the k-th derivative spline, so bounding those bounds the
// whole curve. The family is indexed by the control-point count n: few points suit short,
// jerk-limited moves; many points give a long constant-velocity plateau for long moves. The
// planner picks the n whose hull bounds give the shortest duration.
#include <vector>

#include "parry/bspline.hpp"
#include "parry/joints.hpp"

namespace parry::plan {

inline constexpr int kProfileDegree = 3;

struct ProfileShape {
    int control_point_count = 0;
    std::vector<double> control_points;  // c_0..c_{n-1}, from 0 to 1
    double max_velocity = 0.0;           // hull bound of |ds/du|
    double max_acceleration = 0.0;       // of |d2s/du2|
    double max_jerk = 0.0;               // of |d3s/du3|
};

class RestToRestProfiles {
public:
    RestToRestProfiles();  // builds the family once

    struct Choice {
        const ProfileShape* shape = nullptr;
        double duration = 0.0;  // s
    };
    // The shortest duration over the family for which the move q0 -> q1 respects every limit.
    // Only shapes of at most max_control_points points take part.
    [[nodiscard]] Choice fastest(const JointVector& delta, const JointLimits& limits,
                                 int max_control_points = kMaxSplineControlPoints) const;
    [[nodiscard]] double duration_for(const ProfileShape& shape, const JointVector& delta,
                                      const JointLimits& limits) const;
    [[nodiscard]] const std::vector<ProfileShape>& shapes() const { return shapes_; }

private:
    std::vector<ProfileShape> shapes_;
};

// The time-optimal rest-to-rest duration of one joint moving by d under velocity v,
// acceleration a and jerk j limits (the classic seven-phase S-curve).
[[nodiscard]] double time_optimal_duration(double d, double v, double a, double j);

// The slowest joint's time-optimal duration: a lower bound for any trajectory of this move,
// whatever its shape (used to report how close v1's spline family gets).
[[nodiscard]] double lower_bound_duration(const JointVector& delta, const JointLimits& limits);

// The time-optimal duration of the move along the straight segment (all joints sharing one
// profile): the S-curve of the unit move under the tightest of each joint's limits scaled by
// 1 / |delta_j|. No straight trajectory is faster; it exceeds lower_bound_duration when
// different joints bind different limits.
[[nodiscard]] double straight_optimal_duration(const JointVector& delta, const JointLimits& limits);

}  // namespace parry::plan
