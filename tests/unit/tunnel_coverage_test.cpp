// Truth test for the tunnel-coverage analysis (tools/domes/tunnel_coverage.hpp,
// tables/CELL-SIZE.md).
//
// Soundness: random tunnels of random DomeGrid domes, random plate positions, sizes and
// tolerances. For every case the analysis calls covered, random straight paths through the
// tunnel (cell corners and edges included) are flown against randomly and adversarially
// perturbed plate poses inside the tolerances, and the exact distance between the ball-centre
// segment and the plate square must be <= r. Zero misses. Besides the plain random cases, every
// random case is re-run with the shield side shrunk until the analysis margin is ~0 ("tight"
// cases), which is where a wrong bound would show.
//
// Tightness: cases the analysis calls uncovered by a clear amount must admit a sampled path that
// misses the unperturbed plate; the fraction is printed and bounded from below.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "domes/tunnel_coverage.hpp"
#include "parry/dome.hpp"

namespace {

using Eigen::Vector3d;
using parry::DomeGrid;
using parry::domes::CoverageQuery;
using parry::domes::CoverageResult;
using parry::domes::make_coverage_query;
using parry::domes::tunnel_coverage;
using parry::domes::tunnel_coverage_at_roll;

// ---------------------------------------------------------------------------------------------
// Exact distances (independent of the code under test).

double point_segment_distance(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
    const Vector3d ab = b - a;
    const double len2 = ab.squaredNorm();
    double t = len2 > 0.0 ? (p - a).dot(ab) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return (a + t * ab - p).norm();
}

// min over s,t in [0,1] of |(p0 + s d0) - (q0 + t d1)|: the convex quadratic's unconstrained
// minimiser if it lies in the square, else the best of the four boundary edges (each a
// point-segment distance). Exact for parallel and degenerate segments too.
double segment_segment_distance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0, const Vector3d& q1) {
    const Vector3d d0 = p1 - p0;
    const Vector3d d1 = q1 - q0;
    const Vector3d r = p0 - q0;
    const double a = d0.dot(d0), b = d0.dot(d1), c = d1.dot(d1), d = d0.dot(r), e = d1.dot(r);
    const double det = a * c - b * b;
    if (det > 1e-14 * a * c) {
        const double s = (b * e - c * d) / det;
        const double t = (a * e - b * d) / det;
        if (s >= 0.0 && s <= 1.0 && t >= 0.0 && t <= 1.0) return ((p0 + s * d0) - (q0 + t * d1)).norm();
    }
    return std::min({point_segment_distance(p0, q0, q1), point_segment_distance(p1, q0, q1),
                     point_segment_distance(q0, p0, p1), point_segment_distance(q1, p0, p1)});
}

struct Plate {
    Vector3d center, u, v, n;  // n = u × v
    double half = 0.0;
};

double point_plate_distance(const Vector3d& p, const Plate& pl) {
    const Vector3d rel = p - pl.center;
    const double a = std::clamp(rel.dot(pl.u), -pl.half, pl.half);
    const double b = std::clamp(rel.dot(pl.v), -pl.half, pl.half);
    return (pl.center + a * pl.u + b * pl.v - p).norm();
}

// Exact distance between the segment [p0, p1] and the (zero-thickness) square plate: 0 if the
// segment pierces the square; otherwise the closest pair involves a segment endpoint against the
// square, or the segment against one of the square's four edges.
double segment_plate_distance(const Vector3d& p0, const Vector3d& p1, const Plate& pl) {
    const double s0 = pl.n.dot(p0 - pl.center);
    const double s1 = pl.n.dot(p1 - pl.center);
    if ((s0 <= 0.0 && s1 >= 0.0) || (s0 >= 0.0 && s1 <= 0.0)) {
        if (s0 != s1) {
            const Vector3d x = p0 + (s0 / (s0 - s1)) * (p1 - p0) - pl.center;
            if (std::abs(x.dot(pl.u)) <= pl.half && std::abs(x.dot(pl.v)) <= pl.half) return 0.0;
        }
    }
    double best = std::min(point_plate_distance(p0, pl), point_plate_distance(p1, pl));
    const Vector3d corner[4] = {pl.center + pl.half * (pl.u + pl.v), pl.center + pl.half * (-pl.u + pl.v),
                                pl.center + pl.half * (-pl.u - pl.v), pl.center + pl.half * (pl.u - pl.v)};
    for (int i = 0; i < 4; ++i) best = std::min(best, segment_segment_distance(p0, p1, corner[i], corner[(i + 1) % 4]));
    return best;
}

