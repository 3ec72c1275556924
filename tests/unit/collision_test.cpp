// Exact primitive distances (parry/collision_distance) against brute-force oracles, the collision
// model (parry/collision_model) against an unpruned evaluation of its pairs, and its motion
// certificate.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "../repo_file.hpp"
#include "../support/sim_cell_setup.hpp"
#include "cell/cell_setup.hpp"
#include "parry/collision_distance.hpp"
#include "parry/collision_model.hpp"

namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using parry::geom::CoreKind;
using parry::geom::Shape;

constexpr double kExact = 1e-9;  // required agreement between exact methods, m

// ------------------------------------------------------------------ random shapes
struct Rng {
    std::mt19937_64 gen;
    explicit Rng(std::uint64_t seed) : gen(seed) {}
    double uni(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
    int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(gen); }
    Vector3d vec(double lo, double hi) { return Vector3d(uni(lo, hi), uni(lo, hi), uni(lo, hi)); }
    Matrix3d rotation() {
        std::normal_distribution<double> n(0.0, 1.0);
        Eigen::Quaterniond q(n(gen), n(gen), n(gen), n(gen));
        q.normalize();
        return q.toRotationMatrix();
    }
};

// Random core of the given kind near the origin; `degenerate` makes zero lengths / zero extents
// (rectangles, sticks, points) likely.
Shape random_shape(Rng& r, CoreKind kind, double spread) {
    const double radius = r.integer(0, 3) == 0 ? 0.0 : r.uni(0.0, 0.1);
    switch (kind) {
        case CoreKind::kPoint: return parry::geom::sphere(r.vec(-spread, spread), radius);
        case CoreKind::kSegment: {
            const Vector3d a = r.vec(-spread, spread);
            const int mode = r.integer(0, 9);
            Vector3d b = a + r.vec(-0.6, 0.6);
            if (mode == 0) b = a;  // zero length
            return parry::geom::capsule(a, b, radius);
        }
        case CoreKind::kBox: {
            Vector3d h = r.vec(0.0, 0.4);
            const int mode = r.integer(0, 9);
            if (mode <= 1) h[r.integer(0, 2)] = 0.0;  // rectangle
            if (mode == 2) h[r.integer(0, 2)] = h[r.integer(0, 2)] = 0.0;
            const Matrix3d R = r.integer(0, 5) == 0 ? Matrix3d::Identity() : r.rotation();
            return parry::geom::box(r.vec(-spread, spread), R, h, radius);
        }
    }
    return {};
}

// ------------------------------------------------------------------ sampling oracles
// Points of the core (segment: evenly spaced; box: full volume grid) and the covering radius:
// every point of the core is within `cover` of a sample.
struct Samples {
    std::vector<Vector3d> pts;
    double cover = 0.0;
};

Samples sample_core(const Shape& s, int n) {
    Samples out;
    switch (s.kind) {
        case CoreKind::kPoint: out.pts.push_back(s.a); break;
        case CoreKind::kSegment: {
            for (int i = 0; i < n; ++i) {
                const double t = static_cast<double>(i) / (n - 1);
                out.pts.push_back(s.a + t * (s.b - s.a));
            }
            out.cover = 0.5 * (s.b - s.a).norm() / (n - 1);
            break;
        }
        case CoreKind::kBox: {
            int k[3];
            double step_sq = 0.0;
            for (int i = 0; i < 3; ++i) {
                k[i] = s.half[i] > 0.0 ? n : 1;
                if (k[i] > 1) {
                    const double step = 2.0 * s.half[i] / (k[i] - 1);
                    step_sq += step * step;
                }
            }
            out.cover = 0.5 * std::sqrt(step_sq);
            for (int i = 0; i < k[0]; ++i) {
                for (int j = 0; j < k[1]; ++j) {
                    for (int l = 0; l < k[2]; ++l) {
                        const int idx[3] = {i, j, l};
                        Vector3d local;
                        for (int c = 0; c < 3; ++c) {
                            local[c] = k[c] > 1 ? -s.half[c] + 2.0 * s.half[c] * idx[c] / (k[c] - 1) : 0.0;
                        }
                        out.pts.push_back(s.a + s.axes * local);
                    }
                }
            }
            break;
        }
    }
    return out;
}

// Both shapes sampled: returns the sampled minimum core distance and its resolution.
struct Oracle {
    double value;
    double resolution;
};

Oracle brute_force_core(const Shape& s, const Shape& t, int n) {
    const Samples a = sample_core(s, n);
    const Samples b = sample_core(t, n);
    double best = std::numeric_limits<double>::infinity();
    for (const Vector3d& x : a.pts) {
        for (const Vector3d& y : b.pts) best = std::min(best, (x - y).squaredNorm());
    }
    return {std::sqrt(best), a.cover + b.cover};
}

// Exact core-to-point distance (closed forms that are themselves brute-force tested below).
double point_core(const Vector3d& p, const Shape& t) {
    switch (t.kind) {
        case CoreKind::kPoint: return (p - t.a).norm();
        case CoreKind::kSegment: return std::sqrt(parry::geom::point_segment_sq(p, t.a, t.b));
        case CoreKind::kBox: return std::sqrt(parry::geom::point_box_sq(p, t.a, t.axes, t.half));
    }
    return 0.0;
}

// One shape sampled densely, the other exact (dist(·, t) is 1-Lipschitz).
Oracle semi_analytic_core(const Shape& s, const Shape& t, int n) {
    const Samples a = sample_core(s, n);
    double best = std::numeric_limits<double>::infinity();
    for (const Vector3d& x : a.pts) best = std::min(best, point_core(x, t));
    return {best, a.cover};
}

// Exact independent box–box: if two convex polytopes are disjoint or intersect, some closest
// (or common) point lies on an edge of one of them, so the minimum over the 12 edges of each box
// against the other box (segment–box closed form) is the distance.
double box_edges_vs_box(const Shape& s, const Shape& t) {
    double best = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3;
        const int v = (axis + 2) % 3;
        for (int su = -1; su <= 1; su += 2) {
            for (int sv = -1; sv <= 1; sv += 2) {
                const Vector3d base = s.a + su * s.half[u] * s.axes.col(u) + sv * s.half[v] * s.axes.col(v);
                const Vector3d e = s.half[axis] * s.axes.col(axis);
                best = std::min(best, parry::geom::segment_box_sq(base - e, base + e, t.a, t.axes, t.half));
            }
        }
    }
    return best;
}
double box_box_by_edges(const Shape& s, const Shape& t) {
    return std::sqrt(std::min(box_edges_vs_box(s, t), box_edges_vs_box(t, s)));
}

double core_distance(const Shape& s, const Shape& t) {
    Shape a = s;
    Shape b = t;
    a.radius = b.radius = 0.0;
    return parry::geom::distance(a, b);
}

