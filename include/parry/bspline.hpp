#pragma once
// Clamped B-splines with uniform interior knots over [0, duration]: the trajectory shape the
// table stores and the firmware streams. Shared by host and firmware so they evaluate the same
// curve. Firmware-grade: fixed capacity, no allocation.
//
// Degree p, n control points: normalised knots u_0..u_{n+p} are 0 (p+1 times), i/(n-p) for
// i = 1..n-p-1, then 1 (p+1 times). The curve starts at the first control point and ends at the
// last; with the first (and last) k+1 points equal, derivatives 1..k vanish there.

#include "parry/joints.hpp"

namespace parry {

inline constexpr int kMaxSplineControlPoints = 64;
inline constexpr int kMaxSplineDegree = 7;

// The normalised knot u_i of a clamped uniform knot vector.
[[nodiscard]] inline double clamped_uniform_knot(int i, int degree, int count) {
    const int spans = count - degree;
    if (i <= degree) return 0.0;
    if (i >= count) return 1.0;
    return static_cast<double>(i - degree) / spans;
}

struct BsplineView {
    int degree = 0;
    int count = 0;
    const double (*points)[kJointCount] = nullptr;  // count rows of joint values, rad
    double duration = 0.0;                          // s

    [[nodiscard]] bool valid() const {
        return degree >= 1 && degree <= kMaxSplineDegree && count >= degree + 1 && count <= kMaxSplineControlPoints &&
               points != nullptr && duration > 0.0;
    }
};

// Control points of the `order`-th derivative with respect to normalised time u in [0, 1].
// Its knots are the original ones without the first and last `order` (a clamped uniform vector
// of degree p - order over the same spans). Returns the new count; 0 when order > degree.
int derivative_control_points(const BsplineView& spline, int order, JointVector* out);

// The `order`-th time derivative (0 = position) at time t, clamped to [0, duration].
[[nodiscard]] JointVector evaluate(const BsplineView& spline, double t, int order = 0);

}  // namespace parry
