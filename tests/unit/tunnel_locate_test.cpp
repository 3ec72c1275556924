// The constant-time tunnel location against a brute-force reference: march along the path in
// tiny time steps, bisect the first step that lands inside each dome, and compute the cell from
// first principles. Includes paths aimed at edges and corners.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "parry/tunnel_locate.hpp"

namespace {

using Eigen::Vector3d;
using parry::BallisticPath;
using parry::DomeGrid;

bool inside(const Vector3d& c, const Vector3d& h, const Vector3d& p) {
    return ((p - c).cwiseAbs() - h).maxCoeff() <= 0.0;
}

struct BruteEntry {
    bool found = false;
    double time = 0.0;
    Vector3d point;
};

BruteEntry brute_entry(const Vector3d& c, const Vector3d& h, const BallisticPath& path, double t_end,
                       double t_begin = 0.0, double dt = 2e-4) {
    BruteEntry e;
    double prev = t_begin;
    for (double t = t_begin + dt; t <= t_end; t += dt) {
        if (inside(c, h, path.position(t))) {
            double lo = prev, hi = t;
            for (int i = 0; i < 60; ++i) {
                const double mid = 0.5 * (lo + hi);
                (inside(c, h, path.position(mid)) ? hi : lo) = mid;
            }
            e.found = true;
            e.time = hi;
            e.point = path.position(hi);
            return e;
        }
        prev = t;
    }
    return e;
}

// Cell of a boundary point computed independently of DomeGrid: which face it is on, then the
// cell counts from the cell size.
struct BruteCell {
    int face = -1;
    int iu = -1, iv = -1;
    double boundary_distance = 0.0;  // to the nearest cell edge within the face, m
};

BruteCell brute_cell(const Vector3d& c, const Vector3d& h, double cell_size, const Vector3d& p) {
    BruteCell cell;
    const Vector3d rel = p - c;
    double best = 1e9;
    for (int a = 0; a < 3; ++a) {
        for (int s = 0; s < 2; ++s) {
            const double sign = s == 0 ? 1.0 : -1.0;
            const double gap = std::abs(rel[a] - sign * h[a]);
            if (gap < best) {
                best = gap;
                cell.face = 2 * a + s;
            }
        }
    }
    const int a = cell.face / 2;
    const int axes[2] = {(a + 1) % 3, (a + 2) % 3};
    int index[2];
    double edge = 1e9;
    for (int k = 0; k < 2; ++k) {
        const int n = static_cast<int>(std::ceil(2 * h[axes[k]] / cell_size - 1e-9));
        const double step = 2 * h[axes[k]] / n;
        const double offset = rel[axes[k]] + h[axes[k]];
        index[k] = std::clamp(static_cast<int>(std::floor(offset / step)), 0, n - 1);
        const double frac = offset / step - std::floor(offset / step);
        edge = std::min(edge, std::min(frac, 1 - frac) * step);
    }
    cell.iu = index[0];
    cell.iv = index[1];
    cell.boundary_distance = edge;
    return cell;
}

void expect_cell(const DomeGrid& grid, double cell_size, std::int32_t cell, const Vector3d& point, int& compared) {
    const BruteCell b = brute_cell(grid.center, grid.half, cell_size, point);
    if (b.boundary_distance < 1e-6) return;  // on a cell edge either side is right
    ASSERT_EQ(grid.face_of_cell(cell), b.face);
    ASSERT_EQ(cell - grid.first_cell[b.face], b.iu * grid.nv[b.face] + b.iv);
    ++compared;
}

TEST(TunnelLocate, MatchesBruteForceOnRandomThrows) {
    std::mt19937 rng(42);
    auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    int found = 0, compared = 0, statuses[6] = {};
    for (int trial = 0; trial < 3000; ++trial) {
        const Vector3d center(uni(-0.5, 0.5), uni(-0.5, 0.5), uni(0.8, 1.2));
        const Vector3d inner_half(uni(0.2, 0.5), uni(0.2, 0.5), uni(0.2, 0.5));
        const Vector3d outer_half = inner_half + Vector3d(uni(0.3, 0.8), uni(0.3, 0.8), uni(0.3, 0.8));
        const double cell_size = uni(0.1, 0.3);
        const auto faces = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 63)(rng));
        const DomeGrid outer = DomeGrid::make(center, outer_half, parry::kAllFaces, cell_size);
        const DomeGrid inner = DomeGrid::make(center, inner_half, faces, cell_size);
        // Launch from 6-12 m away toward a random aim point near the domes.
        const double distance = uni(6, 12), azimuth = uni(-M_PI, M_PI);
        BallisticPath path;
        path.p0 = center + Vector3d(distance * std::cos(azimuth), distance * std::sin(azimuth), uni(-0.8, 1.0));
        const Vector3d aim = center + Vector3d(uni(-1, 1), uni(-1, 1), uni(-1, 1)).cwiseProduct(outer_half);
        const double flight = uni(0.35, 1.2);
        path.v0 = (aim - path.p0 - 0.5 * path.gravity * flight * flight) / flight;
        const auto location = parry::locate_tunnel(outer, inner, path);
        ++statuses[static_cast<int>(location.status)];
        const BruteEntry bo = brute_entry(outer.center, outer.half, path, 2.0);
        if (location.status == parry::LocateStatus::kMissesOuter) {
            EXPECT_FALSE(bo.found) << trial;
            continue;
        }
        ASSERT_TRUE(bo.found) << trial;
        EXPECT_NEAR(location.outer.time, bo.time, 1e-6) << trial;
        expect_cell(outer, cell_size, location.outer_cell, location.outer.point, compared);
        BruteEntry bi = brute_entry(inner.center, inner.half, path, 2.0);
        if (!bi.found && location.inner.found) {
            // A graze shorter than the coarse step: look again finely around the reported time.
            const double t = location.inner.time;
            bi = brute_entry(inner.center, inner.half, path, t + 1e-4, t - 1e-4, 1e-8);
        }
        if (location.status == parry::LocateStatus::kMissesInner) {
            EXPECT_FALSE(bi.found) << trial;
            continue;
        }
        ASSERT_TRUE(bi.found) << trial;
        EXPECT_NEAR(location.inner.time, bi.time, 1e-6) << trial;
        const BruteCell b = brute_cell(inner.center, inner.half, cell_size, location.inner.point);
        EXPECT_EQ(location.status == parry::LocateStatus::kFound,
                  inner.face_is_cut(b.face) || b.boundary_distance < 1e-6);
        if (location.status == parry::LocateStatus::kFound) {
            expect_cell(inner, cell_size, location.inner_cell, location.inner.point, compared);
            ++found;
        }
    }
    EXPECT_GT(found, 300);
    EXPECT_GT(compared, 2500);
    EXPECT_GT(statuses[static_cast<int>(parry::LocateStatus::kMissesInner)], 100);
}