// ------------------------------------------------------------------ hand-computed cases
TEST(Distance, HandComputed) {
    using parry::geom::box;
    using parry::geom::capsule;
    using parry::geom::distance;
    using parry::geom::sphere;
    const Matrix3d I = Matrix3d::Identity();

    // Vertical capsule vs an obstacle cylinder (modelled as its axis capsule), parallel.
    EXPECT_NEAR(distance(capsule({0, 0, 0.5}, {0, 0, 1.5}, 0.1), capsule({1, 0, 0}, {1, 0, 2}, 0.2)), 0.7, 1e-12);
    EXPECT_NEAR(distance(sphere({0, 0, 0}, 1.0), sphere({3, 0, 0}, 0.5)), 1.5, 1e-12);
    // skew segments
    EXPECT_NEAR(distance(capsule({-1, 0, 0}, {1, 0, 0}, 0), capsule({0, -1, 2}, {0, 1, 2}, 0)), 2.0, 1e-12);
    // parallel, overlapping in projection
    EXPECT_NEAR(distance(capsule({0, 0, 0}, {2, 0, 0}, 0), capsule({1, 1, 0}, {3, 1, 0}, 0)), 1.0, 1e-12);
    // collinear, disjoint; collinear, overlapping
    EXPECT_NEAR(distance(capsule({0, 0, 0}, {1, 0, 0}, 0), capsule({3, 0, 0}, {4, 0, 0}, 0)), 2.0, 1e-12);
    EXPECT_EQ(distance(capsule({0, 0, 0}, {2, 0, 0}, 0), capsule({1, 0, 0}, {4, 0, 0}, 0)), 0.0);
    // zero-length segments
    EXPECT_NEAR(distance(capsule({0, 0, 0}, {0, 0, 0}, 0.1), capsule({0, 3, 4}, {0, 3, 4}, 0.4)), 4.5, 1e-12);
    EXPECT_NEAR(distance(capsule({0, 0, 0}, {0, 0, 0}, 0), capsule({-1, 1, 0}, {1, 1, 0}, 0)), 1.0, 1e-12);
    // point–box: edge region and inside
    const Shape b = box({0, 0, 0}, I, {1, 2, 3});
    EXPECT_NEAR(distance(sphere({2, 3, 0}, 0), b), std::sqrt(2.0), 1e-12);
    EXPECT_NEAR(distance(sphere({2, 3, 4}, 0), b), std::sqrt(3.0), 1e-12);
    EXPECT_EQ(distance(sphere({0.5, -1, 2}, 0), b), 0.0);
    // segment–box: parallel above a face, through the box, diagonal past an edge
    EXPECT_NEAR(distance(capsule({-5, 0, 4}, {5, 0, 4}, 0.5), b), 0.5, 1e-12);
    EXPECT_EQ(distance(capsule({-5, 0, 0}, {5, 0, 0}, 0), b), 0.0);
    // line x + y = 4 in z=0 passes the edge (1,2,·) at distance |1+2-4|/√2
    EXPECT_NEAR(distance(capsule({4, 0, 0}, {0, 4, 0}, 0), b), 1.0 / std::sqrt(2.0), 1e-12);
    // box–box: face to face, rotated vertex to face, edge to edge
    const Shape c1 = box({0, 0, 0}, I, {0.5, 0.5, 0.5});
    EXPECT_NEAR(distance(c1, box({3, 0, 0}, I, {0.5, 0.5, 0.5})), 2.0, 1e-12);
    const Matrix3d Rz = Eigen::AngleAxisd(std::numbers::pi / 4, Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_NEAR(distance(c1, box({2, 0, 0}, Rz, {0.5, 0.5, 0.5})), 2.0 - 0.5 * std::sqrt(2.0) - 0.5, 1e-12);
    // B = cube rotated 45° about y, centred at (2, 0, 2): its face with normal −(1,0,1)/√2 lies on
    // the plane x + z = 4 − √2/2 and faces A's edge along y at x = z = 0.5 (edge parallel to face).
    const Matrix3d Ry = Eigen::AngleAxisd(std::numbers::pi / 4, Vector3d::UnitY()).toRotationMatrix();
    EXPECT_NEAR(distance(c1, box({2.0, 0, 2.0}, Ry, {0.5, 0.5, 0.5})),
                (4.0 - 0.5 * std::sqrt(2.0) - 1.0) / std::sqrt(2.0), 1e-12);
    const Matrix3d Rx = Eigen::AngleAxisd(std::numbers::pi / 4, Vector3d::UnitX()).toRotationMatrix();
    // rectangle (shield plate) parallel above a box face, off-centre; tilted rectangle corner
    const Shape plate = parry::geom::rectangle({0.3, 0.2, 3.25}, I, 0.15, 0.15, 0.005);
    EXPECT_NEAR(distance(plate, b), 0.25 - 0.005, 1e-12);
    const Shape tilted = parry::geom::rectangle({0, 0, 4}, Ry, 0.15, 0.15, 0.0);
    EXPECT_NEAR(distance(tilted, b), 1.0 - 0.15 * std::sqrt(0.5), 1e-12);
    // the rectangle as a capsule target (segment–rectangle)
    // (the plate spans x ∈ [0.15, 0.45], y ∈ [0.05, 0.35]: nearest to the axis is its corner)
    EXPECT_NEAR(distance(capsule({0, 0, 5}, {0, 0, 4.5}, 0.1), plate),
                std::sqrt(0.15 * 0.15 + 0.05 * 0.05 + 1.25 * 1.25) - 0.1 - 0.005, 1e-12);
    // floor: rotated box resting above z = 0
    const parry::geom::HalfSpace floor{Vector3d::UnitZ(), 0.0};
    // axes' z components after Rz·Rx(45°): 0, √2/2, √2/2
    EXPECT_NEAR(distance(box({0, 0, 2}, Rz * Rx, {0.5, 0.5, 0.5}, 0.1), floor), 2.0 - 0.5 * std::sqrt(2.0) - 0.1,
                1e-12);
    EXPECT_NEAR(distance(capsule({0, 0, 1}, {1, 0, 0.3}, 0.1), floor), 0.2, 1e-12);
    EXPECT_EQ(distance(sphere({0, 0, 0.05}, 0.1), floor), 0.0);
}

TEST(Distance, TouchingAndOverlapAreZero) {
    using parry::geom::box;
    using parry::geom::distance;
    const Matrix3d I = Matrix3d::Identity();
    const Shape c = box({0, 0, 0}, I, {0.5, 0.5, 0.5});
    // face-to-face, edge-to-edge and vertex-to-vertex contact
    EXPECT_LT(distance(c, box({1, 0, 0}, I, {0.5, 0.5, 0.5})), 1e-12);
    EXPECT_LT(distance(c, box({1, 1, 0}, I, {0.5, 0.5, 0.5})), 1e-12);
    EXPECT_LT(distance(c, box({1, 1, 1}, I, {0.5, 0.5, 0.5})), 1e-12);
    // contained, identical, concentric rotated, deep overlap of rounded boxes
    EXPECT_EQ(distance(c, box({0.1, 0, 0}, I, {0.1, 0.1, 0.1})), 0.0);
    EXPECT_EQ(distance(c, c), 0.0);
    Rng r(7);
    EXPECT_EQ(distance(c, box({0, 0, 0}, r.rotation(), {0.5, 0.1, 0.7})), 0.0);
    EXPECT_EQ(distance(box({0, 0, 0}, I, {0.5, 0.5, 0.5}, 0.2), box({1.3, 0, 0}, I, {0.5, 0.5, 0.5}, 0.2)), 0.0);
    // capsules touching at their surfaces; crossing; sphere inside box
    EXPECT_LT(distance(parry::geom::capsule({0, 0, 0}, {1, 0, 0}, 0.25),
                       parry::geom::capsule({0.5, 0.5, -1}, {0.5, 0.5, 1}, 0.25)),
              1e-12);
    EXPECT_EQ(distance(parry::geom::capsule({-1, 0, 0}, {1, 0, 0}, 0), parry::geom::capsule({0, -1, 0}, {0, 1, 0}, 0)),
              0.0);
    EXPECT_EQ(distance(parry::geom::sphere({0.1, 0.1, 0.1}, 0.01), c), 0.0);
    // two crossing rectangles (zero thickness) in perpendicular planes
    const Matrix3d Rx = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitX()).toRotationMatrix();
    EXPECT_LT(distance(parry::geom::rectangle({0, 0, 0}, I, 1.0, 0.1), parry::geom::rectangle({0, 0, 0}, Rx, 0.1, 1.0)),
              1e-12);
    // coplanar crossing rectangles ("+" shape)
    EXPECT_LT(distance(parry::geom::rectangle({0, 0, 0}, I, 1.0, 0.1), parry::geom::rectangle({0, 0, 0}, I, 0.1, 1.0)),
              1e-12);
}

