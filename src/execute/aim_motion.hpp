#pragma once
// One motion of continuous interception: either a table trajectory (certified offline, from home
// at rest: a first motion) or a generated one — the approach, from wherever the arm is to the
// aimed plate pose, at rest or still moving when resting there would come too late, and after a
// moving arrival the brake that brings the arm to rest beyond it. Generated motions are plans of
// the online trajectory generator (include/parry/online_trajectory.hpp), played one after the
// other. Fixed capacity: a table trajectory's control points are copied in.
#include <algorithm>

#include "parry/bspline.hpp"
#include "parry/online_trajectory.hpp"
#include "parry/table_format.hpp"

namespace parry::execute {

struct AimMotion {
    bool from_table = false;
    otg::Trajectory approach;
    otg::Trajectory brake;  // valid when has_brake
    bool has_brake = false;
    // from_table: the clamped B-spline (table_format.hpp) and when its plate holds the pose.
    int degree = 0;
    int count = 0;
    double points[kMaxSplineControlPoints][kJointCount] = {};
    double spline_duration = 0.0;
    double block_time = 0.0;
    bool reversed = false;  // from_table: played backwards, end to start (the way home)

    // Copies a table trajectory; false (and nothing changed) when its shape is out of range.
    [[nodiscard]] bool set_table(const table::TrajectoryRecord& record, const table::ControlPoint* control_points) {
        if (control_points == nullptr || record.degree < 1 || record.degree > kMaxSplineDegree ||
            record.control_point_count < record.degree + 1 || record.control_point_count > kMaxSplineControlPoints ||
            !(record.duration > 0.0)) {
            return false;
        }
        from_table = true;
        reversed = false;
        has_brake = false;
        degree = record.degree;
        count = record.control_point_count;
        for (int i = 0; i < count; ++i)
            for (int j = 0; j < kJointCount; ++j) points[i][j] = control_points[i].q[j];
        spline_duration = record.duration;
        block_time = record.block_time;
        return true;
    }
    // When the plate holds the aimed pose (s from the start): a moving arrival passes it then.
    [[nodiscard]] double arrival() const { return from_table ? block_time : approach.duration; }
    [[nodiscard]] double duration() const {
        return from_table ? spline_duration : approach.duration + (has_brake ? brake.duration : 0.0);
    }
    // Past the end the arm rests where the motion ends.
    void sample(double t, JointVector& q, JointVector& qd, JointVector& qdd) const {
        if (from_table) {
            // Reversed, q(T - t): a rest-to-rest curve backwards is rest-to-rest within the same limits.
            const BsplineView spline{degree, count, points, spline_duration};
            const double clamped = std::clamp(t, 0.0, spline_duration);
            const double at = reversed ? spline_duration - clamped : clamped;
            const double sign = reversed ? -1.0 : 1.0;
            q = evaluate(spline, at);
            qd = t < spline_duration ? JointVector(sign * evaluate(spline, at, 1)) : JointVector::Zero();
            qdd = t < spline_duration ? evaluate(spline, at, 2) : JointVector::Zero();
        } else if (has_brake && t >= approach.duration) {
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
