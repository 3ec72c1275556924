#pragma once
// INSAT's TrajOpt step (the paper's eq. 4, Algorithm 2): a rest-to-rest clamped uniform cubic
// B-spline (the record the table stores, parry/bspline.hpp) from the first to the last of a chain
// of joint-space waypoints, passing within `waypoint_tolerance` of every interior waypoint, with
// the shortest duration the velocity, acceleration and jerk limits allow.
//
// Formulation. For a fixed duration T every limit is linear in the control points: by the
// convex-hull property |q^(k)(t)| <= max_i |d^k_i| / T^k, where d^k are the k-th derivative
// control points (linear in the control points, normalised time u = t / T). The waypoints are
// boxes on q(u_k) at fixed fractions u_k (linear too), and the rest conditions fix the first and
// last three control points. So for fixed T the problem is a convex QP — and it separates into
// one small QP per joint that all share the constraint matrix (DenseQp factors it once). The
// objective is the control polygon's squared length: the convex stand-in for the path-length
// term of eq. 4. With the fractions fixed, feasibility is monotone in T (a feasible spline stays
// feasible when slowed down), so the shortest duration is found by bisection outside the QP.
//
// Exactness. The QP solver is approximate; every spline returned has its duration recomputed
// exactly from its own control points (the smallest T at which its hull bounds meet every limit),
// so limits hold at every instant regardless of solver accuracy.
//
// Cost (g of the search): duration + path_length_weight * joint-space path length, the paper's
// w1 t_f + w2 int |x'| dt with w1 = 1. Real limits only: no scaling of velocity limits, and jerk
// bounds are the jerk limits (the authors' code scaled velocities by 10 and used the acceleration
// limits as jerk bounds; neither is copied).
#include <vector>

#include "parry/joints.hpp"
#include "plan/rest_to_rest_profile.hpp"

namespace parry::plan {

struct SplineTrajectory {
    std::vector<JointVector> control_points;  // cubic, clamped uniform knots over [0, duration]
    double duration = 0.0;                    // s
    double path_length = 0.0;                 // rad, joint-space (Euclidean) arc length
    double cost = 0.0;                        // duration + w * path_length

    [[nodiscard]] JointVector at(double t, int order = 0) const;
};

struct TrajOptSettings {
    double waypoint_tolerance = 0.05;  // rad, per joint, around every interior waypoint
    double path_length_weight = 0.1;   // s/rad (the authors' AddPathLengthCost(0.1))
    double duration_precision = 0.01;  // relative width at which the bisection stops
    int min_control_points = 8;        // with interior waypoints
    int max_control_points = 32;       // problem size: one QP per joint has at most 26 variables
    int qp_iterations = 100;
};

// The limits only; collision is checked by the caller on the returned splines.
class TrajectoryOptimizer {
public:
    TrajectoryOptimizer(const JointLimits& limits, const TrajOptSettings& settings = {});

    struct Result {
        // Every limit-feasible spline the duration search produced, least cost first: the
        // optimum, then the other iterates (INSAT falls back on the best collision-free one).
        std::vector<SplineTrajectory> iterates;
        int qp_solves = 0;
        [[nodiscard]] bool ok() const { return !iterates.empty(); }
    };
    // waypoints: at least two; the spline starts and ends at rest at the first and last one.
    // warm_start: a spline from waypoints[0] to waypoints[size-2] (the parent's), or null.
    [[nodiscard]] Result optimize(const std::vector<JointVector>& waypoints, const SplineTrajectory* warm_start) const;

    // The smallest duration at which these control points meet every limit (hull bounds).
    [[nodiscard]] double shortest_duration(const std::vector<JointVector>& control_points) const;

    [[nodiscard]] const JointLimits& limits() const { return limits_; }
    [[nodiscard]] const TrajOptSettings& settings() const { return settings_; }

private:
    JointLimits limits_;
    TrajOptSettings settings_;
    RestToRestProfiles profiles_;  // sizes the spline like the straight-line planner would for the same move
};

// Joint-space arc length of a spline, by fine sampling.
[[nodiscard]] double path_length(const SplineTrajectory& trajectory);

}  // namespace parry::plan
