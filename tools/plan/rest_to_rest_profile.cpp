#include "plan/rest_to_rest_profile.hpp"

#include <algorithm>
#include <cmath>

#include "parry/bspline.hpp"

namespace parry::plan {
namespace {

constexpr int kFewestControlPoints = 6;   // 3 at rest at each end
constexpr int kMostControlPoints = 48;

ProfileShape make_shape(int n) {
    ProfileShape shape;
    shape.control_point_count = n;
    shape.control_points.assign(static_cast<std::size_t>(n), 0.0);
    // Three repeated points at each end make velocity and acceleration vanish there; the
    // interior points climb linearly, which makes the velocity flat in the middle.
    const int interior = n - 6;
    for (int i = 0; i < n; ++i) {
        double c = 0.0;
        if (i >= n - 3) {
            c = 1.0;
        } else if (i >= 3) {
            c = static_cast<double>(i - 2) / (interior + 1);
        }
        shape.control_points[static_cast<std::size_t>(i)] = c;
    }
    double rows[kMaxSplineControlPoints][kJointCount] = {};
    for (int i = 0; i < n; ++i) rows[i][0] = shape.control_points[static_cast<std::size_t>(i)];
    const BsplineView view{kProfileDegree, n, rows, 1.0};
    JointVector derivative[kMaxSplineControlPoints];
    double* bounds[3] = {&shape.max_velocity, &shape.max_acceleration, &shape.max_jerk};
    for (int order = 1; order <= 3; ++order) {
        const int count = derivative_control_points(view, order, derivative);
        double bound = 0.0;
        for (int i = 0; i < count; ++i) bound = std::max(bound, std::abs(derivative[i][0]));
        *bounds[order - 1] = bound;
    }
    return shape;
}

}  // namespace

RestToRestProfiles::RestToRestProfiles() {
    for (int n = kFewestControlPoints; n <= kMostControlPoints; ++n) shapes_.push_back(make_shape(n));
}

double RestToRestProfiles::duration_for(const ProfileShape& shape, const JointVector& delta,
                                        const JointLimits& limits) const {
    double duration = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        const double d = std::abs(delta[j]);
        if (d == 0.0) continue;
        // s^(k) scales as 1/T^k, so |q^(k)| <= d * bound_k / T^k <= limit_k.
        duration = std::max({duration, d * shape.max_velocity / limits.velocity[j],
                             std::sqrt(d * shape.max_acceleration / limits.acceleration[j]),
                             std::cbrt(d * shape.max_jerk / limits.jerk[j])});
    }
    return duration;
}

RestToRestProfiles::Choice RestToRestProfiles::fastest(const JointVector& delta,
                                                       const JointLimits& limits) const {
    Choice best;
    for (const ProfileShape& shape : shapes_) {
        const double duration = duration_for(shape, delta, limits);
        if (best.shape == nullptr || duration < best.duration) best = Choice{&shape, duration};
    }
    return best;
}

double time_optimal_duration(double d, double v, double a, double j) {
    if (d <= 0.0) return 0.0;
    // Time and distance to reach speed w from rest (and, mirrored, to stop from it): a jerk
    // ramp to full acceleration, a constant-acceleration stretch, a ramp down, or jerk ramps
    // only when w is too low for the acceleration limit to be reached.
    auto ramp_time = [&](double w) { return w * j >= a * a ? w / a + a / j : 2.0 * std::sqrt(w / j); };
    const double t_ramp = ramp_time(v);
    const double d_ramp = 0.5 * v * t_ramp;
    if (2.0 * d_ramp <= d) return 2.0 * t_ramp + (d - 2.0 * d_ramp) / v;  // cruises at v
    // No cruise: the peak speed w solves d = w * ramp_time(w).
    const double w_jerk_only = std::cbrt(0.25 * d * d * j);
    if (w_jerk_only * j < a * a) return 2.0 * ramp_time(w_jerk_only);
    const double w = 0.5 * a * (-a / j + std::sqrt(a * a / (j * j) + 4.0 * d / a));
    return 2.0 * ramp_time(w);
}

double lower_bound_duration(const JointVector& delta, const JointLimits& limits) {
    double bound = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        bound = std::max(bound, time_optimal_duration(std::abs(delta[j]), limits.velocity[j],
                                                      limits.acceleration[j], limits.jerk[j]));
    }
    return bound;
}

}  // namespace parry::plan
