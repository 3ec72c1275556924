#include "domes/tunnels.hpp"

#include <algorithm>
#include <cmath>

namespace parry::domes {
namespace {

// Parameter in [0, 1] at which the segment a -> b first touches the closed box, or 2 if never.
double first_touch(const Eigen::Vector3d& center, const Eigen::Vector3d& half, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& b) {
    double enter = 0.0;
    double leave = 1.0;
    const Eigen::Vector3d d = b - a;
    for (int k = 0; k < 3; ++k) {
        const double lo = center[k] - half[k];
        const double hi = center[k] + half[k];
        if (std::abs(d[k]) < 1e-15) {
            if (a[k] < lo || a[k] > hi) return 2.0;
            continue;
        }
        double t0 = (lo - a[k]) / d[k];
        double t1 = (hi - a[k]) / d[k];
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        leave = std::min(leave, t1);
        if (enter > leave) return 2.0;
    }
    return enter;
}

}  // namespace

Tunnel make_tunnel(const DomeGrid& outer, const DomeGrid& inner, std::int32_t outer_cell, std::int32_t inner_cell) {
    Tunnel tunnel;
    tunnel.outer_cell = outer_cell;
    tunnel.inner_cell = inner_cell;
    tunnel.outer_center = outer.cell_center(outer_cell);
    tunnel.inner_center = inner.cell_center(inner_cell);
    const Eigen::Vector3d span = tunnel.inner_center - tunnel.outer_center;
    tunnel.length = span.norm();
    if (tunnel.length > 0.0) tunnel.axis = span / tunnel.length;
    return tunnel;
}

TunnelOpenness tunnel_openness(const DomeGrid& outer, const DomeGrid& inner, std::int32_t outer_cell,
                               std::int32_t inner_cell, int samples_per_edge) {
    TunnelOpenness openness;
    const Eigen::Vector3d outer_normal = face_normal(outer.face_of_cell(outer_cell));
    const Eigen::Vector3d inner_normal = face_normal(inner.face_of_cell(inner_cell));
    // Shrunk by a hair so that a line running along D_i's surface does not count as entering it.
    const Eigen::Vector3d inner_core = inner.half - Eigen::Vector3d::Constant(1e-9);
    for (int au = 0; au < samples_per_edge; ++au) {
        for (int av = 0; av < samples_per_edge; ++av) {
            const Eigen::Vector3d a =
                outer.cell_point(outer_cell, (au + 0.5) / samples_per_edge, (av + 0.5) / samples_per_edge);
            for (int bu = 0; bu < samples_per_edge; ++bu) {
                for (int bv = 0; bv < samples_per_edge; ++bv) {
                    const Eigen::Vector3d b =
                        inner.cell_point(inner_cell, (bu + 0.5) / samples_per_edge, (bv + 0.5) / samples_per_edge);
                    ++openness.lines;
                    const Eigen::Vector3d d = b - a;
                    if (d.dot(outer_normal) >= 0.0 || d.dot(inner_normal) >= 0.0) continue;
                    if (first_touch(inner.center, inner_core, a, b) < 1.0 - 1e-6) continue;
                    ++openness.open_lines;
                }
            }
        }
    }
    return openness;
}

}  // namespace parry::domes
