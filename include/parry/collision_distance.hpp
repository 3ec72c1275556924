#pragma once
// Exact Euclidean distances between the convex shapes of the collision model.
//
// Every shape is a convex *core* swept by a sphere of `radius` (Minkowski sum core ⊕ ball):
//   point   + r  = sphere
//   segment + r  = capsule
//   box     + r  = (rounded) oriented box; a box with one zero half-extent is a rectangle, so the
//                  shield plate can be an exact thin box or a rectangle swept by a small radius.
// plus the half-space {x : n·x <= offset} (the floor).
//
// For swept shapes dist(A ⊕ B(rA), B ⊕ B(rB)) = max(0, dist(coreA, coreB) − rA − rB) exactly, so
// all the work is on the cores. Distances are 0 when the shapes touch or overlap (never negative).
//
// Why hand-written and not FCL: the offline table builder asks millions of clearance queries.
// FCL costs 0.5–3.6 µs per primitive query on this project's machines; the closed forms below take
// 3–40 ns and box–box GJK 90–170 ns (tests/bench/collision_bench.cpp). The method of each pair:
// src/core/collision_distance_kernels.hpp.
#include <Eigen/Core>
#include <cstdint>

namespace parry::geom {

enum class CoreKind : std::uint8_t { kPoint = 0, kSegment = 1, kBox = 2 };

struct Shape {
    CoreKind kind = CoreKind::kPoint;
    Eigen::Vector3d a = Eigen::Vector3d::Zero();         // point; segment start; box centre
    Eigen::Vector3d b = Eigen::Vector3d::Zero();         // segment end (unused otherwise)
    Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // box: orthonormal columns = box axes
    Eigen::Vector3d half = Eigen::Vector3d::Zero();      // box half-extents, each >= 0 (0 allowed)
    double radius = 0.0;                                 // sweep radius, >= 0
};

// {x : normal·x <= offset}; `normal` must be a unit vector.
struct HalfSpace {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
};

// ---- squared distances between cores ----
[[nodiscard]] double point_segment_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b);
[[nodiscard]] double point_box_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                                  const Eigen::Vector3d& half);
[[nodiscard]] double segment_segment_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                                        const Eigen::Vector3d& q1);
// The segment p + t d, t in [0, 1], against the origin-centred axis-aligned box `half` (the box's
// own frame).
[[nodiscard]] double segment_aabb_sq_local(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                           const Eigen::Vector3d& half);
// Box given by centre, axes (orthonormal columns), half-extents.
[[nodiscard]] double segment_box_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& centre,
                                    const Eigen::Matrix3d& axes, const Eigen::Vector3d& half);
// GJK distance between any two cores (swept radii ignored). Used for box–box; exposed so tests can
// cross-check every closed form against it. Returns the (non-squared) core distance, 0 on overlap.
[[nodiscard]] double gjk_core_distance(const Shape& s, const Shape& t);
// Minimum of normal·x over the core (the support function in direction −normal).
[[nodiscard]] double core_min_along(const Shape& s, const Eigen::Vector3d& normal);

// ---- constructors
[[nodiscard]] Shape sphere(const Eigen::Vector3d& centre, double radius);
[[nodiscard]] Shape capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius);
[[nodiscard]] Shape box(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half,
                        double radius = 0.0);
// A rectangle in the plane spanned by axes.col(0), axes.col(1) (its normal is axes.col(2)).
[[nodiscard]] inline Shape rectangle(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, double half_x,
                                     double half_y, double radius = 0.0) {
    return box(centre, axes, Eigen::Vector3d(half_x, half_y, 0.0), radius);
}

// ---- swept distances (>= 0)
// `inflate` grows the pair's combined radius: the result is max(0, exact distance − inflate),
// i.e. the clearance left beyond a required gap of `inflate`.
[[nodiscard]] double distance(const Shape& s, const Shape& t, double inflate = 0.0);
[[nodiscard]] double distance(const Shape& s, const HalfSpace& h, double inflate = 0.0);

}  // namespace parry::geom
