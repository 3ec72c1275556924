#pragma once
// Time-optimal path parameterisation by reachability analysis (TOPP-RA: Pham & Pham, "A new
// approach to time-optimal path parameterization based on reachability analysis", IEEE T-RO
// 2018), written from the paper, for joint velocity and acceleration box limits: the
// post-processing step of the online baselines (RRT-Connect, ePA*SE).
//
// The geometric path (a polyline of joint configurations) is first made C2: a natural cubic
// spline per joint through the vertices, parameterised by chord length s. On a grid s_0..s_N,
// with x = s'^2 and u = s'', the limits are linear in (x, u) at each grid point:
//   velocity      x <= min_j (v_j / |q_j'(s)|)^2
//   acceleration  -a_j <= q_j'(s) u + q_j''(s) x <= a_j
// and x_{i+1} = x_i + 2 (s_{i+1} - s_i) u_i. The backward pass computes the controllable sets
// K_i = [0, x_max_i] (rest at the end); with box limits each stage is a one-variable
// feasibility problem in x (for fixed x the feasible u form an interval), solved by bisection
// on x since the set is an interval. The forward pass then picks the largest u that keeps
// x_{i+1} inside K_{i+1}. Limits are enforced at the grid points (collocation), as in TOPP-RA.
//
// The spline between vertices can leave the polyline: the caller re-checks the sampled
// trajectory for collisions, and parameterise_polyline() is the fallback that follows the
// polyline exactly (it must stop at every corner).
#include <vector>

#include "parry/joints.hpp"

namespace parry::plan {

struct TimedPath {
    // Samples of the time-optimal trajectory, at the grid points.
    std::vector<double> time;      // s, from 0
    std::vector<JointVector> q;    // rad
    std::vector<JointVector> qd;   // rad/s
    std::vector<JointVector> qdd;  // rad/s^2, per grid interval at its start (the last sample repeats it)
    [[nodiscard]] double duration() const { return time.empty() ? 0.0 : time.back(); }
    [[nodiscard]] bool ok() const { return !time.empty(); }
    // Position at t (linear interpolation between the dense samples).
    [[nodiscard]] JointVector at(double t) const;
};

struct ToppraSettings {
    int grid_points = 200;  // over the whole path
};

// Rest to rest along the C2 cubic-spline interpolation of `waypoints`.
[[nodiscard]] TimedPath parameterise_spline(const std::vector<JointVector>& waypoints, const JointLimits& limits,
                                            const ToppraSettings& settings = {});
// Rest to rest along the polyline itself: each segment separately (the path's direction is
// discontinuous at the vertices, so the only feasible speed there is zero).
[[nodiscard]] TimedPath parameterise_polyline(const std::vector<JointVector>& waypoints, const JointLimits& limits,
                                              const ToppraSettings& settings = {});

// The core: a path given by samples of q, q' and q'' at increasing s (at least two).
[[nodiscard]] TimedPath toppra(const std::vector<double>& s, const std::vector<JointVector>& q,
                               const std::vector<JointVector>& dq, const std::vector<JointVector>& ddq,
                               const JointLimits& limits);

}  // namespace parry::plan
