// Tunnel coverage by a square shield; the derivation is in tables/CELL-SIZE.md and summarised in
// tunnel_coverage.hpp. Everything here is closed form on 16 crossing points and 8 cell corners,
// plus a 1-D search over the roll.
#include "domes/tunnel_coverage.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace parry::domes {
namespace {

constexpr int kCornerPairs = 16;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The roll-independent part of the analysis.
struct Prepared {
    bool valid = false;  // every tunnel line crosses every admissible plate plane
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();  // roll reference (reference_u)
    Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();  // axis × e1
    double w1[kCornerPairs] = {};                   // nominal crossings of the corner lines, in (e1, e2)
    double w2[kCornerPairs] = {};
    double slack[kCornerPairs] = {};  // r − A − B|w|: the radius left for the rounded square
    double half = 0.0;                // s / 2
    double end_clearance = -kInf;
    double max_line_angle = 0.0;
    double a = 0.0;
    double b = 0.0;
};

// Largest m such that the point (alpha, beta) lies within `slack` (signed: negative means
// "at least -slack inside") of the square of half-side (half − m).
inline double point_margin(double alpha, double beta, double half, double slack) {
    const double ex = std::abs(alpha) - half;
    const double ey = std::abs(beta) - half;
    const double hi = std::max(ex, ey);
    const double lo = std::min(ex, ey);
    const double spread = hi - lo;
    if (slack <= 0.0 || spread >= slack) return slack - hi;
    // Both shifted excesses positive: the point sits in the rounded corner of radius `slack`.
    return 0.5 * (std::sqrt(2.0 * slack * slack - spread * spread) - (hi + lo));
}

double margin_at(const Prepared& pr, double roll) {
    const double c = std::cos(roll);
    const double s = std::sin(roll);
    double worst = kInf;
    for (int k = 0; k < kCornerPairs; ++k) {
        const double alpha = c * pr.w1[k] + s * pr.w2[k];
        const double beta = -s * pr.w1[k] + c * pr.w2[k];
        worst = std::min(worst, point_margin(alpha, beta, pr.half, pr.slack[k]));
    }
    return worst;
}

// Worst value over tilts τ ∈ [0, θ] of cos τ · along + sin τ · across (across ≥ 0): the largest
// signed distance of a point to a tilted plane, with `along` its nominal signed distance and
// `across` its distance from the plate centre within the nominal plane.
double worst_over_tilt(double along, double across, double theta) {
    if (along <= 0.0 || std::atan2(across, along) >= theta) {
        return std::cos(theta) * along + std::sin(theta) * across;
    }
    return std::hypot(along, across);
}

Prepared prepare(const CoverageQuery& q) {
    Prepared pr;
    const double axis_norm = q.axis.norm();
    if (!(axis_norm > 0.0)) return pr;
    const Eigen::Vector3d a = q.axis / axis_norm;
    pr.axis = a;
    pr.half = 0.5 * q.shield_side;

    // Roll reference: the outer cell's first edge, projected onto the plane orthogonal to a.
    Eigen::Vector3d ref = q.outer_corners[1] - q.outer_corners[0];
    ref -= a.dot(ref) * a;
    if (ref.norm() < 1e-9 * std::max(1.0, (q.outer_corners[1] - q.outer_corners[0]).norm())) {
        ref = q.outer_corners[3] - q.outer_corners[0];
        ref -= a.dot(ref) * a;
    }
    if (ref.norm() < 1e-12) {  // degenerate cell: any direction orthogonal to a
        ref = a.unitOrthogonal();
    }
    pr.e1 = ref.normalized();
    pr.e2 = a.cross(pr.e1);

    const Eigen::Vector3d& p = q.plate_center;
    const double theta = std::max(0.0, q.angle_tolerance);
    const double ep = std::max(0.0, q.position_tolerance);
    const double eroll = std::max(0.0, q.roll_tolerance);

    // End clearance: O must stay on the negative side, I on the positive side of every
    // admissible plate plane.
    double clearance = kInf;
    for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d dx = q.outer_corners[i] - p;
        const double along_x = a.dot(dx);
        const double across_x = (dx - along_x * a).norm();
        clearance = std::min(clearance, -worst_over_tilt(along_x, across_x, theta) - ep);
        const Eigen::Vector3d dy = q.inner_corners[i] - p;
        const double along_y = a.dot(dy);
        const double across_y = (dy - along_y * a).norm();
        clearance = std::min(clearance, -worst_over_tilt(-along_y, across_y, theta) - ep);
    }
    pr.end_clearance = clearance;