TEST(Distance, NearParallelSegmentsAreStable) {
    // Angles from 1e-3 down to 0 between two long segments: the closed form must agree with GJK
    // and with the semi-analytic oracle; exact parallel must give the line distance.
    for (double angle : {1e-3, 1e-6, 1e-9, 1e-12, 1e-15, 0.0}) {
        const Vector3d p0(0, 0, 0);
        const Vector3d p1(1, 0, 0);
        const Vector3d q0(0.3, 0.2, 0.1);
        const Vector3d q1 = q0 + Vector3d(std::cos(angle), std::sin(angle), 0.0) * 2.0;
        const Shape a = parry::geom::capsule(p0, p1, 0);
        const Shape b = parry::geom::capsule(q0, q1, 0);
        const double d = parry::geom::distance(a, b);
        EXPECT_NEAR(d, parry::geom::gjk_core_distance(a, b), kExact) << angle;
        const Oracle o = semi_analytic_core(a, b, 20001);
        EXPECT_LE(d, o.value + 1e-12) << angle;
        EXPECT_GE(d, o.value - o.resolution - 1e-12) << angle;
        if (angle == 0.0) {
            EXPECT_NEAR(d, std::sqrt(0.2 * 0.2 + 0.1 * 0.1), 1e-15);
        }
    }
}

// ------------------------------------------------------------------ random vs brute force
struct KindPair {
    CoreKind a;
    CoreKind b;
};
const KindPair kAllKindPairs[] = {
    {CoreKind::kPoint, CoreKind::kPoint}, {CoreKind::kPoint, CoreKind::kSegment},
    {CoreKind::kPoint, CoreKind::kBox},   {CoreKind::kSegment, CoreKind::kSegment},
    {CoreKind::kSegment, CoreKind::kBox}, {CoreKind::kBox, CoreKind::kBox},
    {CoreKind::kBox, CoreKind::kSegment}, {CoreKind::kBox, CoreKind::kPoint},
};

// Brute force with both shapes sampled: analytic <= oracle (samples lie in the shapes) and
// analytic >= oracle − sampling resolution.
TEST(Distance, BruteForceBothSampled) {
    Rng r(12345);
    int overlapping = 0;
    for (const KindPair& kp : kAllKindPairs) {
        for (int trial = 0; trial < 60; ++trial) {
            const Shape s = random_shape(r, kp.a, 0.6);
            const Shape t = random_shape(r, kp.b, 0.6);
            const int n = (kp.a == CoreKind::kBox && kp.b == CoreKind::kBox) ? 9 : 24;
            const Oracle o = brute_force_core(s, t, n);
            const double core = core_distance(s, t);
            EXPECT_LE(core, o.value + 1e-12);
            EXPECT_GE(core, o.value - o.resolution - 1e-12);
            overlapping += core == 0.0;
            // swept: exactly the core distance minus both radii, clamped
            const double d = parry::geom::distance(s, t);
            EXPECT_NEAR(d, std::max(0.0, core - s.radius - t.radius), 1e-15);
        }
    }
    EXPECT_GT(overlapping, 10);  // the overlap branch is exercised
}

// Semi-analytic (one side sampled densely, other exact) at much finer resolution.
TEST(Distance, SemiAnalyticDense) {
    Rng r(777);
    for (const KindPair& kp : kAllKindPairs) {
        for (int trial = 0; trial < 150; ++trial) {
            const Shape s = random_shape(r, kp.a, 0.6);
            const Shape t = random_shape(r, kp.b, 0.6);
            const int n = s.kind == CoreKind::kBox ? 28 : 4001;
            const Oracle o = semi_analytic_core(s, t, n);
            const double core = core_distance(s, t);
            EXPECT_LE(core, o.value + 1e-12) << static_cast<int>(kp.a) << static_cast<int>(kp.b);
            EXPECT_GE(core, o.value - o.resolution - 1e-12);
        }
    }
}

// Thousands of random pairs: every closed form against GJK, and box–box GJK against the exact
// edge decomposition, to 1e-9.
TEST(Distance, RandomStressExactCrossCheck) {
    Rng r(2024);
    int checked = 0;
    for (int trial = 0; trial < 40000; ++trial) {
        const KindPair kp = kAllKindPairs[trial % 8];
        const double spread = trial % 3 == 0 ? 0.3 : 1.5;  // many overlaps / many separations
        const Shape s = random_shape(r, kp.a, spread);
        const Shape t = random_shape(r, kp.b, spread);
        const double core = core_distance(s, t);
        const double gjk = parry::geom::gjk_core_distance(s, t);
        ASSERT_NEAR(core, gjk, kExact) << trial;
        if (s.kind == CoreKind::kBox && t.kind == CoreKind::kBox) {
            ASSERT_NEAR(core, box_box_by_edges(s, t), kExact) << trial;
        }
        // symmetry
        ASSERT_NEAR(core, core_distance(t, s), 1e-12);
        ++checked;
    }
    EXPECT_EQ(checked, 40000);
}

// Near-contact: shift B so its exact distance to A is tiny (1e-4 … 1e-10) along the separating
// direction; all methods must agree on the small value.
TEST(Distance, NearContactBoxes) {
    // Slide B towards A along x until the exact (edge-oracle) distance is tiny (1e-4 … 1e-10):
    // the distance is convex in the slide, so bisection finds the spot. GJK must agree.
    Rng r(99);
    for (int trial = 0; trial < 300; ++trial) {
        const Shape a = random_shape(r, CoreKind::kBox, 0.0);
        Shape b = random_shape(r, CoreKind::kBox, 0.0);
        const double target = std::pow(10.0, -r.uni(4.0, 10.0));
        double lo = 0.0;  // distance > target
        double hi = 3.0;  // overlapping
        for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
            const double mid = 0.5 * (lo + hi);
            b.a = Vector3d(3.0 - mid, 0, 0);
            (box_box_by_edges(a, b) > target ? lo : hi) = mid;
        }
        b.a = Vector3d(3.0 - lo, 0, 0);
        const double ref = box_box_by_edges(a, b);
        ASSERT_NEAR(ref, target, 1e-3 * target + 1e-14) << trial;
        ASSERT_NEAR(core_distance(a, b), ref, kExact) << trial;
        ASSERT_NEAR(parry::geom::gjk_core_distance(a, b), ref, kExact) << trial;
    }
}