TEST(TunnelCoverageTest, ExactDistanceSelfCheck) {
    Plate pl{Vector3d::Zero(), Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ(), 1.0};
    EXPECT_DOUBLE_EQ(segment_plate_distance(Vector3d(0.5, 0.5, -1), Vector3d(0.5, 0.5, 1), pl), 0.0);
    EXPECT_NEAR(segment_plate_distance(Vector3d(1.5, 0, -1), Vector3d(1.5, 0, 1), pl), 0.5, 1e-15);
    EXPECT_NEAR(segment_plate_distance(Vector3d(2, 2, -1), Vector3d(2, 2, 1), pl), std::sqrt(2.0), 1e-15);
    EXPECT_NEAR(segment_plate_distance(Vector3d(0, 0, 0.3), Vector3d(0.2, 0.1, 2), pl), 0.3, 1e-15);
    // Oblique line passing over an edge: closest to the edge x = 1, distance |(w) × d|.
    const Vector3d d = Vector3d(1, 0, 1).normalized();
    const Vector3d q(1.1, 0.0, 0.0);  // crossing point, 0.1 outside the edge
    EXPECT_NEAR(segment_plate_distance(q - 3 * d, q + 3 * d, pl), 0.1 / std::sqrt(2.0), 1e-15);
    // Brute force against dense sampling on random segments.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(-2.0, 2.0);
    for (int i = 0; i < 200; ++i) {
        const Vector3d a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng));
        double brute = 1e9;
        for (int si = 0; si <= 400; ++si) {
            const Vector3d p = a + (si / 400.0) * (b - a);
            brute = std::min(brute, point_plate_distance(p, pl));
        }
        const double exact = segment_plate_distance(a, b, pl);
        EXPECT_LE(exact, brute + 1e-12);
        EXPECT_GE(exact, brute - 0.02);  // sampling step 4/400·√3
    }
}

// ---------------------------------------------------------------------------------------------
// Random tunnels.

struct Case {
    DomeGrid outer, inner;
    std::int32_t oc = 0, ic = 0;
    CoverageQuery q;
};

Vector3d random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> N(0.0, 1.0);
    Vector3d v;
    do v = Vector3d(N(rng), N(rng), N(rng));
    while (v.norm() < 1e-6);
    return v.normalized();
}

Case random_case(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    auto uni = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };
    Case c;
    const Vector3d center(uni(-1, 1), uni(-1, 1), uni(0, 2));
    const Vector3d ih(uni(0.15, 0.8), uni(0.15, 0.8), uni(0.15, 0.8));
    const Vector3d gap(uni(0.25, 1.0), uni(0.25, 1.0), uni(0.25, 1.0));
    const double cell_o = uni(0.06, 0.45);
    const double cell_i = U(rng) < 0.5 ? cell_o : uni(0.06, 0.45);
    c.outer = DomeGrid::make(center, ih + gap, parry::kAllFaces, cell_o);
    c.inner = DomeGrid::make(center, ih, parry::kAllFaces, cell_i);
    c.oc = static_cast<std::int32_t>(U(rng) * c.outer.cell_count) % c.outer.cell_count;
    if (U(rng) < 0.7) {
        // An inner cell on the same face near the outer cell's projection: the tunnels a table
        // would actually keep.
        const int f = c.outer.face_of_cell(c.oc);
        Vector3d p = c.outer.cell_center(c.oc);
        const int a = parry::face_axis(f);
        p[a] = center[a] + parry::face_sign(f) * ih[a];
        const int ua = parry::face_u_axis(f), va = parry::face_v_axis(f);
        p[ua] += (U(rng) - 0.5) * 3.0 * c.inner.cell_du(f);
        p[va] += (U(rng) - 0.5) * 3.0 * c.inner.cell_dv(f);
        c.ic = c.inner.cell_at(f, p);
    } else {
        c.ic = static_cast<std::int32_t>(U(rng) * c.inner.cell_count) % c.inner.cell_count;
    }
    const double frac = U(rng);
    const double side = uni(0.15, 0.6);
    const double r = U(rng) < 0.2 ? 0.0 : uni(0.0, 0.1);
    const double ep = U(rng) < 0.2 ? 0.0 : uni(0.0, 0.03);
    const double et = U(rng) < 0.2 ? 0.0 : uni(0.0, 0.06);
    c.q = make_coverage_query(c.outer, c.oc, c.inner, c.ic, frac, side, r, ep, et);
    c.q.roll_tolerance = U(rng) < 0.7 ? 0.0 : uni(0.0, 0.05);
    return c;
}

