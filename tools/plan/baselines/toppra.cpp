#include "plan/baselines/toppra.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace parry::plan {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kBisections = 60;

struct Interval {
    double lo = -kInfinity, hi = kInfinity;
    void intersect(double a, double b) {
        lo = std::max(lo, a);
        hi = std::min(hi, b);
    }
    [[nodiscard]] bool empty() const { return lo > hi; }
};

// The u interval allowed by the acceleration limits at a grid point for a given x.
Interval acceleration_interval(const JointVector& dq, const JointVector& ddq, double x, const JointLimits& limits) {
    Interval u;
    for (int j = 0; j < kJointCount; ++j) {
        const double a = dq[j], b = ddq[j] * x, bound = limits.acceleration[j];
        if (std::abs(a) < 1e-12) {
            if (std::abs(b) > bound) return Interval{1.0, -1.0};
            continue;
        }
        const double u1 = (-bound - b) / a, u2 = (bound - b) / a;
        u.intersect(std::min(u1, u2), std::max(u1, u2));
    }
    return u;
}

double velocity_bound(const JointVector& dq, const JointLimits& limits) {
    double x = kInfinity;
    for (int j = 0; j < kJointCount; ++j) {
        if (std::abs(dq[j]) > 1e-12) x = std::min(x, std::pow(limits.velocity[j] / std::abs(dq[j]), 2));
    }
    return x;
}