TEST(Distance, HalfSpaceMatchesVertexMinimum) {
    Rng r(5);
    for (int trial = 0; trial < 2000; ++trial) {
        const CoreKind kind = static_cast<CoreKind>(trial % 3);
        const Shape s = random_shape(r, kind, 1.0);
        Vector3d n = r.vec(-1, 1);
        if (trial % 5 == 0) n = Vector3d::UnitZ();
        n.normalize();
        const parry::geom::HalfSpace h{n, r.uni(-1, 1)};
        const Samples smp = sample_core(s, 2);  // the corners (vertices) of every core
        double m = std::numeric_limits<double>::infinity();
        for (const Vector3d& p : smp.pts) m = std::min(m, n.dot(p));
        ASSERT_NEAR(parry::geom::distance(s, h), std::max(0.0, m - h.offset - s.radius), 1e-12);
    }
}

// ------------------------------------------------------------------ collision model
// IRB 1600-6/1.2 forward kinematics (irb1600.md §1.2), local to this test.
Isometry3d joint(double x, double y, double z, const Vector3d& axis, double angle) {
    Isometry3d T = Isometry3d::Identity();
    T.translation() = Vector3d(x, y, z);
    T.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    return T;
}

void fk(const double q[6], Isometry3d out[8]) {
    out[0] = Isometry3d::Identity();
    out[1] = joint(0, 0, 0, Vector3d::UnitZ(), q[0]);
    out[2] = out[1] * joint(0.150, 0, 0.4865, Vector3d::UnitY(), q[1]);
    out[3] = out[2] * joint(0, 0, 0.475, Vector3d::UnitY(), q[2]);
    out[4] = out[3] * joint(0.300, 0, 0, Vector3d::UnitX(), q[3]);
    out[5] = out[4] * joint(0.300, 0, 0, Vector3d::UnitY(), q[4]);
    out[6] = out[5] * joint(0.065, 0, 0, Vector3d::UnitX(), q[5]);
    Isometry3d flange_tool0 = Isometry3d::Identity();
    flange_tool0.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;  // Ry(+90°)
    out[7] = out[6] * flange_tool0;
}

std::vector<parry::LinkPrimitive> irb1600_primitives() {
    using parry::LinkPrimitive;
    using parry::PrimitiveKind;
    std::vector<LinkPrimitive> v;
    auto box = [&](int link, Vector3d c, Vector3d h) {
        LinkPrimitive p;
        p.link = link;
        p.kind = PrimitiveKind::kBox;
        p.p0 = c;
        p.half = h;
        v.push_back(p);
    };
    auto cap = [&](int link, Vector3d a, Vector3d b, double r) {
        LinkPrimitive p;
        p.link = link;
        p.kind = PrimitiveKind::kCapsule;
        p.p0 = a;
        p.p1 = b;
        p.radius = r;
        v.push_back(p);
    };
    box(0, {-0.052, 0, 0.086}, {0.336, 0.245, 0.086});
    box(1, {0.026, 0.015, 0.388}, {0.292, 0.180, 0.266});
    cap(2, {0, -0.18, 0}, {0, -0.18, 0.45}, 0.125);
    cap(3, {-0.06, 0.035, -0.02}, {0.18, 0.035, -0.02}, 0.17);
    box(4, {0.157, 0, 0}, {0.143, 0.063, 0.056});  // the URDF's forearm box, up to the J5 axis
    cap(5, {0, -0.007, 0}, {0, 0.007, 0}, 0.056);  // the J5 housing, round about J5
    cap(6, {-0.04, 0, 0}, {-0.005, 0, 0}, 0.027);
    return v;
}

parry::Obstacle pole(const char* name, double x, double y, double r, double h) {
    parry::Obstacle o;
    o.kind = parry::ObstacleKind::kCylinder;
    std::snprintf(o.name, sizeof o.name, "%s", name);
    o.center = Vector3d(x, y, 0);
    o.radius = r;
    o.height = h;
    return o;
}

parry::Obstacle post(const char* name, Vector3d c, Vector3d h) {
    parry::Obstacle o;
    o.kind = parry::ObstacleKind::kBox;
    std::snprintf(o.name, sizeof o.name, "%s", name);
    o.center = c;
    o.half = h;
    return o;
}

// A CollisionModelInput whose lists are vectors (they hide the base's spans), so a test can
// edit them in place; built() points the spans at them.
struct InputLists : parry::CollisionModelInput {
    std::vector<parry::LinkPrimitive> robot;
    std::vector<parry::Obstacle> obstacles;
    std::vector<parry::BodyPair> self_pairs{parry::kDefaultSelfPairs.begin(), parry::kDefaultSelfPairs.end()};
};

parry::CollisionModelStatus build(const InputLists& lists, parry::CollisionModel& model, parry::ErrorText& error) {
    parry::CollisionModelInput in = lists;
    in.robot = lists.robot;
    in.obstacles = lists.obstacles;
    in.self_pairs = lists.self_pairs;
    return model.build(in, error);
}

parry::CollisionModelStatus build_status(const InputLists& lists) {
    const auto model = std::make_unique<parry::CollisionModel>();
    parry::ErrorText error;
    return build(lists, *model, error);
}

std::unique_ptr<const parry::CollisionModel> built(const InputLists& lists) {
    auto model = std::make_unique<parry::CollisionModel>();
    parry::ErrorText error;
    EXPECT_EQ(build(lists, *model, error), parry::CollisionModelStatus::kOk) << error.c_str();
    return model;
}

InputLists cell_input() {
    InputLists in;
    in.robot = irb1600_primitives();
    in.margin = 0.02;
    in.T_world_base.translation() = Vector3d(0.2, -0.1, 0.45);
    in.T_world_base.linear() = Eigen::AngleAxisd(0.3, Vector3d::UnitZ()).toRotationMatrix();
    in.pedestal_height = 0.45;
    in.pedestal_half_xy = Eigen::Vector2d(0.3, 0.3);
    in.obstacles.push_back(pole("pole_a", 1.1, 0.6, 0.04, 3.0));
    in.obstacles.push_back(post("post_b", Vector3d(-0.9, -0.8, 0.6), Vector3d(0.06, 0.06, 0.6)));
    return in;
}

TEST(CollisionModel, PairListMatchesTheDocumentedDefaults) {
    const auto m = built(cell_input());
    ASSERT_EQ(m->robot_primitive_count(), 8);
    int self = 0, floor = 0, ped = 0, obst = 0;
    for (const parry::CollisionPair& p : m->pairs()) {
        switch (p.kind) {
            case parry::PairKind::kSelf: ++self; break;
            case parry::PairKind::kFloor: ++floor; break;
            case parry::PairKind::kPedestal: ++ped; break;
            case parry::PairKind::kObstacle: ++obst; break;
        }
    }
    EXPECT_EQ(self, 2 * 5 + 3);  // base, link_1 vs link_3..6 + shield; link_2..link_4 vs shield
    EXPECT_EQ(floor, 6);         // link_2..link_6, shield
    EXPECT_EQ(ped, 6);
    EXPECT_EQ(obst, 2 * 7);                 // link_1..link_6, shield
    EXPECT_GT(m->static_clearance(), 0.5);  // base_link vs the two obstacles, constant
}

