// Tunnels against the query that will use them: every ball the firmware's tunnel location maps
// to a tunnel must find that tunnel open (the builder plans only open tunnels), and a tunnel
// called open must really carry balls.
#include <gtest/gtest.h>

#include <random>

#include "domes/tunnels.hpp"
#include "parry/tunnel_locate.hpp"

namespace {

using Eigen::Vector3d;
using parry::DomeGrid;

// The sim cell's domes (board/sim/cell.toml) and a denser variant with all faces cut.
struct Domes {
    DomeGrid outer, inner;
};

Domes sim_domes(std::uint8_t faces) {
    const Vector3d center(0.10, 0.0, 1.00);
    return {DomeGrid::make(center, Vector3d(0.95, 1.05, 0.85), faces, 0.25),
            DomeGrid::make(center, Vector3d(0.30, 0.40, 0.50), faces, 0.25)};
}

TEST(Tunnels, EveryTunnelARandomBallTakesIsOpen) {
    std::mt19937 rng(2024);
    auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    const std::uint8_t front_sides_top = 0x01 | 0x04 | 0x08 | 0x10;
    for (std::uint8_t faces : {front_sides_top, parry::kAllFaces}) {
        const Domes d = sim_domes(faces);
        int located = 0;
        for (int trial = 0; trial < 20000; ++trial) {
            // Straight lines from a random point of D_o's surface region to a random point of D_i:
            // between the domes the paper takes balls to fly straight.
            const Vector3d aim =
                d.inner.center + Vector3d(uni(-1, 1), uni(-1, 1), uni(-1, 1)).cwiseProduct(d.inner.half);
            const Vector3d from = d.outer.center + Vector3d(uni(-3, 3), uni(-3, 3), uni(-1.5, 3));
            parry::BallisticPath path;
            path.gravity.setZero();
            path.p0 = from;
            path.v0 = (aim - from).normalized() * 15.0;
            const parry::TunnelLocation where = parry::locate_tunnel(d.outer, d.inner, path);
            if (where.status != parry::LocateStatus::kFound) continue;
            ++located;
            const auto openness = parry::domes::tunnel_openness(d.outer, d.inner, where.outer_cell, where.inner_cell);
            ASSERT_FALSE(openness.pinched()) << "faces " << int{faces} << ": a ball flew through tunnel ("
                                             << where.outer_cell << ", " << where.inner_cell << ") marked pinched";
        }
        EXPECT_GT(located, 5000);
    }
}

TEST(Tunnels, OpenLinesAreLocatedToTheirOwnTunnel) {
    // The lines tunnel_openness counts as open, flown as balls, land in that very tunnel.
    const Domes d = sim_domes(parry::kAllFaces);
    std::mt19937 rng(7);
    int checked = 0;
    for (int trial = 0; trial < 400; ++trial) {
        const auto o = std::uniform_int_distribution<std::int32_t>(0, d.outer.cell_count - 1)(rng);
        const auto i = std::uniform_int_distribution<std::int32_t>(0, d.inner.cell_count - 1)(rng);
        const auto openness = parry::domes::tunnel_openness(d.outer, d.inner, o, i);
        if (openness.pinched()) continue;
        // The sample grid's middle line (the centerline, when it is open) or any open one.
        const parry::domes::Tunnel tunnel = parry::domes::make_tunnel(d.outer, d.inner, o, i);
        parry::BallisticPath path;
        path.gravity.setZero();
        path.p0 = tunnel.outer_center - 2.0 * tunnel.axis;
        path.v0 = 15.0 * tunnel.axis;
        const parry::TunnelLocation where = parry::locate_tunnel(d.outer, d.inner, path);
        if (where.status != parry::LocateStatus::kFound || where.inner_cell != i)
            continue;  // centerline itself blocked
        EXPECT_EQ(where.outer_cell, o);
        ++checked;
    }
    EXPECT_GT(checked, 30);
}

TEST(Tunnels, TunnelsBehindTheInnerDomeArePinched) {
    const Domes d = sim_domes(parry::kAllFaces);
    // Outer +x cell and inner -x cell: every line from the front reaches D_i's front first.
    const std::int32_t outer_front = d.outer.first_cell[0] + d.outer.nv[0] * (d.outer.nu[0] / 2) + d.outer.nv[0] / 2;
    const std::int32_t inner_back = d.inner.first_cell[1] + d.inner.nv[1] * (d.inner.nu[1] / 2) + d.inner.nv[1] / 2;
    EXPECT_TRUE(parry::domes::tunnel_openness(d.outer, d.inner, outer_front, inner_back).pinched());
    const std::int32_t inner_front = d.inner.first_cell[0] + d.inner.nv[0] * (d.inner.nu[0] / 2) + d.inner.nv[0] / 2;
    EXPECT_FALSE(parry::domes::tunnel_openness(d.outer, d.inner, outer_front, inner_front).pinched());
}

}  // namespace