Vector3d random_cell_point(const DomeGrid& g, std::int32_t cell, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const double mode = U(rng);
    double fu = U(rng), fv = U(rng);
    if (mode < 0.3) {  // a corner
        fu = fu < 0.5 ? 0.0 : 1.0;
        fv = fv < 0.5 ? 0.0 : 1.0;
    } else if (mode < 0.55) {  // an edge
        if (U(rng) < 0.5)
            fu = fu < 0.5 ? 0.0 : 1.0;
        else
            fv = fv < 0.5 ? 0.0 : 1.0;
    }
    return g.cell_point(cell, fu, fv);
}

Plate nominal_plate(const CoverageQuery& q, const CoverageResult& res) {
    return Plate{q.plate_center, res.plate_u, res.plate_v, res.plate_u.cross(res.plate_v), 0.5 * q.shield_side};
}

// The plate after a pose error: translation delta, roll eps about the axis, then tilt tau about
// the in-plane unit axis k.
Plate perturbed_plate(const Plate& nom, const Vector3d& delta, double eps, const Vector3d& k, double tau) {
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(tau, k) * Eigen::AngleAxisd(eps, nom.n)).toRotationMatrix();
    Plate p = nom;
    p.center = nom.center + delta;
    p.u = R * nom.u;
    p.v = R * nom.v;
    p.n = R * nom.n;
    return p;
}

// Plate poses inside the tolerances to fly the path x → y against: two adversarial ones (the
// displacement and tilt that push this path's crossing outward the most, cf. the bound's
// derivation), three at the tolerance limits in random directions, three random inside.
constexpr int kPosesPerPath = 8;
void trial_plates(const Plate& nom, const CoverageQuery& q, const Vector3d& x, const Vector3d& y, std::mt19937_64& rng,
                  Plate out[kPosesPerPath]) {
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const Vector3d d = (y - x).normalized();
    const double t = nom.n.dot(nom.center - x) / nom.n.dot(d);
    const Vector3d w = x + t * d - nom.center;  // nominal in-plane crossing offset
    const double wu = w.dot(nom.u), wv = w.dot(nom.v);
    // Outward direction of the square at w.
    Vector3d g;
    const double ex = std::abs(wu) - nom.half, ey = std::abs(wv) - nom.half;
    if (ex > 0.0 || ey > 0.0) {
        g = std::max(ex, 0.0) * std::copysign(1.0, wu) * nom.u + std::max(ey, 0.0) * std::copysign(1.0, wv) * nom.v;
    } else {
        g = (ex > ey ? std::copysign(1.0, wu) * nom.u : std::copysign(1.0, wv) * nom.v);
    }
    g.normalize();
    // Plate displacement that moves the crossing outward the most: −Πᵀg (Π: projection onto the
    // plate plane along the path).
    const Vector3d adv = -(g - nom.n * (g.dot(d) / nom.n.dot(d))).normalized();
    const Vector3d what = w.norm() > 1e-9 ? Vector3d(w.normalized()) : g;
    const Vector3d k_adv = nom.n.cross(what).normalized();
    for (int j = 0; j < kPosesPerPath; ++j) {
        Vector3d delta, k;
        double tau, eps;
        if (j < 2) {
            delta = q.position_tolerance * adv;
            k = (j == 0 ? 1.0 : -1.0) * k_adv;
            tau = q.angle_tolerance;
            eps = (U(rng) < 0.5 ? 1.0 : -1.0) * q.roll_tolerance;
        } else {
            const bool extreme = j < 5;
            delta = q.position_tolerance * (extreme ? 1.0 : std::cbrt(U(rng))) * random_unit(rng);
            Vector3d kk = random_unit(rng);
            kk -= kk.dot(nom.n) * nom.n;
            k = kk.normalized();
            tau = q.angle_tolerance * (extreme ? 1.0 : U(rng));
            eps = q.roll_tolerance * (2.0 * U(rng) - 1.0);
            if (extreme) eps = std::copysign(q.roll_tolerance, eps);
        }
        out[j] = perturbed_plate(nom, delta, eps, k, tau);
    }
}