TEST(CollisionModel, PrunedQueryEqualsUnprunedPairMinimum) {
    const auto m = built(cell_input());
    Rng r(31);
    const double lo[6] = {-3.14, -1.1, -4.1, -3.49, -2.0, -6.98};
    const double hi[6] = {3.14, 1.92, 0.96, 3.49, 2.0, 6.98};
    int colliding = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        double q[6];
        for (int j = 0; j < 6; ++j) q[j] = r.uni(lo[j], hi[j]);
        Isometry3d poses[8];
        fk(q, poses);
        Shape posed[parry::kMaxRobotPrimitives];
        m->posed_primitives(poses, posed);
        double brute = std::numeric_limits<double>::infinity();
        for (int i = 0; i < static_cast<int>(m->pairs().size()); ++i) {
            brute = std::min(brute, m->pair_distance(posed, i));
        }
        const double c = m->clearance(poses);
        ASSERT_EQ(c, brute) << trial;
        const parry::ClosestPair cp = m->closest_pair(poses);
        ASSERT_EQ(cp.distance, c);
        ASSERT_EQ(m->pair_distance(posed, cp.pair), c);
        ASSERT_EQ(m->in_collision(poses), c <= 0.0);
        ASSERT_EQ(m->clearance_capped(poses, 0.05), std::min(c, 0.05));
        // 7-frame layout of parry::forward_links
        ASSERT_EQ(m->clearance_arm(poses + 1), c);
        ASSERT_EQ(m->in_collision_arm(poses + 1), c <= 0.0);
        colliding += c <= 0.0;
    }
    EXPECT_GT(colliding, 100);
    EXPECT_LT(colliding, 2900);
}

TEST(CollisionModel, HandPlacedObstaclesAndExplanations) {
    // Base at the world origin on a 0.45 m pedestal; q = 0. At q = 0 the closest self pair is
    // the shield's back face vs the forearm box (which ends on the J5 axis): 0.065 − 0.005 = 0.06;
    // next comes link_1 (box top z 0.654) vs link_3 (capsule axis z 0.9415, r 0.17):
    // 0.9415 − 0.17 − 0.654 − self_margin 0.005 = 0.1125.
    InputLists in;
    in.robot = irb1600_primitives();
    in.margin = 0.02;
    in.self_margin = 0.005;
    in.T_world_base.translation() = Vector3d(0, 0, 0.45);
    in.pedestal_height = 0.45;
    in.pedestal_half_xy = Eigen::Vector2d(0.3, 0.3);
    const double q0[6] = {0, 0, 0, 0, 0, 0};
    Isometry3d poses[8];
    fk(q0, poses);
    {
        const auto m = built(in);
        const parry::ClosestPair cp = m->closest_pair(poses);
        EXPECT_NEAR(cp.distance, 0.065 - 0.005, 1e-12);
        EXPECT_STREQ(m->pair_name(cp.pair).c_str(), "link_4 vs shield");
        InputLists without_shield = in;
        without_shield.has_shield = false;
        const auto arm_only = built(without_shield);
        const parry::ClosestPair arm = arm_only->closest_pair(poses);
        EXPECT_NEAR(arm.distance, 0.4865 + 0.475 - 0.02 - 0.17 - (0.388 + 0.266) - 0.005, 1e-12);
        EXPECT_STREQ(arm_only->pair_name(arm.pair).c_str(), "link_1 vs link_3");
    }
    // A pole beside link_2 (capsule x = 0.15, y = −0.18, r 0.125): pole axis at (0.15, −0.40),
    // r 0.05, margin 0.02 → 0.40 − 0.18 − 0.125 − 0.05 − 0.02 = 0.025. link_1's box (y >= −0.165)
    // is 0.165 beyond the margin.
    in.obstacles.push_back(pole("pole_a", 0.15, -0.40, 0.05, 2.0));
    in.obstacles.push_back(pole("pole_far", 3.0, 3.0, 0.05, 2.0));
    const auto m = built(in);
    const parry::ClosestPair cp = m->closest_pair(poses);
    EXPECT_NEAR(cp.distance, 0.025, 1e-12);
    EXPECT_STREQ(m->pair_name(cp.pair).c_str(), "link_2 vs obstacle 'pole_a'");
    EXPECT_STREQ(m->describe(cp).c_str(), "link_2 vs obstacle 'pole_a': 0.0250 m");
    EXPECT_FALSE(m->in_collision(poses));
    EXPECT_NEAR(m->clearance(poses), 0.025, 1e-12);
    EXPECT_EQ(m->clearance_capped(poses, 0.01), 0.01);

    // Upper arm forward and down, forearm folded back: the wrist ends up in the base / pedestal.
    const double q_down[6] = {0, 1.9, 0.0, 0, 0, 0};
    fk(q_down, poses);
    const parry::ClosestPair cf = m->closest_pair(poses);
    EXPECT_TRUE(cf.colliding());
    EXPECT_TRUE(m->in_collision(poses));
    EXPECT_NE(std::strstr(m->describe(cf).c_str(), ": colliding"), nullptr);

    // A short pole (top at base z 0.45) overlapping link_1's box face x = 0.318 by 1 µm, and one
    // 1 mm clear of it. link_2 (x = 0.15, y = −0.18) is 0.10 away, link_3 above the pole's top.
    fk(q0, poses);
    InputLists in2 = in;
    in2.obstacles = {pole("touch", 0.318 + 0.02 + 0.05 - 1e-6, 0.0, 0.05, 0.9)};
    const auto m2 = built(in2);
    EXPECT_TRUE(m2->in_collision(poses));
    EXPECT_STREQ(m2->describe(m2->closest_pair(poses)).c_str(), "link_1 vs obstacle 'touch': colliding");
    in2.obstacles = {pole("touch", 0.318 + 0.02 + 0.05 + 0.001, 0.0, 0.05, 0.9)};
    const auto m3 = built(in2);
    EXPECT_NEAR(m3->clearance(poses), 0.001, 1e-12);
    EXPECT_STREQ(m3->pair_name(m3->closest_pair(poses).pair).c_str(), "link_1 vs obstacle 'touch'");
}

