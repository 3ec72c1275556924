#include "plan/insat_trajopt.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "parry/bspline.hpp"
#include "plan/dense_qp.hpp"

namespace parry::plan {
namespace {

constexpr int kDegree = 3;
constexpr int kRestPoints = 3;  // equal control points at each end: velocity and acceleration 0
constexpr int kMaxBisections = 14;
// A QP answer counts as feasible at T when its exact duration is within this of T: ADMM stops
// a little outside the constraints, and the exact duration is what is kept anyway.
constexpr double kAcceptSlack = 0.004;
constexpr double kPolygonWeight = 1e-3;  // small: the objective only picks among feasible splines
constexpr double kQpTolerance = 1e-4;

// The (n - order) x n matrix taking control points to the control points of the order-th
// derivative in normalised time (the recurrence of parry::derivative_control_points).
Eigen::MatrixXd derivative_matrix(int n, int order) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(n, n);
    int count = n;
    for (int d = 1; d <= order; ++d) {
        const int degree = kDegree - d + 1;
        Eigen::MatrixXd next = Eigen::MatrixXd::Zero(count - 1, n);
        for (int i = 0; i + 1 < count; ++i) {
            const double span =
                clamped_uniform_knot(i + degree + d, kDegree, n) - clamped_uniform_knot(i + d, kDegree, n);
            if (span > 0.0) next.row(i) = (degree / span) * (m.row(i + 1) - m.row(i));
        }
        m = std::move(next);
        --count;
    }
    return m;
}

// B-spline basis values at normalised time u: row r of the result is q(u) = row * P.
Eigen::RowVectorXd basis_row(int n, double u) {
    Eigen::RowVectorXd row(n);
    double rows[kMaxSplineControlPoints][kJointCount];
    for (int first = 0; first < n; first += kJointCount) {
        for (int i = 0; i < n; ++i)
            for (int c = 0; c < kJointCount; ++c) rows[i][c] = (i == first + c) ? 1.0 : 0.0;
        const JointVector values = evaluate(BsplineView{kDegree, n, rows, 1.0}, u);
        for (int c = 0; c < kJointCount && first + c < n; ++c) row[first + c] = values[c];
    }
    return row;
}

double greville(int i, int n) {
    double sum = 0.0;
    for (int k = 1; k <= kDegree; ++k) sum += clamped_uniform_knot(i + k, kDegree, n);
    return sum / kDegree;
}

// Where along [0, 1] the spline should pass each waypoint: the time a rest-to-rest trapezoid
// in "cruise time" (each segment's max_j |dq_j| / v_j, at unit speed) reaches it, the ramps
// taking v/a of the slowest-accelerating joint. Short first and last segments thus get the
// time the arm needs to get going.
std::vector<double> waypoint_fractions(const std::vector<JointVector>& waypoints, const JointLimits& limits) {
    std::vector<double> lambda(waypoints.size(), 0.0);
    for (std::size_t k = 1; k < waypoints.size(); ++k)
        lambda[k] =
            lambda[k - 1] + ((waypoints[k] - waypoints[k - 1]).cwiseAbs().cwiseQuotient(limits.velocity)).maxCoeff();
    const double total = lambda.back();
    std::vector<double> s(waypoints.size(), 0.0);
    if (total <= 0.0) return s;
    const double alpha = (limits.acceleration.cwiseQuotient(limits.velocity)).minCoeff();  // 1/s
    const double ramp_length = 1.0 / (2.0 * alpha);  // distance covered while reaching unit speed
    double duration = 0.0, peak = 1.0;
    if (total >= 2.0 * ramp_length) {
        duration = total + 1.0 / alpha;
    } else {
        peak = std::sqrt(alpha * total);
        duration = 2.0 * peak / alpha;
    }
    const double ramp = peak * peak / (2.0 * alpha);
    auto time_at = [&](double l) {
        if (l <= ramp) return std::sqrt(2.0 * l / alpha);
        if (l >= total - ramp) return duration - std::sqrt(2.0 * std::max(0.0, total - l) / alpha);
        return peak / alpha + (l - ramp) / peak;
    };
    for (std::size_t k = 0; k < waypoints.size(); ++k) s[k] = std::clamp(time_at(lambda[k]) / duration, 0.0, 1.0);
    s.back() = 1.0;
    return s;
}

// Per joint, the smallest duration at which its hull bounds meet its limits.
JointVector joint_durations(const std::vector<JointVector>& control_points, const JointLimits& limits) {
    const int n = static_cast<int>(control_points.size());
    double rows[kMaxSplineControlPoints][kJointCount];
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < kJointCount; ++j) rows[i][j] = control_points[static_cast<std::size_t>(i)][j];
    const BsplineView view{kDegree, n, rows, 1.0};
    JointVector derivative[kMaxSplineControlPoints];
    const JointVector* limit[3] = {&limits.velocity, &limits.acceleration, &limits.jerk};
    JointVector duration = JointVector::Zero();
    for (int order = 1; order <= 3; ++order) {
        const int count = derivative_control_points(view, order, derivative);
        JointVector hull = JointVector::Zero();
        for (int i = 0; i < count; ++i) hull = hull.cwiseMax(derivative[i].cwiseAbs());
        for (int j = 0; j < kJointCount; ++j)
            duration[j] = std::max(duration[j], std::pow(hull[j] / (*limit[order - 1])[j], 1.0 / order));
    }
    return duration;
}

}  // namespace

