#pragma once
// The commit rule's third criterion: commit as soon as one trajectory of the table
// stops every likely ball, even while the crossing cells are still uncertain; its plate is
// larger than a cell's uncertainty allows to be certain of.
//
// "Likely": the ball's crossing of a reference plane (the most likely tunnel's shield plane),
// in-plane point and time, is Gaussian (the fit's covariance, linearised); the likely crossings
// are the ellipsoid of Mahalanobis radius r holding perception.commit_probability of it (r from
// the chi-square law with 3 degrees of freedom). LikelyCrossings holds 14 points on the ellipsoid
// of radius r / kHullInradius along fixed directions (octahedron and cube vertices), so that their
// convex hull contains the whole likely ellipsoid. A sample reaches another candidate's plate plane
// along the mean crossing's velocity (the planes are centimetres apart: the curve is a line there),
// which keeps the stop test convex in the sample: when the plate stops all 14 samples it stops
// every point of their hull, hence (linearised) the ball with at least commit_probability.
//
// Stops: the sample's centre crosses the candidate's blocking plane within plate_reach of its
// centre (within_plate, as TableQuery::fastest_alternative tests) and no sooner than
// now + deadline_margin + the candidate's block_time.
//
// Work per frame: one 3x3 eigen decomposition, then for the most likely tunnel and its neighbours
// (3 x 3 outer cells x 3 x 3 inner cells, at most 81 lookups) 14 line-plane intersections each.
// No allocation.
#include <Eigen/Core>
#include <cstdint>

#include "predict/crossing_predictor.hpp"
#include "predict/intercept_tracker.hpp"

namespace parry::predict {

// The inradius of the convex hull of the 14 unit directions (octahedron + cube vertices): the
// distance 1 / sqrt(5 - 2 sqrt 3) of its facets (one octahedron vertex and a cube edge) from the centre.
inline constexpr double kHullInradius = 0.80689822661483;

// The Mahalanobis radius r with P(chi^2_3 <= r^2) = probability (probability in (0, 1)).
[[nodiscard]] double likely_radius(double probability);

struct LikelyCrossings {
    static constexpr int kCount = 14;
    bool valid = false;                                  // false: no covariance to sample (not finite)
    Eigen::Vector3d point[kCount];                       // world, on the reference plane
    double time[kCount] = {};                            // s, observations' clock
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // world, the mean crossing's
};

// The samples of `crossing` (of the plane with normal `plane_normal`) at Mahalanobis radius
// `radius` / kHullInradius.
void likely_crossings(const PlaneCrossing& crossing, const Eigen::Vector3d& plane_normal, double radius,
                      LikelyCrossings& out);

// Whether the plate stops every sample in time, and then the least lateral margin over them (m:
// reach less the offset from the plate's centre; the test stops at the first sample not stopped).
struct Coverage {
    bool stops_all = false;
    double margin = 0.0;
};
[[nodiscard]] Coverage coverage(const LikelyCrossings& samples, const Eigen::Vector3d& plate_center,
                                const Eigen::Vector3d& plate_normal, double reach, double ready_by);

// The trajectory that stops every sample: the most likely tunnel's own (`own`, for cells
// outer_cell / inner_cell) when it does and `prefer` is kOwn, else the tunnel's of the
// neighbourhood (own included) with the largest margin.
enum class Prefer : std::uint8_t { kOwn, kLargestMargin };
struct CoverChoice {
    bool found = false;
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    TunnelAnswer answer;
    double margin = 0.0;  // m
};
[[nodiscard]] CoverChoice covering_trajectory(const TunnelTable& tunnels, const LikelyCrossings& samples,
                                              std::int32_t outer_cell, std::int32_t inner_cell, const TunnelAnswer& own,
                                              double now, double deadline_margin, Prefer prefer = Prefer::kOwn);

// Some trajectory of the tunnels next to (outer_cell, inner_cell), for a reference plane when that
// tunnel has none (has_trajectory false when no neighbour has one either).
[[nodiscard]] TunnelAnswer neighbouring_trajectory(const TunnelTable& tunnels, std::int32_t outer_cell,
                                                   std::int32_t inner_cell);

}  // namespace parry::predict