TEST(TunnelLocate, EdgesAndCornersMapToAnAdjacentCell) {
    // Straight (gravity-free) paths aimed exactly at cell corners, dome edges and dome corners.
    const Vector3d center(0, 0, 1);
    const DomeGrid outer = DomeGrid::make(center, Vector3d(1.0, 1.0, 0.8), parry::kAllFaces, 0.25);
    const DomeGrid inner = DomeGrid::make(center, Vector3d(0.4, 0.4, 0.4), parry::kAllFaces, 0.25);
    int checked = 0;
    for (int cell = 0; cell < outer.cell_count; ++cell) {
        Vector3d corners[4];
        outer.cell_corners(cell, corners);
        for (const Vector3d& corner : corners) {
            BallisticPath path;
            path.gravity.setZero();
            const Vector3d direction = (center - corner).normalized();
            path.p0 = corner - 5.0 * direction;
            path.v0 = 20.0 * direction;
            const auto location = parry::locate_tunnel(outer, inner, path);
            ASSERT_NE(location.status, parry::LocateStatus::kMissesOuter) << cell;
            ASSERT_GE(location.outer_cell, 0);
            // The entry point is the corner itself; the reported cell must touch it.
            Vector3d got[4];
            outer.cell_corners(location.outer_cell, got);
            const Vector3d lo = got[0].cwiseMin(got[2]), hi = got[0].cwiseMax(got[2]);
            EXPECT_TRUE(((corner - lo).array() >= -1e-9).all() && ((hi - corner).array() >= -1e-9).all()) << cell;
            EXPECT_EQ(location.status, parry::LocateStatus::kFound);
            ++checked;
        }
    }
    EXPECT_EQ(checked, 4 * outer.cell_count);
}

TEST(TunnelLocate, DegenerateInputsDoNotCrash) {
    const DomeGrid outer = DomeGrid::make(Vector3d(0, 0, 1), Vector3d(1, 1, 1), parry::kAllFaces, 0.25);
    const DomeGrid inner = DomeGrid::make(Vector3d(0, 0, 1), Vector3d(0.3, 0.3, 0.3), 0x01, 0.25);
    BallisticPath still;
    still.p0 = Vector3d(5, 0, 1);
    still.v0.setZero();
    still.gravity.setZero();
    EXPECT_EQ(parry::locate_tunnel(outer, inner, still).status, parry::LocateStatus::kMissesOuter);
    BallisticPath inside_start;
    inside_start.p0 = Vector3d(0.5, 0, 1);
    EXPECT_EQ(parry::locate_tunnel(outer, inner, inside_start).status, parry::LocateStatus::kStartsInsideOuter);
    BallisticPath nan_path;
    nan_path.p0 = Vector3d(NAN, 0, 1);
    nan_path.v0 = Vector3d(-1, 0, 0);
    const auto location = parry::locate_tunnel(outer, inner, nan_path);
    EXPECT_NE(location.status, parry::LocateStatus::kFound);
    BallisticPath through_back;  // enters D_i through -x, which is not cut
    through_back.p0 = Vector3d(-5, 0, 1);
    through_back.v0 = Vector3d(10, 0, 0);
    through_back.gravity.setZero();
    EXPECT_EQ(parry::locate_tunnel(outer, inner, through_back).status, parry::LocateStatus::kInnerFaceNotCut);
}

}  // namespace
