#pragma once
// Tunnels: every (outer cell, inner cell) pair of the two domes, its centerline, and whether a
// projectile can actually travel through it.
#include <cstdint>

#include "parry/dome.hpp"

namespace parry::domes {

struct Tunnel {
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    Eigen::Vector3d outer_center = Eigen::Vector3d::Zero();  // world
    Eigen::Vector3d inner_center = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, outer -> inner (the ball's direction)
    double length = 0.0;                              // m
};

[[nodiscard]] Tunnel make_tunnel(const DomeGrid& outer, const DomeGrid& inner, std::int32_t outer_cell,
                                 std::int32_t inner_cell);

// How many of the sampled straight lines through the tunnel (a grid of points on each cell,
// every pair) are real projectile paths: they enter D_o through the outer cell and then reach
// the inner cell before touching any other part of D_i. A tunnel with none is pinched: no ball
// can come through it, so it needs no trajectory.
struct TunnelOpenness {
    int lines = 0;
    int open_lines = 0;
    [[nodiscard]] bool pinched() const { return open_lines == 0; }
};

[[nodiscard]] TunnelOpenness tunnel_openness(const DomeGrid& outer, const DomeGrid& inner, std::int32_t outer_cell,
                                             std::int32_t inner_cell, int samples_per_edge = 4);

}  // namespace parry::domes