// Like segment_plate_distance, but when the segment pierces the square it returns minus the
// depth of the piercing point inside the square: a continuous "how close was it" measure. The
// ball misses iff this exceeds r.
double segment_plate_signed(const Vector3d& p0, const Vector3d& p1, const Plate& pl) {
    const double s0 = pl.n.dot(p0 - pl.center);
    const double s1 = pl.n.dot(p1 - pl.center);
    if (((s0 <= 0.0 && s1 >= 0.0) || (s0 >= 0.0 && s1 <= 0.0)) && s0 != s1) {
        const Vector3d x = p0 + (s0 / (s0 - s1)) * (p1 - p0) - pl.center;
        const double depth = pl.half - std::max(std::abs(x.dot(pl.u)), std::abs(x.dot(pl.v)));
        if (depth >= 0.0) return -depth;
    }
    return segment_plate_distance(p0, p1, pl);
}

struct SoundnessStats {
    long cases = 0;
    long tight_cases = 0;
    long paths = 0;
    long misses = 0;
    std::vector<double> closest_tight;  // per tight case: max over trials of (signed distance − r)
};

// Flies `n_paths` random paths through the tunnel, each against kPosesPerPath plate poses
// inside the tolerances. Returns the closest call, max of (signed distance − r); must be <= 0.
double check_covered(const Case& c, const CoverageResult& res, int n_paths, std::mt19937_64& rng, SoundnessStats& st) {
    const CoverageQuery& q = c.q;
    const Plate nom = nominal_plate(q, res);
    double closest = -1e9;
    Plate plates[kPosesPerPath];
    for (int i = 0; i < n_paths; ++i) {
        const Vector3d x = random_cell_point(c.outer, c.oc, rng);
        const Vector3d y = random_cell_point(c.inner, c.ic, rng);
        trial_plates(nom, q, x, y, rng, plates);
        for (int j = 0; j < kPosesPerPath; ++j) {
            const double dist = segment_plate_distance(x, y, plates[j]);  // the verdict: exact
            closest = std::max(closest, segment_plate_signed(x, y, plates[j]) - q.ball_radius);
            if (dist > q.ball_radius) {
                ++st.misses;
                if (st.misses <= 5) {
                    ADD_FAILURE() << "miss: margin " << res.margin << " dist " << dist << " r " << q.ball_radius
                                  << " side " << q.shield_side << " ep " << q.position_tolerance << " et "
                                  << q.angle_tolerance << " eroll " << q.roll_tolerance << " pose " << j;
                }
            }
        }
        ++st.paths;
    }
    return closest;
}