TEST(CollisionModel, FrameHandlingMatchesWorldComputation) {
    // Obstacles are given in world; the model works in base. Compare one pair with the same
    // distance computed directly in world coordinates.
    InputLists in = cell_input();
    in.self_pairs.clear();
    in.floor = false;
    in.pedestal_height = 0.0;
    in.obstacles = {post("box", Vector3d(1.2, 0.4, 0.8), Vector3d(0.1, 0.2, 0.3))};
    in.has_shield = false;
    in.robot.resize(4);  // base, link_1, link_2, link_3
    in.obstacle_bodies = parry::body_bit(3);
    const auto m = built(in);
    ASSERT_EQ(m->pairs().size(), 1u);
    Rng r(3);
    for (int trial = 0; trial < 200; ++trial) {
        double q[6];
        for (double& x : q) x = r.uni(-2, 2);
        Isometry3d poses[8];
        fk(q, poses);
        const Isometry3d T = in.T_world_base * poses[3];
        // the environment margin (0.02) counts like extra radius
        const Shape link3 =
            parry::geom::capsule(T * Vector3d(-0.06, 0.035, -0.02), T * Vector3d(0.18, 0.035, -0.02), 0.17 + 0.02);
        const Shape box = parry::geom::box(Vector3d(1.2, 0.4, 0.8), Matrix3d::Identity(), Vector3d(0.1, 0.2, 0.3));
        ASSERT_NEAR(m->clearance(poses), parry::geom::distance(link3, box), 1e-12);
    }
    // The floor in base coordinates of a yawed, raised base: a link_3 capsule end 0.05 m above
    // the floor.
    InputLists f = cell_input();
    f.self_pairs.clear();
    f.pedestal_height = 0.0;
    f.obstacles.clear();
    f.has_shield = false;
    const auto mf = built(f);
    Isometry3d poses[8];
    for (Isometry3d& p : poses) p = Isometry3d::Identity();
    // every body far up except link_3, placed so its capsule's lowest point is 0.05 m above z=0
    for (int b = 1; b < 8; ++b) poses[b].translation() = Vector3d(0, 0, 5);
    poses[3].translation() = Vector3d(0, 0, -0.45 + 0.02 + 0.17 + 0.02 + 0.05);
    EXPECT_NEAR(mf->clearance(poses), 0.05, 1e-12);
    EXPECT_STREQ(mf->pair_name(mf->closest_pair(poses).pair).c_str(), "link_3 vs floor");
}

TEST(CollisionModel, CylinderObstacleIsConservative) {
    // A sphere straight above a pole's top: the capsule model reports less clearance than the
    // true cylinder (by the pole radius), never more.
    InputLists in;
    in.has_shield = false;
    in.floor = false;
    in.self_pairs.clear();
    parry::LinkPrimitive s;
    s.link = 5;
    s.kind = parry::PrimitiveKind::kSphere;
    s.radius = 0.1;
    in.robot = {s};
    in.margin = 0.0;
    in.obstacles = {pole("p", 0.0, 0.0, 0.04, 1.0)};
    const auto m = built(in);
    Isometry3d poses[8];
    for (Isometry3d& p : poses) p = Isometry3d::Identity();
    poses[5].translation() = Vector3d(0, 0, 1.5);
    EXPECT_NEAR(m->clearance(poses), 0.5 - 0.1 - 0.04, 1e-12);  // true cylinder: 0.4
    poses[5].translation() = Vector3d(0.5, 0, 0.5);             // beside the side: exact
    EXPECT_NEAR(m->clearance(poses), 0.5 - 0.04 - 0.1, 1e-12);
}

TEST(CollisionModel, StaticClearanceAndShieldGeometry) {
    InputLists in = cell_input();
    // a post overlapping the base (world (0.2, −0.1) is the base origin)
    in.obstacles.push_back(post("in_base", Vector3d(0.2, -0.1, 0.5), Vector3d(0.05, 0.05, 0.05)));
    const auto m = built(in);
    EXPECT_EQ(m->static_clearance(), 0.0);
    EXPECT_STREQ(m->static_closest(), "base_link vs obstacle 'in_base'");

    // The shield: front face at tool0 z = offset. A sphere on the tool0 axis in front of it.
    InputLists s;
    s.floor = false;
    s.margin = 0.0;
    s.self_margin = 0.0;
    s.shield.side = 0.3;
    s.shield.thickness = 0.01;
    s.shield.offset = 0.01;
    parry::LinkPrimitive ball;
    ball.link = 3;
    ball.kind = parry::PrimitiveKind::kSphere;
    ball.radius = 0.05;
    s.robot = {ball};
    s.self_pairs = {{3, 7}};
    const auto ms = built(s);
    Isometry3d poses[8];
    for (Isometry3d& p : poses) p = Isometry3d::Identity();
    poses[3].translation() = Vector3d(0.1, -0.05, 0.01 + 0.05 + 0.2);  // 0.2 in front
    EXPECT_NEAR(ms->clearance(poses), 0.2, 1e-12);
    poses[3].translation() = Vector3d(0.0, 0.0, -0.05 - 0.3);  // 0.3 behind the back face (z=0)
    EXPECT_NEAR(ms->clearance(poses), 0.3, 1e-12);
    poses[3].translation() = Vector3d(0.15 + 0.05 + 0.1, 0.0, 0.005);  // 0.1 beside the edge
    EXPECT_NEAR(ms->clearance(poses), 0.1, 1e-12);
    EXPECT_STREQ(ms->pair_name(0).c_str(), "link_3 vs shield");
    s.self_margin = 0.01;  // a required gap is subtracted from the exact distance
    EXPECT_NEAR(built(s)->clearance(poses), 0.1 - 0.01, 1e-12);
}

TEST(CollisionModel, ShieldWristPairs) {
    // Documented in collision_model.hpp: the shield is checked against the forearm box (0.065 m
    // clear at J5 = 0, the plate's back face to the J5 axis); it overlaps link_6's capsule and
    // sits a constant 0.009 m from link_5's J5 housing, so those two pairs are left out.
    InputLists in = cell_input();
    in.obstacles.clear();
    in.self_margin = 0.005;
    const double q0[6] = {0, 0, 0, 0, 0, 0};
    Isometry3d poses[8];
    fk(q0, poses);
    in.self_pairs = {{4, 7}};
    EXPECT_NEAR(built(in)->clearance(poses), 0.065 - 0.005, 1e-12);
    // Bent to theta the plate's plane comes to 0.065 - 0.056 sin(theta) of the box's top edge...
    const double bent[6] = {0, 0, 0, 0, 1.0, 0};
    fk(bent, poses);
    EXPECT_NEAR(built(in)->clearance(poses), 0.065 - 0.056 * std::sin(1.0) - 0.005, 1e-9);
    // ... and folded back past 90 degrees onto the forearm it collides.
    const double folded[6] = {0, 0, 0, 0, 1.9, 0};
    fk(folded, poses);
    EXPECT_TRUE(built(in)->in_collision(poses));
    in.self_pairs = {{6, 7}};
    fk(q0, poses);
    EXPECT_TRUE(built(in)->in_collision(poses));
    in.self_pairs = {{5, 7}};
    in.floor = false;
    in.pedestal_height = 0.0;
    for (double j5 : {0.0, 0.7, -1.9}) {
        const double q[6] = {0.3, 0.2, -0.4, 1.0, j5, 2.0};
        fk(q, poses);
        EXPECT_NEAR(built(in)->clearance(poses), 0.065 - 0.056 - 0.005, 1e-12);
    }
}

TEST(CollisionModel, RejectsBadInput) {
    InputLists in = cell_input();
    in.robot[0].link = 8;
    EXPECT_EQ(build_status(in), parry::CollisionModelStatus::kInvalidInput);
    in = cell_input();
    in.robot[1].half.x() = -1;
    EXPECT_EQ(build_status(in), parry::CollisionModelStatus::kInvalidInput);
    in = cell_input();
    in.margin = -0.01;
    EXPECT_EQ(build_status(in), parry::CollisionModelStatus::kInvalidInput);
    in = cell_input();
    const parry::LinkPrimitive extra = in.robot[2];
    in.robot.resize(40, extra);
    parry::CollisionModel model;
    parry::ErrorText error;
    EXPECT_EQ(build(in, model, error), parry::CollisionModelStatus::kOverCapacity);
    EXPECT_NE(std::strstr(error.c_str(), "kMaxRobotPrimitives"), nullptr) << error.c_str();
    EXPECT_EQ(model.robot_primitive_count(), 0);  // a failed build leaves the model empty
}

