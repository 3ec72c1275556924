#pragma once
// The methods of include/parry/collision_distance.hpp as inline functions, for the two files that
// run them: collision_distance.cpp, which gives them their out-of-line definitions, and
// collision_model.cpp, whose query loop inlines them as it did when they lived in the header.
//
// Methods (all exact up to rounding, ~1e-12 m at metre scale):
//   point–point, point–segment, point–box    closed form
//   segment–segment                          unconstrained minimiser if inside [0,1]², else the best
//                                            of the four boundary edges (robust when parallel or
//                                            when either segment has zero length)
//   segment–box (incl. rectangle)            squared distance along the segment is a convex
//                                            piecewise quadratic in t; its pieces change where the
//                                            segment crosses a slab plane, so each of the ≤ 7 pieces
//                                            is minimised in closed form
//   box–box (incl. rectangle–box)            GJK on support functions (boxes are polytopes, so GJK
//                                            terminates on the exact closest features)
//   anything–half-space                      closed form via the support function
#include <Eigen/Geometry>  // cross(), which Eigen/Core only declares
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "parry/collision_distance.hpp"

namespace parry::geom::kernels {

using Eigen::Matrix3d;
using Eigen::Vector3d;

[[nodiscard]] inline double point_segment_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b) {
    const Eigen::Vector3d d = b - a;
    const double dd = d.squaredNorm();
    double t = dd > 0.0 ? (p - a).dot(d) / dd : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return (a + t * d - p).squaredNorm();
}
[[nodiscard]] inline double point_box_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& centre,
                                         const Eigen::Matrix3d& axes, const Eigen::Vector3d& half) {
    const Eigen::Vector3d r = p - centre;
    double s = 0.0;
    for (int i = 0; i < 3; ++i) {  // (axesᵀ r)_i against the half-extent
        const double x = axes(0, i) * r[0] + axes(1, i) * r[1] + axes(2, i) * r[2];
        const double e = (x < 0.0 ? -x : x) - half[i];
        if (e > 0.0) s += e * e;
    }
    return s;
}

inline double swept(double core_sq, double radii) {
    const double d = std::sqrt(core_sq) - radii;
    return d > 0.0 ? d : 0.0;
}

// Squared distance from p (box frame) to the origin-centred axis-aligned box `half`.
inline double point_aabb_sq_local(const Vector3d& p, const Vector3d& half) {
    double s = 0.0;
    for (int i = 0; i < 3; ++i) {
        const double e = std::abs(p[i]) - half[i];
        if (e > 0.0) s += e * e;
    }
    return s;
}

// ---------------------------------------------------------------- GJK
inline Vector3d core_centre(const Shape& s) { return s.kind == CoreKind::kSegment ? Vector3d(0.5 * (s.a + s.b)) : s.a; }

// A point of the core maximising dir·x.
inline Vector3d support(const Shape& s, const Vector3d& dir) {
    switch (s.kind) {
        case CoreKind::kPoint: return s.a;
        case CoreKind::kSegment: return dir.dot(s.b - s.a) > 0.0 ? s.b : s.a;
        case CoreKind::kBox: {
            Vector3d r = s.a;
            for (int i = 0; i < 3; ++i) {
                const double k = s.axes.col(i).dot(dir);
                r += (k >= 0.0 ? s.half[i] : -s.half[i]) * s.axes.col(i);
            }
            return r;
        }
    }
    return s.a;
}

struct Simplex {
    Vector3d p[4];
    int n = 0;
};

// Closest point to the origin on segment p[ia]p[ib]; writes the surviving vertex indices.
inline double closest_on_segment(const Vector3d& A, const Vector3d& B, Vector3d& out, int keep[2], int& m, int ia,
                                 int ib) {
    const Vector3d d = B - A;
    const double dd = d.squaredNorm();
    const double t = dd > 0.0 ? -A.dot(d) / dd : 0.0;
    if (t <= 0.0) {
        out = A;
        keep[0] = ia;
        m = 1;
    } else if (t >= 1.0) {
        out = B;
        keep[0] = ib;
        m = 1;
    } else {
        out = A + t * d;
        keep[0] = ia;
        keep[1] = ib;
        m = 2;
    }
    return out.squaredNorm();
}