// Natural cubic spline through (s_k, y_k): second derivatives at the knots (Thomas algorithm).
std::vector<double> natural_second_derivatives(const std::vector<double>& s, const std::vector<double>& y) {
    const std::size_t n = s.size();
    std::vector<double> m(n, 0.0);
    if (n < 3) return m;
    std::vector<double> diag(n, 1.0), upper(n, 0.0), rhs(n, 0.0), lower(n, 0.0);
    for (std::size_t i = 1; i + 1 < n; ++i) {
        const double h0 = s[i] - s[i - 1], h1 = s[i + 1] - s[i];
        lower[i] = h0;
        diag[i] = 2.0 * (h0 + h1);
        upper[i] = h1;
        rhs[i] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
    }
    for (std::size_t i = 1; i < n; ++i) {
        const double w = lower[i] / diag[i - 1];
        diag[i] -= w * upper[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
    return m;
}

}  // namespace

JointVector TimedPath::at(double t) const {
    if (time.empty()) return JointVector::Zero();
    if (t <= 0.0) return q.front();
    if (t >= time.back()) return q.back();
    const auto it = std::upper_bound(time.begin(), time.end(), t);
    const std::size_t i = static_cast<std::size_t>(it - time.begin());
    const double w = (t - time[i - 1]) / (time[i] - time[i - 1]);
    return (1.0 - w) * q[i - 1] + w * q[i];
}

TimedPath toppra(const std::vector<double>& s, const std::vector<JointVector>& q, const std::vector<JointVector>& dq,
                 const std::vector<JointVector>& ddq, const JointLimits& limits) {
    TimedPath out;
    const std::size_t n = s.size();
    if (n < 2) return out;
    // Backward pass: x_max[i], the largest x from which rest at the end stays reachable.
    std::vector<double> x_max(n, 0.0);
    for (std::size_t i = n - 1; i-- > 0;) {
        const double delta = s[i + 1] - s[i];
        auto feasible = [&](double x) {
            Interval u = acceleration_interval(dq[i], ddq[i], x, limits);
            u.intersect(-x / (2.0 * delta), (x_max[i + 1] - x) / (2.0 * delta));
            return !u.empty();
        };
        if (!feasible(0.0)) return out;  // not controllable
        double lo = 0.0, hi = std::min(velocity_bound(dq[i], limits), 1e4);
        if (feasible(hi)) {
            x_max[i] = hi;
            continue;
        }
        for (int k = 0; k < kBisections; ++k) {
            const double mid = 0.5 * (lo + hi);
            (feasible(mid) ? lo : hi) = mid;
        }
        x_max[i] = lo;
    }
    // Forward pass from rest: the greatest acceleration that stays controllable.
    std::vector<double> x(n, 0.0), u(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
        const double delta = s[i + 1] - s[i];
        Interval allowed = acceleration_interval(dq[i], ddq[i], x[i], limits);
        allowed.intersect(-x[i] / (2.0 * delta), (x_max[i + 1] - x[i]) / (2.0 * delta));
        // Bisection leaves x_max a hair inside the true set; never fail on rounding.
        u[i] = allowed.empty() ? (x_max[i + 1] - x[i]) / (2.0 * delta) : allowed.hi;
        x[i + 1] = std::clamp(x[i] + 2.0 * delta * u[i], 0.0, x_max[i + 1]);
        u[i] = (x[i + 1] - x[i]) / (2.0 * delta);
    }
    out.time.assign(n, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i) {
        const double speed = std::sqrt(x[i]) + std::sqrt(x[i + 1]);
        if (!(speed > 0.0)) return TimedPath{};  // stuck: no motion possible
        out.time[i + 1] = out.time[i] + 2.0 * (s[i + 1] - s[i]) / speed;
    }
    out.q = q;
    out.qd.resize(n);
    out.qdd.resize(n);
    for (std::size_t i = 0; i < n; ++i) out.qd[i] = dq[i] * std::sqrt(x[i]);
    for (std::size_t i = 0; i + 1 < n; ++i) out.qdd[i] = dq[i] * u[i] + ddq[i] * x[i];
    out.qdd[n - 1] = out.qdd[n - 2];
    return out;
}

TimedPath parameterise_spline(const std::vector<JointVector>& waypoints, const JointLimits& limits,
                              const ToppraSettings& settings) {
    std::vector<JointVector> points;
    for (const JointVector& w : waypoints) {
        if (points.empty() || (w - points.back()).norm() > 1e-9) points.push_back(w);
    }
    if (points.size() < 2) return {};
    std::vector<double> knots(points.size(), 0.0);
    for (std::size_t k = 1; k < points.size(); ++k) knots[k] = knots[k - 1] + (points[k] - points[k - 1]).norm();
    std::vector<std::vector<double>> second(kJointCount);
    for (int j = 0; j < kJointCount; ++j) {
        std::vector<double> y(points.size());
        for (std::size_t k = 0; k < points.size(); ++k) y[k] = points[k][j];
        second[static_cast<std::size_t>(j)] = natural_second_derivatives(knots, y);
    }
    const int N = std::max(settings.grid_points, 2);
    std::vector<double> s(static_cast<std::size_t>(N) + 1);
    std::vector<JointVector> q(s.size()), dq(s.size()), ddq(s.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        s[i] = knots.back() * static_cast<double>(i) / N;
        while (k + 2 < knots.size() && s[i] > knots[k + 1]) ++k;
        const double h = knots[k + 1] - knots[k];
        const double a = (knots[k + 1] - s[i]) / h, b = (s[i] - knots[k]) / h;
        for (int j = 0; j < kJointCount; ++j) {
            const double m0 = second[static_cast<std::size_t>(j)][k], m1 = second[static_cast<std::size_t>(j)][k + 1];
            const double y0 = points[k][j], y1 = points[k + 1][j];
            q[i][j] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
            dq[i][j] = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
            ddq[i][j] = a * m0 + b * m1;
        }
    }
    return toppra(s, q, dq, ddq, limits);
}

TimedPath parameterise_polyline(const std::vector<JointVector>& waypoints, const JointLimits& limits,
                                const ToppraSettings& settings) {
    TimedPath out;
    double total = 0.0;
    for (std::size_t k = 1; k < waypoints.size(); ++k) total += (waypoints[k] - waypoints[k - 1]).norm();
    if (!(total > 0.0)) return out;
    for (std::size_t k = 1; k < waypoints.size(); ++k) {
        const double length = (waypoints[k] - waypoints[k - 1]).norm();
        if (!(length > 0.0)) continue;
        const int N = std::max(2, static_cast<int>(settings.grid_points * length / total));
        const JointVector direction = (waypoints[k] - waypoints[k - 1]) / length;
        std::vector<double> s(static_cast<std::size_t>(N) + 1);
        std::vector<JointVector> q(s.size()), dq(s.size(), direction), ddq(s.size(), JointVector::Zero());
        for (std::size_t i = 0; i < s.size(); ++i) {
            s[i] = length * static_cast<double>(i) / N;
            q[i] = waypoints[k - 1] + s[i] * direction;
        }
        const TimedPath piece = toppra(s, q, dq, ddq, limits);
        if (!piece.ok()) return TimedPath{};
        const double offset = out.duration();
        const std::size_t first = out.time.empty() ? 0 : 1;  // the joint vertex once
        for (std::size_t i = first; i < piece.time.size(); ++i) {
            out.time.push_back(offset + piece.time[i]);
            out.q.push_back(piece.q[i]);
            out.qd.push_back(piece.qd[i]);
            out.qdd.push_back(piece.qdd[i]);
        }
    }
    return out;
}

}  // namespace parry::plan
