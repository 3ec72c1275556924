// The B-spline evaluation of include/parry/bspline.hpp.
#include "parry/bspline.hpp"

#include <algorithm>

namespace parry {

int derivative_control_points(const BsplineView& spline, int order, JointVector* out) {
    const int p = spline.degree;
    const int n = spline.count;
    if (order > p) return 0;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < kJointCount; ++j) out[i][j] = spline.points[i][j];
    }
    int count = n;
    for (int d = 1; d <= order; ++d) {
        const int degree = p - d + 1;  // degree of the curve being differentiated
        for (int i = 0; i + 1 < count; ++i) {
            // Knots of the level d-1 curve are the original shifted by d-1.
            const double span =
                clamped_uniform_knot(i + degree + 1 + d - 1, p, n) - clamped_uniform_knot(i + 1 + d - 1, p, n);
            if (span > 0.0) {
                out[i] = (degree / span) * (out[i + 1] - out[i]);
            } else {
                out[i].setZero();
            }
        }
        --count;
    }
    return count;
}

JointVector evaluate(const BsplineView& spline, double t, int order) {
    if (!spline.valid() || order > spline.degree) return JointVector::Zero();
    JointVector work[kMaxSplineControlPoints];
    const int count = derivative_control_points(spline, order, work);
    const int p = spline.degree - order;
    const int n = spline.count;
    const double u = std::clamp(t / spline.duration, 0.0, 1.0);
    // Knot of the derivative curve: original index shifted by `order`.
    auto knot = [&](int i) { return clamped_uniform_knot(i + order, spline.degree, n); };
    // The span k with knot(k) <= u < knot(k+1), p <= k <= count-1.
    int k = p;
    while (k < count - 1 && u >= knot(k + 1)) ++k;
    JointVector d[kMaxSplineDegree + 1];
    for (int j = 0; j <= p; ++j) d[j] = work[j + k - p];
    for (int r = 1; r <= p; ++r) {
        for (int j = p; j >= r; --j) {
            const double lo = knot(j + k - p);
            const double hi = knot(j + 1 + k - r);
            const double alpha = hi > lo ? (u - lo) / (hi - lo) : 0.0;
            d[j] = (1.0 - alpha) * d[j - 1] + alpha * d[j];
        }
    }
    double time_scale = 1.0;
    for (int i = 0; i < order; ++i) time_scale /= spline.duration;
    return d[p] * time_scale;
}

}  // namespace parry