// Closest point to the origin on triangle (A,B,C) = (p[ia],p[ib],p[ic]), by Voronoi regions.
inline double closest_on_triangle(const Vector3d& A, const Vector3d& B, const Vector3d& C, Vector3d& out, int keep[3],
                                  int& m, int ia, int ib, int ic) {
    const Vector3d ab = B - A;
    const Vector3d ac = C - A;
    const double d1 = -ab.dot(A);
    const double d2 = -ac.dot(A);
    if (d1 <= 0.0 && d2 <= 0.0) {
        out = A;
        keep[0] = ia;
        m = 1;
        return out.squaredNorm();
    }
    const double d3 = -ab.dot(B);
    const double d4 = -ac.dot(B);
    if (d3 >= 0.0 && d4 <= d3) {
        out = B;
        keep[0] = ib;
        m = 1;
        return out.squaredNorm();
    }
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        const double t = d1 / (d1 - d3);
        out = A + t * ab;
        keep[0] = ia;
        keep[1] = ib;
        m = 2;
        return out.squaredNorm();
    }
    const double d5 = -ab.dot(C);
    const double d6 = -ac.dot(C);
    if (d6 >= 0.0 && d5 <= d6) {
        out = C;
        keep[0] = ic;
        m = 1;
        return out.squaredNorm();
    }
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        const double t = d2 / (d2 - d6);
        out = A + t * ac;
        keep[0] = ia;
        keep[1] = ic;
        m = 2;
        return out.squaredNorm();
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        out = B + t * (C - B);
        keep[0] = ib;
        keep[1] = ic;
        m = 2;
        return out.squaredNorm();
    }
    // Face region. Project onto the plane (more accurate than the barycentric sum far from the
    // origin); fall back to the edges when the triangle is degenerate (collinear vertices).
    const Vector3d nrm = ab.cross(ac);
    const double nn = nrm.squaredNorm();
    if (nn <= 1e-28 * ab.squaredNorm() * ac.squaredNorm() || nn == 0.0) {
        Vector3d o;
        int k[2];
        int mm = 0;
        double best = closest_on_segment(A, B, out, keep, m, ia, ib);
        double s = closest_on_segment(A, C, o, k, mm, ia, ic);
        if (s < best) {
            best = s;
            out = o;
            keep[0] = k[0];
            keep[1] = k[1];
            m = mm;
        }
        s = closest_on_segment(B, C, o, k, mm, ib, ic);
        if (s < best) {
            best = s;
            out = o;
            keep[0] = k[0];
            keep[1] = k[1];
            m = mm;
        }
        return best;
    }
    out = nrm * (nrm.dot(A) / nn);
    keep[0] = ia;
    keep[1] = ib;
    keep[2] = ic;
    m = 3;
    return out.squaredNorm();
}

// Replaces the simplex by the smallest sub-simplex supporting its closest point to the origin and
// writes that point to v. Returns false when the origin lies inside the tetrahedron.
inline bool reduce_simplex(Simplex& s, Vector3d& v) {
    int keep[3] = {0, 0, 0};
    int m = 0;
    switch (s.n) {
        case 1: v = s.p[0]; return true;
        case 2: closest_on_segment(s.p[0], s.p[1], v, keep, m, 0, 1); break;
        case 3: closest_on_triangle(s.p[0], s.p[1], s.p[2], v, keep, m, 0, 1, 2); break;
        default: {
            // Faces opposite each vertex o.
            static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
            const double scale = std::max({s.p[0].norm(), s.p[1].norm(), s.p[2].norm(), s.p[3].norm(), 1e-300});
            double best = std::numeric_limits<double>::infinity();
            bool any_outside = false;
            for (int o = 0; o < 4; ++o) {
                const Vector3d& P = s.p[kFace[o][0]];
                const Vector3d& Q = s.p[kFace[o][1]];
                const Vector3d& R = s.p[kFace[o][2]];
                const Vector3d nrm = (Q - P).cross(R - P);
                const double s_origin = -nrm.dot(P);
                const double s_opp = nrm.dot(s.p[o] - P);
                // A flat tetrahedron gives no reliable side test: look at this face anyway.
                const bool flat = std::abs(s_opp) <= 1e-13 * nrm.norm() * scale;
                if (!flat && s_origin * s_opp >= 0.0) continue;  // origin on the inner side
                any_outside = true;
                Vector3d c;
                int k[3];
                int mm = 0;
                const double d = closest_on_triangle(P, Q, R, c, k, mm, kFace[o][0], kFace[o][1], kFace[o][2]);
                if (d < best) {
                    best = d;
                    v = c;
                    m = mm;
                    for (int i = 0; i < mm; ++i) keep[i] = k[i];
                }
            }
            if (!any_outside) return false;
            break;
        }
    }
    Vector3d np[3];
    for (int i = 0; i < m; ++i) np[i] = s.p[keep[i]];
    for (int i = 0; i < m; ++i) s.p[i] = np[i];
    s.n = m;
    return true;
}