JointVector SplineTrajectory::at(double t, int order) const {
    double rows[kMaxSplineControlPoints][kJointCount];
    const int n = static_cast<int>(control_points.size());
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < kJointCount; ++j) rows[i][j] = control_points[static_cast<std::size_t>(i)][j];
    return evaluate(BsplineView{kDegree, n, rows, duration}, t, order);
}

double path_length(const SplineTrajectory& trajectory) {
    constexpr int kSamples = 128;
    double length = 0.0;
    JointVector previous = trajectory.at(0.0);
    for (int k = 1; k <= kSamples; ++k) {
        const JointVector q = trajectory.at(trajectory.duration * k / kSamples);
        length += (q - previous).norm();
        previous = q;
    }
    return length;
}

TrajectoryOptimizer::TrajectoryOptimizer(const JointLimits& limits, const TrajOptSettings& settings)
    : limits_(limits), settings_(settings) {}

double TrajectoryOptimizer::shortest_duration(const std::vector<JointVector>& control_points) const {
    return joint_durations(control_points, limits_).maxCoeff();
}

TrajectoryOptimizer::Result TrajectoryOptimizer::optimize(const std::vector<JointVector>& waypoints,
                                                          const SplineTrajectory* warm_start) const {
    Result result;
    if (waypoints.size() < 2) return result;
    const int K = static_cast<int>(waypoints.size()) - 1;
    const JointVector& start = waypoints.front();
    const JointVector& goal = waypoints.back();
    const std::vector<double> fractions = waypoint_fractions(waypoints, limits_);

    const RestToRestProfiles::Choice straight = profiles_.fastest(goal - start, limits_, settings_.max_control_points);
    // At least the straight-line planner's count for the same straight move (so a straight move can only do
    // better: it starts from v1's trajectory), two more per interior waypoint.
    const int n = std::clamp(
        std::max(straight.shape->control_point_count, K > 1 ? settings_.min_control_points + 2 * (K - 1) : 0),
        2 * kRestPoints, settings_.max_control_points);
    const bool start_from_v1 = K == 1 && warm_start == nullptr && n == straight.shape->control_point_count;
    const int m = n - 2 * kRestPoints;  // free control points per joint

    // Rows: derivative control points of orders 1..3, then the interior waypoints.
    const Eigen::MatrixXd D1 = derivative_matrix(n, 1), D2 = derivative_matrix(n, 2), D3 = derivative_matrix(n, 3);
    const int rows1 = n - 1, rows2 = n - 2, rows3 = n - 3, rows_w = K - 1;
    Eigen::MatrixXd A_full(rows1 + rows2 + rows3 + rows_w, n);
    A_full << D1, D2, D3, Eigen::MatrixXd::Zero(rows_w, n);
    for (int k = 1; k < K; ++k)
        A_full.row(rows1 + rows2 + rows3 + k - 1) = basis_row(n, fractions[static_cast<std::size_t>(k)]);
    const Eigen::MatrixXd A = A_full.middleCols(kRestPoints, m);
    const Eigen::MatrixXd D1_free = D1.middleCols(kRestPoints, m);
    const Eigen::MatrixXd H = kPolygonWeight * D1_free.transpose() * D1_free;
    const DenseQp qp(H, A);

    // Per joint: the fixed control points' share of every row and of the objective.
    std::vector<Eigen::VectorXd> offset(kJointCount), linear(kJointCount);
    for (int j = 0; j < kJointCount; ++j) {
        Eigen::VectorXd fixed = Eigen::VectorXd::Zero(n);
        fixed.head(kRestPoints).setConstant(start[j]);
        fixed.tail(kRestPoints).setConstant(goal[j]);
        offset[j] = A_full * fixed;
        linear[j] = kPolygonWeight * D1_free.transpose() * (D1 * fixed);
    }

    auto full_points = [&](const std::vector<Eigen::VectorXd>& free) {
        std::vector<JointVector> points(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) {
            JointVector q;
            for (int j = 0; j < kJointCount; ++j) {
                if (i < kRestPoints)
                    q[j] = start[j];
                else if (i >= n - kRestPoints)
                    q[j] = goal[j];
                else
                    q[j] = free[static_cast<std::size_t>(j)][i - kRestPoints];
            }
            points[static_cast<std::size_t>(i)] = q;
        }
        return points;
    };
    auto keep = [&](std::vector<JointVector> points) {
        SplineTrajectory spline;
        spline.control_points = std::move(points);
        spline.duration = shortest_duration(spline.control_points);
        if (!(spline.duration > 0.0)) return;
        spline.path_length = path_length(spline);
        spline.cost = spline.duration + settings_.path_length_weight * spline.path_length;
        result.iterates.push_back(std::move(spline));
    };

    // Warm start: the parent's spline, re-timed so it ends at the parent's waypoint, then a
    // straight run to the new waypoint; a direct move, the straight-line planner's trajectory; otherwise the
    // waypoint polyline, sampled at the Greville abscissae (which reproduces a straight line exactly).
    const double parent_fraction = fractions[static_cast<std::size_t>(K - 1)];
    auto polyline = [&](double s) {
        std::size_t k = 1;
        while (k < fractions.size() - 1 && s > fractions[k]) ++k;
        const double span = fractions[k] - fractions[k - 1];
        const double w = span > 0.0 ? std::clamp((s - fractions[k - 1]) / span, 0.0, 1.0) : 1.0;
        return JointVector((1.0 - w) * waypoints[k - 1] + w * waypoints[k]);
    };
    std::vector<Eigen::VectorXd> free(kJointCount, Eigen::VectorXd(m));
    for (int i = 0; i < m; ++i) {
        const double s = greville(i + kRestPoints, n);
        JointVector q;
        if (warm_start != nullptr && s <= parent_fraction && parent_fraction > 0.0) {
            q = warm_start->at(s / parent_fraction * warm_start->duration);
        } else if (warm_start != nullptr) {
            const double w = (s - parent_fraction) / (1.0 - parent_fraction);
            q = (1.0 - w) * waypoints[static_cast<std::size_t>(K - 1)] + w * goal;
        } else if (start_from_v1) {
            q = start + straight.shape->control_points[static_cast<std::size_t>(i + kRestPoints)] * (goal - start);
        } else {
            q = polyline(s);
        }
        for (int j = 0; j < kJointCount; ++j) free[static_cast<std::size_t>(j)][i] = q[j];
    }
    keep(full_points(free));
    if (result.iterates.empty() || m == 0) return result;  // nothing to plan, or nothing free

    std::vector<DenseQp::State> states, feasible_states;
    for (int j = 0; j < kJointCount; ++j) states.push_back(qp.start_at(free[static_cast<std::size_t>(j)]));
    feasible_states = states;
    auto bounds_at = [&](int j, double T, Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
        lower.resize(A.rows());
        upper.resize(A.rows());
        const double bound[3] = {limits_.velocity[j] * T, limits_.acceleration[j] * T * T, limits_.jerk[j] * T * T * T};
        const int first[4] = {0, rows1, rows1 + rows2, rows1 + rows2 + rows3};
        for (int order = 0; order < 3; ++order) {
            lower.segment(first[order], first[order + 1] - first[order]).setConstant(-bound[order]);
            upper.segment(first[order], first[order + 1] - first[order]).setConstant(bound[order]);
        }
        for (int k = 1; k < K; ++k) {
            lower[first[3] + k - 1] = waypoints[static_cast<std::size_t>(k)][j] - settings_.waypoint_tolerance;
            upper[first[3] + k - 1] = waypoints[static_cast<std::size_t>(k)][j] + settings_.waypoint_tolerance;
        }
        lower -= offset[static_cast<std::size_t>(j)];
        upper -= offset[static_cast<std::size_t>(j)];
    };
    // Joints that bind hardest first, so an infeasible duration is rejected after one QP.
    std::vector<int> order(kJointCount);
    std::iota(order.begin(), order.end(), 0);
    const JointVector span = (goal - start).cwiseAbs();
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return span[a] / limits_.velocity[a] > span[b] / limits_.velocity[b]; });

    double lo = lower_bound_duration(goal - start, limits_);
    double hi = result.iterates.front().duration;
    Eigen::VectorXd lower, upper;
    for (int step = 0; step < kMaxBisections && hi > lo * (1.0 + settings_.duration_precision); ++step) {
        const double T = std::sqrt(lo * hi);
        bool feasible = true;
        for (int j : order) {
            if (span[j] == 0.0 && K == 1) {
                free[static_cast<std::size_t>(j)].setConstant(start[j]);
                continue;
            }
            bounds_at(j, T, lower, upper);
            DenseQp::State& state = states[static_cast<std::size_t>(j)];
            qp.solve(state, linear[static_cast<std::size_t>(j)], lower, upper, settings_.qp_iterations, kQpTolerance);
            ++result.qp_solves;
            free[static_cast<std::size_t>(j)] = state.x;
            const double joint_duration = joint_durations(full_points(free), limits_)[j];
            if (joint_duration > T * (1.0 + kAcceptSlack)) {
                feasible = false;
                break;
            }
        }
        if (feasible) {
            keep(full_points(free));
            feasible_states = states;
            hi = std::min(T, result.iterates.back().duration);
        } else {
            states = feasible_states;  // an infeasible solve leaves ADMM far off: restart from the last good one
            lo = T;
        }
    }
    std::sort(result.iterates.begin(), result.iterates.end(),
              [](const SplineTrajectory& a, const SplineTrajectory& b) { return a.cost < b.cost; });
    return result;
}

}  // namespace parry::plan