TEST(TunnelCoverageTest, CoveredMeansEveryPathIsBlocked) {
    std::mt19937_64 rng(20240611);
    SoundnessStats st;
    constexpr int kCases = 3000;
    constexpr int kPaths = 200;
    for (int n = 0; n < kCases; ++n) {
        Case c = random_case(rng);
        const CoverageResult res = tunnel_coverage(c.q);
        if (res.covered) {
            ++st.cases;
            (void)check_covered(c, res, kPaths, rng, st);
        }
        // Tight variant: shrink the shield until the half-width margin is ~0 (a few µm).
        if (std::isfinite(res.half_width_margin) && res.end_clearance >= 0.0) {
            const double side = c.q.shield_side - 2.0 * res.half_width_margin + 2e-5;
            if (side > 0.05 && side < 3.0) {
                c.q.shield_side = side;
                const CoverageResult tight = tunnel_coverage(c.q);
                if (tight.covered) {
                    EXPECT_LT(tight.half_width_margin, 1e-3);
                    ++st.tight_cases;
                    st.closest_tight.push_back(check_covered(c, tight, kPaths, rng, st));
                }
            }
        }
    }
    std::sort(st.closest_tight.begin(), st.closest_tight.end());
    auto pct = [&](double f) {
        return st.closest_tight[static_cast<std::size_t>(f * static_cast<double>(st.closest_tight.size() - 1))];
    };
    std::printf(
        "soundness: %ld covered random cases + %ld tight cases, %ld paths x %d poses, %ld misses\n"
        "  tight cases, closest call (signed distance - r, m): median %.4f, p90 %.4f, max %.2e\n",
        st.cases, st.tight_cases, st.paths, kPosesPerPath, st.misses, pct(0.5), pct(0.9), pct(1.0));
    EXPECT_EQ(st.misses, 0);
    EXPECT_GT(st.cases, 300);
    EXPECT_GT(st.tight_cases, 1000);
}

// Uncovered by a clear amount => some path misses: the unperturbed plate (zero tolerances), or
// the plate in some pose inside the tolerances (with tolerances). Reported apart for
// the two ways a case fails: the crossings spill over the square (half-width margin < 0), or the
// plate plane comes too close to a cell (end clearance < 0; deliberately conservative, see
// tables/CELL-SIZE.md §4).
TEST(TunnelCoverageTest, UncoveredIsNotWildlyConservative) {
    std::mt19937_64 rng(99);
    struct Bucket {
        const char* what;
        double threshold;
        long cases = 0, found = 0;
        void add(double m, bool miss) {
            if (m < threshold) {
                ++cases;
                found += miss ? 1 : 0;
            }
        }
        [[nodiscard]] double fraction() const {
            return cases ? static_cast<double>(found) / static_cast<double>(cases) : 0.0;
        }
    };
    Bucket buckets[] = {
        {"tolerances, half-width-limited", -0.005}, {"tolerances, half-width-limited", -0.02},
        {"zero tol.,  half-width-limited", -0.002}, {"zero tol.,  half-width-limited", -0.01},
        {"tolerances, end-limited       ", -0.02},  {"zero tol.,  end-limited       ", -0.02},
    };
    for (int n = 0; n < 8000; ++n) {
        const Case c = random_case(rng);
        const CoverageResult res = tunnel_coverage(c.q);
        if (res.covered || !std::isfinite(res.margin)) continue;
        CoverageQuery q0 = c.q;
        q0.position_tolerance = q0.angle_tolerance = q0.roll_tolerance = 0.0;
        const CoverageResult res0 = tunnel_coverage(q0);  // at its own best roll
        // A sampled path (all 16 corner pairs, then 200 random) that misses the plate: the
        // unperturbed one, or (perturb) also any of the trial poses inside the tolerances.
        auto find_miss = [&](const CoverageResult& at, bool perturb) {
            const Plate nom = nominal_plate(c.q, at);
            Plate plates[kPosesPerPath];
            auto misses = [&](const Vector3d& x, const Vector3d& y) {
                if (segment_plate_distance(x, y, nom) > c.q.ball_radius) return true;
                if (!perturb) return false;
                trial_plates(nom, c.q, x, y, rng, plates);
                for (const Plate& pl : plates)
                    if (segment_plate_distance(x, y, pl) > c.q.ball_radius) return true;
                return false;
            };
            Vector3d oc[4], icn[4];
            c.outer.cell_corners(c.oc, oc);
            c.inner.cell_corners(c.ic, icn);
            for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j)
                    if (misses(oc[i], icn[j])) return true;
            for (int i = 0; i < 200; ++i) {
                if (misses(random_cell_point(c.outer, c.oc, rng), random_cell_point(c.inner, c.ic, rng))) return true;
            }
            return false;
        };
        // With tolerances: poses around the reported roll. Without: the unperturbed plate at the
        // zero-tolerance best roll (every roll is then uncovered by the analysis).
        const bool miss_tol = find_miss(res, true);
        const bool miss0 = res0.covered ? false : find_miss(res0, false);
        const bool hw_tol = res.half_width_margin <= res.end_clearance;
        const bool hw_0 = res0.half_width_margin <= res0.end_clearance;
        if (hw_tol) {
            buckets[0].add(res.margin, miss_tol);
            buckets[1].add(res.margin, miss_tol);
        } else {
            buckets[4].add(res.margin, miss_tol);
        }
        if (!res0.covered) {
            if (hw_0) {
                buckets[2].add(res0.margin, miss0);
                buckets[3].add(res0.margin, miss0);
            } else {
                buckets[5].add(res0.margin, miss0);
            }
        }
    }
    std::printf("tightness: uncovered cases with a sampled path that misses the plate\n");
    for (const Bucket& b : buckets)
        std::printf("  %s margin < %6.3f m: %4ld / %4ld = %.3f\n", b.what, b.threshold, b.found, b.cases, b.fraction());
    for (const Bucket& b : buckets) EXPECT_GT(b.cases, 50) << b.what << " " << b.threshold;
    EXPECT_GE(buckets[1].fraction(), 0.95);  // tolerance slack itself is at most ~2 cm here
    EXPECT_GE(buckets[3].fraction(), 0.95);
}