TEST(CollisionModel, InputFromCell) {
    parry::CellConfig cell;
    cell.robot.base_xy = Eigen::Vector2d(1, 2);
    cell.robot.pedestal_height = 0.45;
    cell.robot.pedestal_half_xy = Eigen::Vector2d(0.3, 0.3);
    cell.collision.margin = 0.03;
    cell.collision.self_margin = 0.004;
    cell.obstacle_count = 1;
    cell.obstacles[0] = pole("pole", 2, 2, 0.04, 3);
    const std::vector<parry::LinkPrimitive> primitives = irb1600_primitives();
    const parry::CollisionModelInput in =
        parry::collision_input_from_cell(cell, parry::irb1600_6_12_geometry(), primitives);
    EXPECT_EQ(in.margin, 0.03);
    EXPECT_EQ(in.self_margin, 0.004);
    EXPECT_EQ(in.obstacles.size(), 1u);
    EXPECT_EQ(in.pedestal_height, 0.45);
    EXPECT_TRUE(in.T_world_base.translation().isApprox(Vector3d(1, 2, 0.45)));
    const auto m = std::make_unique<parry::CollisionModel>();
    parry::ErrorText error;
    ASSERT_EQ(m->build(in, error), parry::CollisionModelStatus::kOk) << error.c_str();
    EXPECT_EQ(m->robot_primitive_count(), 8);
}

// ------------------------------------------------------------------ the sim cell's model
const parry::CellSetup& sim_cell() { return parry::testing::sim_cell_setup(); }

// Every documented pair of the sim cell evaluated with the primitive distances alone, from
// shapes posed here: an independent path to the model's clearance.
double brute_force_clearance(const parry::CellSetup& cell, const parry::JointVector& q) {
    using parry::geom::distance;
    Isometry3d frames[parry::kArmFrameCount];
    parry::forward_links(cell.geometry(), q, frames);
    auto pose_of = [&](int body) { return body == 0 ? Isometry3d::Identity() : frames[body - 1]; };
    struct Posed {
        int body;
        Shape shape;
    };
    std::vector<Posed> robot;
    for (const parry::LinkPrimitive& p : parry::link_primitives(cell.robot)) {
        const Isometry3d T = pose_of(p.link);
        robot.push_back({p.link, p.kind == parry::PrimitiveKind::kBox
                                     ? parry::geom::box(T * p.p0, T.linear() * p.rotation, p.half, p.radius)
                                     : parry::geom::capsule(T * p.p0, T * p.p1, p.radius)});
    }
    const parry::ShieldConfig& shield = cell.config.shield;
    const Isometry3d tool0 = pose_of(parry::kBodyTool0);
    robot.push_back({parry::kBodyTool0,
                     parry::geom::box(tool0 * Vector3d(0, 0, shield.offset - 0.5 * shield.thickness), tool0.linear(),
                                      Vector3d(0.5 * shield.side, 0.5 * shield.side, 0.5 * shield.thickness))});
    const Isometry3d base_world = cell.T_world_base.inverse();
    const double margin = cell.config.collision.margin;
    const double self_margin = cell.config.collision.self_margin;
    const parry::geom::HalfSpace floor{base_world.linear() * Vector3d::UnitZ(), -cell.T_world_base.translation().z()};
    const double h = cell.config.robot.pedestal_height;
    const Shape pedestal = parry::geom::box(
        Vector3d(0, 0, -0.5 * h), Matrix3d::Identity(),
        Vector3d(cell.config.robot.pedestal_half_xy.x(), cell.config.robot.pedestal_half_xy.y(), 0.5 * h));
    double best = std::numeric_limits<double>::infinity();
    for (const Posed& a : robot) {
        for (const Posed& b : robot) {
            for (const parry::BodyPair& pair : parry::kDefaultSelfPairs) {
                if (a.body == pair.a && b.body == pair.b)
                    best = std::min(best, distance(a.shape, b.shape, self_margin));
            }
        }
        if (a.body >= 2) {
            best = std::min(best, distance(a.shape, floor, margin));
            best = std::min(best, distance(a.shape, pedestal, margin));
        }
        if (a.body >= 1) {
            for (int k = 0; k < cell.config.obstacle_count; ++k) {
                const parry::Obstacle& o = cell.config.obstacles[k];
                const Shape pole = parry::geom::capsule(
                    base_world * o.center, base_world * Vector3d(o.center + Vector3d(0, 0, o.height)), o.radius);
                best = std::min(best, distance(a.shape, pole, margin));
            }
        }
    }
    return best;
}

TEST(SimCellModel, ClearanceEqualsEveryPairEvaluated) {
    const parry::CellSetup& cell = sim_cell();
    ASSERT_EQ(cell.config.obstacle_count, 1);
    ASSERT_EQ(cell.config.obstacles[0].kind, parry::ObstacleKind::kCylinder);
    Rng r(2024);
    int colliding = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        parry::JointVector q;
        for (int j = 0; j < parry::kJointCount; ++j) q[j] = r.uni(cell.limits().lower[j], cell.limits().upper[j]);
        const double c = cell.collision->clearance(q);
        ASSERT_NEAR(c, brute_force_clearance(cell, q), 1e-12) << trial;
        colliding += c <= 0.0;
    }
    EXPECT_GT(colliding, 100);
    EXPECT_LT(colliding, 1900);
}

// home + s(t) (goal - home), s a smoothstep over [0, duration].
struct SmoothMove {
    parry::JointVector home;
    parry::JointVector goal;
    double duration;
    parry::JointVector operator()(double t) const {
        const double u = std::clamp(t / duration, 0.0, 1.0);
        return home + u * u * (3.0 - 2.0 * u) * (goal - home);
    }
};

// A few degrees on every joint, from the sim cell's home: clear of everything all the way.
parry::JointVector small_step_from_home() {
    parry::JointVector delta;
    delta << 0.05, 0.05, -0.05, 0.1, 0.05, 0.3;
    return delta;
}

TEST(SimCellModel, LeverArmsBoundTheArm) {
    const parry::CollisionModel& m = *sim_cell().collision;
    // Joint 1's lever arm at least reaches the shield's far corner at home; each joint's is at
    // least the next one's (it carries everything the next one carries).
    const parry::JointVector home = sim_cell().config.robot.home;
    EXPECT_GT(m.lever_arm(1), 0.749 + 0.15);
    for (int j = 1; j < parry::kJointCount; ++j) EXPECT_GE(m.lever_arm(j), m.lever_arm(j + 1)) << j;
    // No primitive vertex gets farther from an axis than the bound, at random configurations.
    Rng r(5);
    for (int trial = 0; trial < 200; ++trial) {
        parry::JointVector q = home;
        for (int j = 0; j < parry::kJointCount; ++j) q[j] += r.uni(-1.0, 1.0);
        Isometry3d frames[parry::kArmFrameCount];
        parry::forward_links(sim_cell().geometry(), q, frames);
        Isometry3d poses[8];
        poses[0] = Isometry3d::Identity();
        for (int b = 1; b < 8; ++b) poses[b] = frames[b - 1];
        Shape posed[parry::kMaxRobotPrimitives];
        m.posed_primitives(poses, posed);
        for (int i = 0; i < m.robot_primitive_count(); ++i) {
            const int body = m.primitive_body(i);
            for (int j = 1; j <= std::min(body, parry::kJointCount); ++j) {
                const Vector3d origin = frames[j - 1].translation();
                const Vector3d axis = frames[j - 1].linear().col(j == 1 ? 2 : (j == 4 || j == 6 ? 0 : 1));
                for (const Vector3d& p : sample_core(posed[i], 3).pts) {
                    const Vector3d off = p - origin;
                    const double to_axis = (off - off.dot(axis) * axis).norm() + posed[i].radius;
                    ASSERT_LE(to_axis, m.lever_arm(j) + 1e-12) << "joint " << j << " primitive " << i;
                }
            }
        }
    }
}