    // The 16 corner lines: their nominal crossings and their largest angle to the axis.
    double min_cos = 1.0;
    double wnorm[kCornerPairs];
    for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d& o = q.outer_corners[i];
        const double along_o = a.dot(p - o);
        for (int j = 0; j < 4; ++j) {
            const Eigen::Vector3d d = q.inner_corners[j] - o;
            const double dn = d.norm();
            const double ad = a.dot(d);
            if (!(ad > 1e-12 * std::max(dn, 1e-300))) return pr;  // parallel or backwards
            min_cos = std::min(min_cos, ad / dn);
            const Eigen::Vector3d w = o + (along_o / ad) * d - p;
            const int k = 4 * i + j;
            pr.w1[k] = w.dot(pr.e1);
            pr.w2[k] = w.dot(pr.e2);
            wnorm[k] = std::hypot(pr.w1[k], pr.w2[k]);
        }
    }
    pr.max_line_angle = std::acos(std::clamp(min_cos, -1.0, 1.0));
    const double psi = pr.max_line_angle + theta;
    constexpr double kMaxIncidence = 0.5 * std::numbers::pi - 1e-6;
    if (!(psi < kMaxIncidence)) return pr;
    pr.a = ep / std::cos(psi);
    pr.b = (1.0 - std::cos(theta)) + 2.0 * std::sin(0.5 * eroll) + std::sin(theta) * std::tan(psi);
    const double r = std::max(0.0, q.ball_radius);
    for (int k = 0; k < kCornerPairs; ++k) pr.slack[k] = r - pr.a - pr.b * wnorm[k];
    pr.valid = true;
    return pr;
}

CoverageResult finish(const Prepared& pr, double roll) {
    constexpr double kQuarter = 0.5 * std::numbers::pi;
    roll = std::fmod(roll, kQuarter);
    if (roll < 0.0) roll += kQuarter;
    if (roll >= kQuarter) roll = 0.0;
    CoverageResult res;
    res.roll = roll;
    res.reference_u = pr.e1;
    res.plate_u = std::cos(roll) * pr.e1 + std::sin(roll) * pr.e2;
    res.plate_v = pr.axis.cross(res.plate_u);
    res.end_clearance = pr.end_clearance;
    res.max_line_angle = pr.max_line_angle;
    res.offset_bound_a = pr.a;
    res.offset_bound_b = pr.b;
    if (!pr.valid) {
        res.half_width_margin = -kInf;
        res.margin = -kInf;
        res.covered = false;
        return res;
    }
    res.half_width_margin = margin_at(pr, roll);
    res.margin = std::min(res.half_width_margin, res.end_clearance);
    res.covered = res.margin >= 0.0;
    return res;
}

}  // namespace

CoverageResult tunnel_coverage_at_roll(const CoverageQuery& query, double roll) { return finish(prepare(query), roll); }

CoverageResult tunnel_coverage(const CoverageQuery& query) {
    const Prepared pr = prepare(query);
    if (!pr.valid) return finish(pr, 0.0);

    // The margin has period π/2 in the roll (the square's symmetry). Coarse grid, then a
    // golden-section search on the bracket around the best grid point.
    constexpr int kGrid = 24;
    constexpr double kStep = 0.5 * std::numbers::pi / kGrid;
    int best_i = 0;
    double best = -kInf;
    for (int i = 0; i < kGrid; ++i) {
        const double m = margin_at(pr, i * kStep);
        if (m > best) {
            best = m;
            best_i = i;
        }
    }
    double best_roll = best_i * kStep;
    constexpr double kInvPhi = 0.6180339887498949;
    double lo = best_roll - kStep;
    double hi = best_roll + kStep;
    double x1 = hi - kInvPhi * (hi - lo);
    double x2 = lo + kInvPhi * (hi - lo);
    double f1 = margin_at(pr, x1);
    double f2 = margin_at(pr, x2);
    for (int it = 0; it < 18; ++it) {  // bracket 2·step·0.618^18 ≈ 3e-5 rad
        if (f1 < f2) {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + kInvPhi * (hi - lo);
            f2 = margin_at(pr, x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - kInvPhi * (hi - lo);
            f1 = margin_at(pr, x1);
        }
    }
    if (f1 > best) {
        best = f1;
        best_roll = x1;
    }
    if (f2 > best) best_roll = x2;
    return finish(pr, best_roll);
}

CoverageQuery make_coverage_query(const DomeGrid& outer, std::int32_t outer_cell, const DomeGrid& inner,
                                  std::int32_t inner_cell, double fraction, double shield_side, double ball_radius,
                                  double position_tolerance, double angle_tolerance) {
    CoverageQuery q;
    outer.cell_corners(outer_cell, q.outer_corners);
    inner.cell_corners(inner_cell, q.inner_corners);
    const Eigen::Vector3d co = outer.cell_center(outer_cell);
    const Eigen::Vector3d ci = inner.cell_center(inner_cell);
    q.plate_center = co + fraction * (ci - co);
    const Eigen::Vector3d d = ci - co;
    const double n = d.norm();
    q.axis = n > 0.0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitZ();
    q.shield_side = shield_side;
    q.ball_radius = ball_radius;
    q.position_tolerance = position_tolerance;
    q.angle_tolerance = angle_tolerance;
    return q;
}

}  // namespace parry::domes