// ---------------------------------------------------------------------------------------------
// Closed forms, invariances, the roll search, speed.

CoverageQuery facing_query(double cell_out, double cell_in, double gap, double frac, double side, double r, double ep,
                           double et) {
    // Outer dome face +x at x = 1 + gap, inner at x = 1, one square cell each, facing each other.
    const DomeGrid outer =
        DomeGrid::make(Vector3d::Zero(), Vector3d(1.0 + gap, cell_out / 2, cell_out / 2), parry::kAllFaces, cell_out);
    const DomeGrid inner =
        DomeGrid::make(Vector3d::Zero(), Vector3d(1.0, cell_in / 2, cell_in / 2), parry::kAllFaces, cell_in);
    return make_coverage_query(outer, outer.first_cell[0], inner, inner.first_cell[0], frac, side, r, ep, et);
}
CoverageQuery facing_query(double cell, double gap, double frac, double side, double r, double ep, double et) {
    return facing_query(cell, cell, gap, frac, side, r, ep, et);
}

TEST(TunnelCoverageTest, FacingCellsClosedForm) {
    // Zero tolerances: the crossings fill the square of half-side c/2 at every plate position.
    for (double frac : {0.1, 0.5, 0.9}) {
        const CoverageResult a = tunnel_coverage(facing_query(0.24, 0.6, frac, 0.30, 0.0, 0.0, 0.0));
        EXPECT_TRUE(a.covered);
        EXPECT_NEAR(a.half_width_margin, 0.15 - 0.12, 1e-12);
        EXPECT_NEAR(std::abs(std::remainder(a.roll, 0.5 * std::numbers::pi)), 0.0, 1e-5);
        // Cells larger than the shield, ball radius rescues the corners: m = r/√2 − (c/2 − h).
        const CoverageResult b = tunnel_coverage(facing_query(0.34, 0.6, frac, 0.30, 0.05, 0.0, 0.0));
        EXPECT_NEAR(b.half_width_margin, 0.05 / std::sqrt(2.0) - (0.17 - 0.15), 1e-9);
        EXPECT_NEAR(b.end_clearance, std::min(frac, 1.0 - frac) * 0.6, 1e-12);
    }
    // Tolerances: A = e_p / cos ψ, B = 1 − cos θ + sin θ tan ψ with ψ = atan(c√2/g) + θ.
    const double c = 0.25, g = 0.6, ep = 0.01, et = 0.02;
    const CoverageResult t = tunnel_coverage(facing_query(c, g, 0.5, 0.30, 0.05, ep, et));
    const double psi = std::atan(c * std::sqrt(2.0) / g) + et;
    EXPECT_NEAR(t.max_line_angle, std::atan(c * std::sqrt(2.0) / g), 1e-12);
    EXPECT_NEAR(t.offset_bound_a, ep / std::cos(psi), 1e-12);
    EXPECT_NEAR(t.offset_bound_b, 1.0 - std::cos(et) + std::sin(et) * std::tan(psi), 1e-12);
    const double slack = 0.05 - t.offset_bound_a - t.offset_bound_b * c / std::sqrt(2.0);
    // The corner crossing (c/2, c/2) may sit `slack` outside the shrunk square's corner.
    EXPECT_NEAR(t.half_width_margin, 0.15 - c / 2 + slack / std::sqrt(2.0), 1e-9);
    EXPECT_TRUE(t.covered);
    // The plate at the outer face itself: the position error can put the plane behind the cell.
    EXPECT_FALSE(tunnel_coverage(facing_query(c, g, 0.0, 0.30, 0.05, ep, et)).covered);
    // Unequal facing cells: the crossings fill the square of half-side ((1-λ) c_O + λ c_I) / 2.
    for (double frac : {0.0, 0.3, 0.7, 1.0}) {
        const CoverageResult u = tunnel_coverage(facing_query(0.30, 0.20, 0.6, frac, 0.30, 0.0, 0.0, 0.0));
        EXPECT_NEAR(u.half_width_margin, 0.15 - ((1 - frac) * 0.30 + frac * 0.20) / 2, 1e-12) << frac;
    }
}