TEST(SimCellModel, ShortMoveAroundHomeIsCertified) {
    const parry::CellSetup& cell = sim_cell();
    const parry::CollisionModel& m = *cell.collision;
    const parry::JointVector home = cell.config.robot.home;
    const parry::JointVector delta = small_step_from_home();
    const SmoothMove move{home, home + delta, 0.3};
    const double step = cell.config.collision.max_joint_step;
    const parry::CertifyResult r = m.certify_motion(move, move.duration, step, 0.0, 1000);
    ASSERT_EQ(r.status, parry::CertifyStatus::kCertified);
    EXPECT_EQ(r.time, move.duration);
    // J6 (7.854 rad/s) is the fastest joint: one sample per 0.02 / 7.854 s.
    EXPECT_EQ(r.samples, static_cast<int>(std::ceil(move.duration * 7.854 / step)) + 1);
    EXPECT_LE(r.sample_period, step / 7.854);
    EXPECT_NEAR(r.swept_margin, m.swept_margin(r.sample_period), 0.0);
    EXPECT_GT(r.swept_margin, 0.005);
    EXPECT_LT(r.swept_margin, 0.03);
    // A required clearance the home pose lacks refuses the motion at its start.
    const double at_home = m.clearance(home);
    const parry::CertifyResult tight = m.certify_motion(move, move.duration, step, at_home, 1000);
    EXPECT_EQ(tight.status, parry::CertifyStatus::kColliding);
    EXPECT_EQ(tight.time, 0.0);
    // Standing still is a motion too: one sample.
    const parry::CertifyResult still = m.certify_motion(move, 0.0, step, 0.0, 1);
    EXPECT_EQ(still.status, parry::CertifyStatus::kCertified);
    EXPECT_EQ(still.samples, 1);
}

TEST(SimCellModel, SwingIntoThePoleIsRefusedBeforeTheContact) {
    const parry::CellSetup& cell = sim_cell();
    const parry::CollisionModel& m = *cell.collision;
    const parry::JointVector home = cell.config.robot.home;
    // The pole stands at world (0.75, 0.45), 0.54 rad to the left of the shield at home and just
    // beyond its reach: turning J1 towards it while J2 leans the arm forward drives the shield in.
    parry::JointVector goal = home;
    goal[0] = 0.54;
    goal[1] = 0.4;
    const SmoothMove move{home, goal, 0.6};  // peak speeds 1.35 and 1.25 rad/s, within the limits
    const double step = cell.config.collision.max_joint_step;
    const parry::CertifyResult r = m.certify_motion(move, move.duration, step, 0.0, 1000);
    ASSERT_EQ(r.status, parry::CertifyStatus::kColliding);

    // Fine scans: the first contact (clearance 0) and the first instant below what a sample needs.
    double contact = -1.0;
    double below_required = -1.0;
    for (double t = 0.0; t <= move.duration && contact < 0.0; t += 1e-5) {
        const double c = m.clearance(move(t));
        if (below_required < 0.0 && c < r.swept_margin) below_required = t;
        if (c <= 0.0) contact = t;
    }
    ASSERT_GT(contact, 0.0);
    Isometry3d frames[parry::kArmFrameCount];
    parry::forward_links(cell.geometry(), move(contact), frames);
    EXPECT_NE(std::strstr(m.describe(m.closest_pair_arm(frames)).c_str(), "'pole'"), nullptr)
        << m.describe(m.closest_pair_arm(frames)).c_str();
    EXPECT_LE(r.time, contact + r.sample_period);
    EXPECT_GE(r.time, below_required - 1e-5);
    EXPECT_LE(r.time, below_required + r.sample_period);
    std::printf("pole contact at %.4f s, refused at the sample %.4f s (swept margin %.4f m)\n", contact, r.time,
                r.swept_margin);
}

TEST(SimCellModel, CertificationRefusesWhatItCannotBound) {
    const parry::CellSetup& cell = sim_cell();
    const parry::CollisionModel& m = *cell.collision;
    const parry::JointVector home = cell.config.robot.home;
    const parry::JointVector delta = small_step_from_home();
    const double step = cell.config.collision.max_joint_step;
    // Too long for the budget: refused before anything is evaluated.
    int calls = 0;
    const SmoothMove slow{home, home + delta, 30.0};
    const auto counted = [&](double t) {
        ++calls;
        return slow(t);
    };
    const parry::CertifyResult budget = m.certify_motion(counted, slow.duration, step, 0.0, 1000);
    EXPECT_EQ(budget.status, parry::CertifyStatus::kBudgetExceeded);
    EXPECT_GT(budget.samples, 1000);
    EXPECT_EQ(calls, 0);
    // Faster than the joint speed limits: the sample spacing gives it away.
    const SmoothMove jump{home, home + 10.0 * delta, 0.1};
    const parry::CertifyResult fast = m.certify_motion(jump, jump.duration, step, 0.0, 1000);
    EXPECT_EQ(fast.status, parry::CertifyStatus::kTooFast);
    EXPECT_GT(fast.time, 0.0);
    // Nonsense arguments.
    EXPECT_EQ(m.certify_motion(slow, -1.0, step, 0.0, 1000).status, parry::CertifyStatus::kInvalidArgument);
    EXPECT_EQ(m.certify_motion(slow, 0.3, 0.0, 0.0, 1000).status, parry::CertifyStatus::kInvalidArgument);
    const auto nan_at_end = [&](double t) { return t < 0.3 ? slow(t) : parry::JointVector::Constant(std::nan("")); };
    const parry::CertifyResult nan = m.certify_motion(nan_at_end, 0.3, step, 0.0, 1000);
    EXPECT_EQ(nan.status, parry::CertifyStatus::kInvalidArgument);
    EXPECT_EQ(nan.time, 0.3);
    // A model without speed limits cannot bound anything.
    const std::vector<parry::LinkPrimitive> primitives = parry::link_primitives(cell.robot);
    parry::CollisionModelInput in = parry::collision_input_from_cell(cell.config, cell.geometry(), primitives);
    in.max_velocity.setZero();
    const auto unlimited = std::make_unique<parry::CollisionModel>();
    parry::ErrorText error;
    ASSERT_EQ(unlimited->build(in, error), parry::CollisionModelStatus::kOk);
    EXPECT_EQ(unlimited->certify_motion(slow, 0.3, step, 0.0, 1000).status, parry::CertifyStatus::kInvalidArgument);
}

}  // namespace
