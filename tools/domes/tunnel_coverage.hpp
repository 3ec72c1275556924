#pragma once
// Does a square shield held across a tunnel block every ball that flies through the tunnel?
//
// A tunnel is a pair (outer cell O on D_o, inner cell I on D_i); between the domes a ball's
// centre moves on the straight segment [x, y], x ∈ O, y ∈ I. The shield is a square plate of
// side s (thickness ignored) whose centre is nominally `plate_center` on the centerline and whose
// normal is nominally `axis`. The real pose differs from the nominal one by
//   a translation δ, |δ| ≤ e_p (any direction),
//   a tilt of the normal by at most e_θ (about any axis orthogonal to `axis`), and
//   optionally a roll error about `axis` of at most e_ψ (`roll_tolerance`, default 0).
// (Any rotation error of geodesic angle ≤ e has swing ≤ e and twist ≤ e, so e_θ = e_ψ = e covers
// an SE(3) goal tolerance on the full orientation.)
//
// `covered` is a proof, not an estimate: when it is true, for EVERY x ∈ O, y ∈ I and EVERY pose
// within the tolerances, the segment [x, y] passes within `ball_radius` of the plate, i.e. the
// ball touches the plate before its centre leaves the tunnel. tables/CELL-SIZE.md derives it;
// in short:
//   1. Let P be the nominal plate plane. For fixed y, x ↦ (crossing of line xy with P) is a
//      central projection, which maps the convex cell O onto the convex hull of its corners'
//      images; varying y likewise, every crossing point lies in the convex hull H of the 16
//      crossings w_ij of the corner lines (o_i, c_j).
//   2. The real crossing c of a line whose nominal crossing is w (in-plane offset from the plate
//      centre) satisfies |c − w| ≤ A + B|w| in plate coordinates, with
//         ψ = φ_max + e_θ   (φ_max = largest angle between a tunnel line and the axis, attained
//                            at a corner pair),
//         A = e_p / cos ψ,
//         B = (1 − cos e_θ) + 2 sin(e_ψ/2) + sin e_θ · tan ψ.
//   3. A ball touches the plate if its centre crosses the plate plane within r of the plate
//      square, i.e. inside the square of half-side h = s/2 rounded by r. With sd the signed
//      distance to the square, a sufficient condition is g(w) = sd(w) + A + B|w| ≤ r for every w
//      in H; g is convex, so checking the 16 vertices is enough.
//   4. The crossing must also lie on the segment: every corner of O (of I) must stay behind
//      (beyond) every admissible plate plane: see `end_clearance`.
//
// The shield's roll about the axis is free: `tunnel_coverage` picks the roll that maximises the
// margin (coarse search over [0, π/2) plus golden-section refinement). The reported covered /
// margin are evaluated exactly (within the analysis) at the returned roll, so a non-optimal
// search can only lose margin, never claim coverage wrongly.
#include <Eigen/Core>
#include <cstdint>

#include "parry/dome.hpp"

namespace parry::domes {

struct CoverageQuery {
    Eigen::Vector3d outer_corners[4];                        // cell O, world, in order around the cell (cell_corners())
    Eigen::Vector3d inner_corners[4];                        // cell I, likewise
    Eigen::Vector3d plate_center = Eigen::Vector3d::Zero();  // nominal shield centre, on the centerline
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // centerline direction outer → inner (normalised here)
    double shield_side = 0.0;                                // m, s
    double ball_radius = 0.0;                                // m, r
    double position_tolerance = 0.0;                         // m, e_p: |δ| ≤ e_p, any direction
    double angle_tolerance = 0.0;                            // rad, e_θ: tilt of the plate normal away from `axis`
    double roll_tolerance = 0.0;  // rad, e_ψ: roll error about `axis` around the chosen roll
};

struct CoverageResult {
    bool covered = false;
    // Best in-plane rotation of the square about `axis`, in [0, π/2), measured right-handedly
    // about `axis` from `reference_u` (the outer cell's first edge, corners[1] − corners[0],
    // projected onto the plane orthogonal to `axis`; corners[3] − corners[0] if that is
    // degenerate). plate_u = cos(roll) reference_u + sin(roll) (axis × reference_u).
    double roll = 0.0;
    Eigen::Vector3d reference_u = Eigen::Vector3d::Zero();
    Eigen::Vector3d plate_u = Eigen::Vector3d::Zero();  // unit edge directions of the square;
    Eigen::Vector3d plate_v = Eigen::Vector3d::Zero();  // (plate_u, plate_v, axis) right-handed
    // m: min(half_width_margin, end_clearance). Negative = not proven covered. -inf when some
    // tunnel line is (nearly) parallel to the admissible plate planes.
    double margin = 0.0;
    // m: how much the square's half-side could shrink and still cover (negative: how much it
    // would have to grow), at `roll`.
    double half_width_margin = 0.0;
    // m: worst distance by which the cells' corners clear every admissible plate plane on their
    // own side (negative: some plate pose cuts a cell, so a ball could cross the plane outside
    // the segment between the domes).
    double end_clearance = 0.0;
    double max_line_angle = 0.0;  // rad, φ_max: largest angle between a tunnel line and the axis
    double offset_bound_a = 0.0;  // m, A above
    double offset_bound_b = 0.0;  // B above (dimensionless)
};

[[nodiscard]] CoverageResult tunnel_coverage(const CoverageQuery& query);

// The margin of the same analysis at a given roll (no search). Exposed for tests and tables.
[[nodiscard]] CoverageResult tunnel_coverage_at_roll(const CoverageQuery& query, double roll);

// The query for tunnel (outer cell, inner cell) with the plate centre at `fraction` ∈ [0, 1] of
// the way along the centerline from the outer cell's centre to the inner cell's. Tolerances and
// sizes are copied from the arguments; roll_tolerance stays 0 unless set by the caller.
[[nodiscard]] CoverageQuery make_coverage_query(const DomeGrid& outer, std::int32_t outer_cell, const DomeGrid& inner,
                                                std::int32_t inner_cell, double fraction, double shield_side,
                                                double ball_radius, double position_tolerance, double angle_tolerance);

}  // namespace parry::domes