// The worked example of tables/CELL-SIZE.md §7 (s = 0.30, r = 0.05, e_p = 0.01 m, e_θ = 0.02 rad):
// recomputes and prints its numbers so the document cannot drift from the code.
TEST(TunnelCoverageTest, WorkedExample) {
    struct Variant {
        const char* name;
        double r, ep, et, eroll;
    };
    const Variant variants[] = {
        {"baseline", 0.05, 0.01, 0.02, 0.0},    {"+ roll tolerance 0.02", 0.05, 0.01, 0.02, 0.02},
        {"no pose error", 0.05, 0.0, 0.0, 0.0}, {"point ball r = 0", 0.0, 0.01, 0.02, 0.0},
        {"e_p = 0.02", 0.05, 0.02, 0.02, 0.0},  {"e_theta = 0.05", 0.05, 0.01, 0.05, 0.0}};
    auto query = [](double c, double g, double frac, const Variant& v) {
        CoverageQuery q = facing_query(c, g, frac, 0.30, v.r, v.ep, v.et);
        q.roll_tolerance = v.eroll;
        return q;
    };
    std::printf("largest facing square cell c_max (plate mid-way), s = 0.30\n%-24s", "variant");
    const double gaps[] = {0.6, 0.65, 0.35};
    for (double g : gaps) std::printf("  gap %.2f", g);
    std::printf("\n");
    double cmax_baseline_06 = 0.0;
    for (const Variant& v : variants) {
        std::printf("%-24s", v.name);
        for (double g : gaps) {
            double lo = 0.05, hi = 1.0;  // margin decreases with c
            for (int it = 0; it < 40; ++it) {
                const double mid = 0.5 * (lo + hi);
                (tunnel_coverage(query(mid, g, 0.5, v)).covered ? lo : hi) = mid;
            }
            std::printf("  %8.4f", lo);
            if (&v == &variants[0] && g == 0.6) cmax_baseline_06 = lo;
        }
        std::printf("\n");
    }
    EXPECT_NEAR(cmax_baseline_06, 0.3462, 5e-4);
    // c = 0.25 across 0.6 m: margin along the centerline and the covered interval.
    std::printf("c = 0.25, gap 0.60, baseline: fraction -> margin\n");
    double lo = 2.0, hi = -1.0;
    for (int i = 0; i <= 1000; ++i) {
        const double f = i / 1000.0;
        if (tunnel_coverage(query(0.25, 0.6, f, variants[0])).covered) {
            lo = std::min(lo, f);
            hi = std::max(hi, f);
        }
    }
    for (double f : {0.0, 0.02, 0.03, 0.05, 1.0 / 6, 0.5, 5.0 / 6, 0.97, 1.0}) {
        std::printf("  %.3f  %+.4f\n", f, tunnel_coverage(query(0.25, 0.6, f, variants[0])).margin);
    }
    std::printf("  covered for fractions [%.3f, %.3f]\n", lo, hi);
    EXPECT_NEAR(lo, 0.023, 1e-3);
    EXPECT_NEAR(hi, 0.977, 1e-3);
    EXPECT_NEAR(tunnel_coverage(query(0.25, 0.6, 0.5, variants[0])).margin, 0.0505, 1e-4);
}

