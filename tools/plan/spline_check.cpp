#include "plan/spline_check.hpp"

#include <algorithm>

#include "parry/bspline.hpp"

namespace parry::plan {

SplineCheck check_spline(const SplineTrajectory& trajectory, const ClearanceFunction& clearance,
                         const SegmentCheckSettings& settings) {
    SplineCheck result;
    const int n = static_cast<int>(trajectory.control_points.size());
    double rows[kMaxSplineControlPoints][kJointCount];
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < kJointCount; ++j) rows[i][j] = trajectory.control_points[static_cast<std::size_t>(i)][j];
    const BsplineView view{3, n, rows, trajectory.duration};
    // Velocity hull in normalised time, then per second.
    JointVector derivative[kMaxSplineControlPoints];
    const int count = derivative_control_points(view, 1, derivative);
    JointVector speed = JointVector::Zero();
    for (int i = 0; i < count; ++i) speed = speed.cwiseMax(derivative[i].cwiseAbs());
    speed /= trajectory.duration;
    const double sweep_rate = speed.dot(settings.reach);  // m/s, bound on any robot point's speed
    const double fastest_joint = speed.maxCoeff();
    const double capped_step = fastest_joint > 0.0 ? settings.max_joint_step / fastest_joint : trajectory.duration;
    double t = 0.0;
    for (;;) {
        const double d = clearance(evaluate(view, t));
        ++result.checks;
        if (!(d >= settings.min_clearance)) {
            result.first_contact = t;
            return result;
        }
        if (t >= trajectory.duration) break;
        double step = capped_step;
        if (sweep_rate > 0.0) step = std::min(step, d / sweep_rate);
        t = std::min(trajectory.duration, t + step);
    }
    result.free = true;
    return result;
}

}  // namespace parry::plan
