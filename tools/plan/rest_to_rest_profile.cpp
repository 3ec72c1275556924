#include "plan/rest_to_rest_profile.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "parry/bspline.hpp"

namespace parry::plan {
namespace {

constexpr int kFewestControlPoints = 6;  // 3 at rest at each end
constexpr int kMostControlPoints = kMaxSplineControlPoints;

// Hull bounds of |s'|, |s''|, |s'''| from the derivative control points.
void set_hull_bounds(ProfileShape& shape) {
    const int n = shape.control_point_count;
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
}

// Three repeated points at each end make velocity and acceleration vanish there; the interior
// points climb linearly, which makes the velocity flat in the middle.
ProfileShape linear_climb_shape(int n) {
    ProfileShape shape;
    shape.control_point_count = n;
    shape.control_points.assign(static_cast<std::size_t>(n), 0.0);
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
    set_hull_bounds(shape);
    return shape;
}

// The S-curve on the spline's own knots. The jerk of a cubic spline is constant on each of its
// n - 3 spans, so a rest-to-rest profile whose phases are whole spans is exactly a spline of the
// family: `ramp` spans of +j, `hold` of 0, `ramp` of -j, `cruise` of 0, then the mirror image.
// Integrating the jerk span by span gives the control points (derivative_control_points run
// backwards). The time-optimal S-curve is this with its phases rounded to whole spans.
ProfileShape s_curve_shape(int ramp, int hold, int cruise) {
    const int n = 4 * ramp + 2 * hold + cruise + kProfileDegree;
    std::vector<double> jerk;
    auto append = [&](int count, double value) { jerk.insert(jerk.end(), static_cast<std::size_t>(count), value); };
    append(ramp, 1.0);
    append(hold, 0.0);
    append(ramp, -1.0);
    append(cruise, 0.0);
    append(ramp, -1.0);
    append(hold, 0.0);
    append(ramp, 1.0);
    auto knot = [&](int i) { return clamped_uniform_knot(i, kProfileDegree, n); };
    std::vector<double> acceleration(static_cast<std::size_t>(n - 2), 0.0),
        velocity(static_cast<std::size_t>(n - 1), 0.0);
    ProfileShape shape;
    shape.control_point_count = n;
    shape.control_points.assign(static_cast<std::size_t>(n), 0.0);
    for (int i = 0; i + 1 < n - 2; ++i) {
        const auto k = static_cast<std::size_t>(i);
        acceleration[k + 1] = acceleration[k] + jerk[k] * (knot(i + 4) - knot(i + 3));
    }
    for (int i = 0; i + 1 < n - 1; ++i) {
        const auto k = static_cast<std::size_t>(i);
        velocity[k + 1] = velocity[k] + acceleration[k] * (knot(i + 4) - knot(i + 2)) / 2.0;
    }
    for (int i = 0; i + 1 < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        shape.control_points[k + 1] = shape.control_points[k] + velocity[k] * (knot(i + 4) - knot(i + 1)) / 3.0;
    }
    const double distance = shape.control_points.back();
    for (double& c : shape.control_points) c /= distance;
    // Exactly at rest at the end, whatever the rounding (the start is exact).
    for (int i = 1; i <= 3; ++i) shape.control_points[static_cast<std::size_t>(n - i)] = 1.0;
    set_hull_bounds(shape);
    return shape;
}

// duration_for grows with each hull bound, so a shape no better in any bound than another is
// never the only fastest one: keep the Pareto front (of equal shapes, the first).
std::vector<ProfileShape> pareto_front(std::vector<ProfileShape> shapes) {
    auto no_worse = [](const ProfileShape& a, const ProfileShape& b) {
        return a.max_velocity <= b.max_velocity && a.max_acceleration <= b.max_acceleration && a.max_jerk <= b.max_jerk;
    };
    std::vector<bool> dominated(shapes.size(), false);
    for (std::size_t i = 0; i < shapes.size(); ++i) {
        for (std::size_t k = 0; k < shapes.size() && !dominated[i]; ++k) {
            if (k == i || dominated[k] || !no_worse(shapes[k], shapes[i])) continue;
            dominated[i] = k < i || !no_worse(shapes[i], shapes[k]);
        }
    }
    std::vector<ProfileShape> front;
    for (std::size_t i = 0; i < shapes.size(); ++i)
        if (!dominated[i]) front.push_back(std::move(shapes[i]));
    return front;
}

}  // namespace

RestToRestProfiles::RestToRestProfiles() {
    std::vector<ProfileShape> shapes;
    for (int n = kFewestControlPoints; n <= kMostControlPoints; ++n) shapes.push_back(linear_climb_shape(n));
    const int most_spans = kMostControlPoints - kProfileDegree;
    for (int ramp = 1; 4 * ramp <= most_spans; ++ramp)
        for (int hold = 0; 4 * ramp + 2 * hold <= most_spans; ++hold)
            for (int cruise = 0; 4 * ramp + 2 * hold + cruise <= most_spans; ++cruise)
                shapes.push_back(s_curve_shape(ramp, hold, cruise));
    shapes_ = pareto_front(std::move(shapes));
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

RestToRestProfiles::Choice RestToRestProfiles::fastest(const JointVector& delta, const JointLimits& limits,
                                                       int max_control_points) const {
    // duration_for, with the joints' maxima taken once: T = max(kv V, sqrt(ka A), cbrt(kj J)).
    double kv = 0.0, ka = 0.0, kj = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        const double d = std::abs(delta[j]);
        kv = std::max(kv, d / limits.velocity[j]);
        ka = std::max(ka, d / limits.acceleration[j]);
        kj = std::max(kj, d / limits.jerk[j]);
    }
    Choice best;
    for (const ProfileShape& shape : shapes_) {
        if (shape.control_point_count > max_control_points) continue;
        // Cheap rejections first (squares and cubes instead of roots).
        const double velocity_time = kv * shape.max_velocity;
        if (best.shape != nullptr && velocity_time >= best.duration) continue;
        const double acceleration_square = ka * shape.max_acceleration;
        if (best.shape != nullptr && acceleration_square >= best.duration * best.duration) continue;
        const double jerk_cube = kj * shape.max_jerk;
        if (best.shape != nullptr && jerk_cube >= best.duration * best.duration * best.duration) continue;
        const double duration = std::max({velocity_time, std::sqrt(acceleration_square), std::cbrt(jerk_cube)});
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
        bound = std::max(bound, time_optimal_duration(std::abs(delta[j]), limits.velocity[j], limits.acceleration[j],
                                                      limits.jerk[j]));
    }
    return bound;
}

}  // namespace parry::plan

namespace parry::plan {

double straight_optimal_duration(const JointVector& delta, const JointLimits& limits) {
    double v = 0.0, a = 0.0, j = 0.0;  // the unit move's limits: min over joints of limit / |delta|
    bool first = true;
    for (int k = 0; k < kJointCount; ++k) {
        const double d = std::abs(delta[k]);
        if (d == 0.0) continue;
        const double vk = limits.velocity[k] / d, ak = limits.acceleration[k] / d, jk = limits.jerk[k] / d;
        v = first ? vk : std::min(v, vk);
        a = first ? ak : std::min(a, ak);
        j = first ? jk : std::min(j, jk);
        first = false;
    }
    return first ? 0.0 : time_optimal_duration(1.0, v, a, j);
}

}  // namespace parry::plan