TEST(TunnelCoverageTest, RollSearchFindsTheBestRoll) {
    std::mt19937_64 rng(5);
    int checked = 0;
    for (int n = 0; n < 400; ++n) {
        const Case c = random_case(rng);
        const CoverageResult res = tunnel_coverage(c.q);
        if (!std::isfinite(res.margin)) continue;
        ++checked;
        const CoverageResult again = tunnel_coverage_at_roll(c.q, res.roll);
        EXPECT_DOUBLE_EQ(again.margin, res.margin);
        EXPECT_NEAR(res.plate_u.dot(res.plate_v), 0.0, 1e-12);
        EXPECT_NEAR(res.plate_u.cross(res.plate_v).dot(c.q.axis.normalized()), 1.0, 1e-12);
        double brute = -1e9;
        for (int i = 0; i < 1500; ++i) {
            brute = std::max(brute, tunnel_coverage_at_roll(c.q, i * 0.5 * std::numbers::pi / 1500).half_width_margin);
        }
        EXPECT_GE(res.half_width_margin, brute - 2e-5) << n;
    }
    EXPECT_GT(checked, 300);
}

TEST(TunnelCoverageTest, RigidMotionInvariance) {
    std::mt19937_64 rng(11);
    for (int n = 0; n < 200; ++n) {
        const Case c = random_case(rng);
        const CoverageResult a = tunnel_coverage(c.q);
        const Eigen::Isometry3d T = Eigen::Translation3d(random_unit(rng)) * Eigen::AngleAxisd(2.0, random_unit(rng));
        CoverageQuery q = c.q;
        for (int i = 0; i < 4; ++i) {
            q.outer_corners[i] = T * c.q.outer_corners[i];
            q.inner_corners[i] = T * c.q.inner_corners[i];
        }
        q.plate_center = T * c.q.plate_center;
        q.axis = T.linear() * c.q.axis;
        const CoverageResult b = tunnel_coverage(q);
        if (!std::isfinite(a.margin)) {
            EXPECT_FALSE(std::isfinite(b.margin));
            continue;
        }
        EXPECT_NEAR(a.margin, b.margin, 1e-9);
        EXPECT_NEAR(a.end_clearance, b.end_clearance, 1e-9);
        EXPECT_NEAR(a.half_width_margin, b.half_width_margin, 1e-7);  // both rolls near-optimal
    }
}

TEST(TunnelCoverageTest, FastEnough) {
    std::mt19937_64 rng(3);
    std::vector<CoverageQuery> qs;
    for (int n = 0; n < 2000; ++n) qs.push_back(random_case(rng).q);
    double sink = 0.0;
    // Process CPU time, not wall time: the build machine is shared.
    const std::clock_t t0 = std::clock();
    constexpr int kRounds = 10;
    for (int k = 0; k < kRounds; ++k)
        for (const CoverageQuery& q : qs) sink += tunnel_coverage(q).roll;
    const std::clock_t t1 = std::clock();
    const double us = 1e6 * static_cast<double>(t1 - t0) / CLOCKS_PER_SEC / (kRounds * static_cast<double>(qs.size()));
    std::printf("tunnel_coverage: %.2f us CPU per call (sink %.1f)\n", us, sink);
    EXPECT_LT(us, 20.0);
}

}  // namespace