// ---------------------------------------------------------------- core distances
[[nodiscard]] inline double segment_segment_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                               const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
    const Eigen::Vector3d d1 = p1 - p0;
    const Eigen::Vector3d d2 = q1 - q0;
    const Eigen::Vector3d r = p0 - q0;
    const double a = d1.squaredNorm();
    const double e = d2.squaredNorm();
    const double b = d1.dot(d2);
    const double c = d1.dot(r);
    const double f = d2.dot(r);
    const double denom = a * e - b * b;
    // Minimise |r + s d1 − t d2|² over [0,1]². If the unconstrained minimiser (defined only for
    // non-parallel, non-degenerate segments) lies in the square it is the answer (strict
    // convexity). Otherwise the minimum is on the square's boundary: four point–segment problems,
    // each exact and well conditioned whatever the segments' relative direction.
    if (denom > 1e-12 * a * e) {
        const double s = (b * f - c * e) / denom;
        const double t = (a * f - b * c) / denom;
        if (s >= 0.0 && s <= 1.0 && t >= 0.0 && t <= 1.0) return (r + s * d1 - t * d2).squaredNorm();
    }
    const double m0 = point_segment_sq(p0, q0, q1);
    const double m1 = point_segment_sq(p1, q0, q1);
    const double m2 = point_segment_sq(q0, p0, p1);
    const double m3 = point_segment_sq(q1, p0, p1);
    return std::min(std::min(m0, m1), std::min(m2, m3));
}

[[nodiscard]] inline double segment_aabb_sq_local(const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                                                  const Eigen::Vector3d& half) {
    // f(t) = Σ_i φ_i(p_i + t d_i), φ_i(x) = max(0, |x| − h_i)²: convex, C¹, quadratic between the
    // parameters where the segment crosses a plane x_i = ±h_i. On each piece an axis is either
    // below (−h), inside, or above (+h); the piece's quadratic A t² + 2 B t + C is minimised in
    // closed form, and the candidate is evaluated by the exact point–box formula.
    double t[8];
    int n = 0;
    t[n++] = 0.0;
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) continue;
        const double inv = 1.0 / d[i];
        const double ta = (-half[i] - p[i]) * inv;
        const double tb = (half[i] - p[i]) * inv;
        if (ta > 0.0 && ta < 1.0) t[n++] = ta;
        if (tb > 0.0 && tb < 1.0 && tb != ta) t[n++] = tb;
    }
    t[n++] = 1.0;
    // insertion sort (n <= 8)
    for (int i = 2; i < n - 1; ++i) {
        const double x = t[i];
        int j = i - 1;
        while (j >= 1 && t[j] > x) {
            t[j + 1] = t[j];
            --j;
        }
        t[j + 1] = x;
    }
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k + 1 < n; ++k) {
        const double lo = t[k];
        const double hi = t[k + 1];
        const double mid = 0.5 * (lo + hi);
        double A = 0.0;
        double B = 0.0;
        for (int i = 0; i < 3; ++i) {
            const double x = p[i] + mid * d[i];
            double s;
            if (x > half[i]) {
                s = half[i];
            } else if (x < -half[i]) {
                s = -half[i];
            } else {
                continue;
            }
            A += d[i] * d[i];
            B += d[i] * (p[i] - s);
        }
        double ts;
        if (A > 0.0) {
            ts = -B / A;
            ts = ts < lo ? lo : (ts > hi ? hi : ts);
        } else {
            ts = B > 0.0 ? lo : hi;  // B == 0 too: the piece is flat (inside: 0)
        }
        const double v = point_aabb_sq_local(p + ts * d, half);
        if (v < best) {
            best = v;
            if (best == 0.0) return 0.0;
        }
        // f is convex: a minimiser short of the piece's right end is the global minimiser.
        if (ts < hi) break;
    }
    return best;
}

