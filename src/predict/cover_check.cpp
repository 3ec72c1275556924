#include "predict/cover_check.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "parry/table_query.hpp"

namespace parry::predict {

namespace {

// P(chi^2_3 <= x).
double chi_square_3_cdf(double x) {
    const double h = std::sqrt(0.5 * x);
    return std::erf(h) - std::sqrt(2.0 * x / M_PI) * std::exp(-0.5 * x);
}

// The 14 unit directions: octahedron vertices, then cube vertices.
struct Directions {
    Eigen::Vector3d d[LikelyCrossings::kCount];
    Directions() {
        int n = 0;
        for (int axis = 0; axis < 3; ++axis) {
            for (const double sign : {1.0, -1.0}) {
                d[n] = Eigen::Vector3d::Zero();
                d[n++][axis] = sign;
            }
        }
        const double c = 1.0 / std::sqrt(3.0);
        for (const double x : {c, -c}) {
            for (const double y : {c, -c}) {
                for (const double z : {c, -c}) d[n++] = Eigen::Vector3d(x, y, z);
            }
        }
    }
};
const Directions kDirections;

}  // namespace

double likely_radius(double probability) {
    double lo = 0.0, hi = 100.0;  // r^2
    for (int i = 0; i < 80; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (chi_square_3_cdf(mid) < probability) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return std::sqrt(hi);
}

void likely_crossings(const PlaneCrossing& crossing, const Eigen::Vector3d& plane_normal, double radius,
                      LikelyCrossings& out) {
    out.valid = false;
    if (!crossing.found || !crossing.covariance.allFinite()) return;
    // (u, v, speed * t): an in-plane basis, and the time as metres along the path, so that the
    // decomposition sees comparable magnitudes.
    const Eigen::Vector3d u = plane_normal.unitOrthogonal();
    const Eigen::Vector3d v = plane_normal.cross(u);
    const double speed = crossing.velocity.norm();
    if (!(speed > 0.0)) return;
    Eigen::Matrix<double, 3, 4> B = Eigen::Matrix<double, 3, 4>::Zero();
    B.block<1, 3>(0, 0) = u.transpose();
    B.block<1, 3>(1, 0) = v.transpose();
    B(2, 3) = speed;
    const Eigen::Matrix3d C = B * crossing.covariance * B.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(C);
    if (eigen.info() != Eigen::Success) return;
    const Eigen::Matrix3d root =
        eigen.eigenvectors() * eigen.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() * (radius / kHullInradius);
    for (int i = 0; i < LikelyCrossings::kCount; ++i) {
        const Eigen::Vector3d w = root * kDirections.d[i];
        out.point[i] = crossing.point + w[0] * u + w[1] * v;
        out.time[i] = crossing.time + w[2] / speed;
    }
    out.velocity = crossing.velocity;
    out.valid = true;
}

Coverage coverage(const LikelyCrossings& samples, const Eigen::Vector3d& plate_center,
                  const Eigen::Vector3d& plate_normal, double reach, double ready_by) {
    Coverage c;
    const double closing = plate_normal.dot(samples.velocity);
    if (!samples.valid || !(closing < 0.0)) return c;  // the ball does not fly into the plate's face
    c.stops_all = true;
    c.margin = reach;
    for (int i = 0; i < LikelyCrossings::kCount; ++i) {
        const double dt = plate_normal.dot(plate_center - samples.point[i]) / closing;
        const Eigen::Vector3d at_plate = samples.point[i] + dt * samples.velocity;
        const Eigen::Vector3d offset = at_plate - plate_center;
        c.margin = std::min(c.margin, reach - (offset - offset.dot(plate_normal) * plate_normal).norm());
        if (!within_plate(at_plate, plate_center, plate_normal, reach) || !(samples.time[i] + dt >= ready_by)) {
            c.stops_all = false;  // the other samples cannot change that
            return c;
        }
    }
    return c;
}

namespace {
// f(outer, inner) for every tunnel of the 3 x 3 x 3 x 3 neighbourhood but (outer_cell, inner_cell)
// itself; stops when f returns true.
template <class F>
void for_each_neighbour(const TunnelTable& tunnels, std::int32_t outer_cell, std::int32_t inner_cell, F f) {
    std::int32_t outer_cells[9];
    std::int32_t inner_cells[9];
    const int outer_count = tunnels.outer().neighbourhood(outer_cell, outer_cells);
    const int inner_count = tunnels.inner().neighbourhood(inner_cell, inner_cells);
    for (int o = 0; o < outer_count; ++o) {
        for (int i = 0; i < inner_count; ++i) {
            if (outer_cells[o] == outer_cell && inner_cells[i] == inner_cell) continue;
            if (f(outer_cells[o], inner_cells[i])) return;
        }
    }
}
}  // namespace

CoverChoice covering_trajectory(const TunnelTable& tunnels, const LikelyCrossings& samples, std::int32_t outer_cell,
                                std::int32_t inner_cell, const TunnelAnswer& own, double now, double deadline_margin,
                                Prefer prefer) {
    CoverChoice best;
    const double reach = tunnels.plate_reach();
    const double ready = now + deadline_margin;
    auto consider = [&](std::int32_t o, std::int32_t i, const TunnelAnswer& a) {
        const Coverage c = coverage(samples, a.shield_point, a.shield_normal, reach, ready + a.block_time);
        if (c.stops_all && (!best.found || c.margin > best.margin)) best = {true, o, i, a, c.margin};
    };
    if (!samples.valid) return best;
    if (own.has_trajectory) consider(outer_cell, inner_cell, own);
    if (best.found && prefer == Prefer::kOwn) return best;
    for_each_neighbour(tunnels, outer_cell, inner_cell, [&](std::int32_t o, std::int32_t i) {
        const TunnelAnswer a = tunnels.lookup(o, i);
        if (a.has_trajectory) consider(o, i, a);
        return false;
    });
    return best;
}

TunnelAnswer neighbouring_trajectory(const TunnelTable& tunnels, std::int32_t outer_cell, std::int32_t inner_cell) {
    TunnelAnswer found;
    for_each_neighbour(tunnels, outer_cell, inner_cell, [&](std::int32_t o, std::int32_t i) {
        found = tunnels.lookup(o, i);
        return found.has_trajectory;
    });
    return found;
}

}  // namespace parry::predict