[[nodiscard]] inline double segment_box_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                           const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                                           const Eigen::Vector3d& half) {
    const Eigen::Vector3d r = p0 - centre;
    const Eigen::Vector3d e = p1 - p0;
    Eigen::Vector3d pl;
    Eigen::Vector3d dl;
    for (int i = 0; i < 3; ++i) {  // axesᵀ · r, axesᵀ · e
        pl[i] = axes(0, i) * r[0] + axes(1, i) * r[1] + axes(2, i) * r[2];
        dl[i] = axes(0, i) * e[0] + axes(1, i) * e[1] + axes(2, i) * e[2];
    }
    return segment_aabb_sq_local(pl, dl, half);
}

[[nodiscard]] inline double gjk_core_distance(const Shape& s, const Shape& t) {
    // Exact for polytope cores (points, segments, boxes): GJK's support points are vertices, the
    // simplex reaches the closest features in finitely many steps and the duality gap then closes
    // to rounding. Tolerances are absolute in metres.
    constexpr double kGapTol = 1e-12;  // stop when upper − lower bound ≤ this
    constexpr double kZeroSq = 1e-24;  // |v| ≤ 1e-12 m counts as touching
    constexpr int kMaxIterations = 64;

    Simplex simplex;
    // A genuine point of A − B.
    Eigen::Vector3d v = core_centre(s) - core_centre(t);
    if (v.squaredNorm() <= kZeroSq) return 0.0;
    simplex.p[0] = v;
    simplex.n = 1;
    for (int iter = 0; iter < kMaxIterations; ++iter) {
        const double vv = v.squaredNorm();
        const Eigen::Vector3d w = support(s, -v) - support(t, v);
        // w minimises x·v over A − B, so the distance is at least v·w/|v|.
        if (vv - v.dot(w) <= kGapTol * std::sqrt(vv)) return std::sqrt(vv);
        for (int k = 0; k < simplex.n; ++k) {
            if (simplex.p[k] == w) return std::sqrt(vv);
        }
        simplex.p[simplex.n++] = w;
        Eigen::Vector3d nv;
        if (!reduce_simplex(simplex, nv)) return 0.0;
        const double nvv = nv.squaredNorm();
        if (nvv <= kZeroSq) return 0.0;
        if (nvv >= vv) return std::sqrt(vv);  // no progress: rounding floor reached
        v = nv;
    }
    return v.norm();
}

[[nodiscard]] inline double core_min_along(const Shape& s, const Eigen::Vector3d& normal) {
    switch (s.kind) {
        case CoreKind::kPoint: return normal.dot(s.a);
        case CoreKind::kSegment: return std::min(normal.dot(s.a), normal.dot(s.b));
        case CoreKind::kBox: {
            double m = normal.dot(s.a);
            for (int i = 0; i < 3; ++i) m -= s.half[i] * std::abs(normal.dot(s.axes.col(i)));
            return m;
        }
    }
    return normal.dot(s.a);
}

// ---------------------------------------------------------------- swept distances (>= 0)
[[nodiscard]] inline double distance(const Shape& s, const Shape& t, double inflate) {
    const Shape* x = &s;
    const Shape* y = &t;
    if (x->kind > y->kind) std::swap(x, y);
    const double radii = x->radius + y->radius + inflate;
    switch (x->kind) {
        case CoreKind::kPoint:
            switch (y->kind) {
                case CoreKind::kPoint: return swept((x->a - y->a).squaredNorm(), radii);
                case CoreKind::kSegment: return swept(point_segment_sq(x->a, y->a, y->b), radii);
                case CoreKind::kBox: return swept(point_box_sq(x->a, y->a, y->axes, y->half), radii);
            }
            break;
        case CoreKind::kSegment:
            if (y->kind == CoreKind::kSegment) {
                return swept(segment_segment_sq(x->a, x->b, y->a, y->b), radii);
            }
            return swept(segment_box_sq(x->a, x->b, y->a, y->axes, y->half), radii);
        case CoreKind::kBox: {
            const double d = kernels::gjk_core_distance(*x, *y) - radii;
            return d > 0.0 ? d : 0.0;
        }
    }
    return 0.0;
}

[[nodiscard]] inline double distance(const Shape& s, const HalfSpace& h, double inflate) {
    const double d = kernels::core_min_along(s, h.normal) - h.offset - s.radius - inflate;
    return d > 0.0 ? d : 0.0;
}

}  // namespace parry::geom::kernels
