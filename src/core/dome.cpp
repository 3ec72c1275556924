// The dome grids and box entries of include/parry/dome.hpp.
#include "parry/dome.hpp"

namespace parry {

namespace {

std::int32_t cells_along(double length, double cell_size) {
    const double n = std::ceil(length / cell_size - 1e-9);
    return n < 1.0 ? 1 : static_cast<std::int32_t>(n);
}

std::int32_t grid_index(double offset, double step, std::int32_t count) {
    const double i = std::floor(offset / step);
    if (!(i >= 0.0)) return 0;  // also catches NaN
    return i >= count ? count - 1 : static_cast<std::int32_t>(i);
}

}  // namespace

const char* face_name(int face) {
    static constexpr const char* kNames[kFaceCount] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    return (face >= 0 && face < kFaceCount) ? kNames[face] : "?";
}

DomeGrid DomeGrid::make(const Eigen::Vector3d& center, const Eigen::Vector3d& half, std::uint8_t faces,
                        double cell_size) {
    DomeGrid grid;
    grid.center = center;
    grid.half = half;
    grid.faces = faces;
    std::int32_t next = 0;
    for (int f = 0; f < kFaceCount; ++f) {
        grid.first_cell[f] = next;
        if ((faces & (1u << f)) == 0) continue;
        grid.nu[f] = cells_along(2.0 * half[face_u_axis(f)], cell_size);
        grid.nv[f] = cells_along(2.0 * half[face_v_axis(f)], cell_size);
        next += grid.nu[f] * grid.nv[f];
    }
    grid.cell_count = next;
    return grid;
}

int DomeGrid::face_of_cell(std::int32_t cell) const {
    for (int f = kFaceCount - 1; f >= 0; --f) {
        if (face_is_cut(f) && cell >= first_cell[f]) return f;
    }
    return -1;
}

std::int32_t DomeGrid::cell_at(int face, const Eigen::Vector3d& point) const {
    if (face < 0 || face >= kFaceCount || !face_is_cut(face)) return -1;
    const int ua = face_u_axis(face);
    const int va = face_v_axis(face);
    const std::int32_t iu = grid_index(point[ua] - (center[ua] - half[ua]), cell_du(face), nu[face]);
    const std::int32_t iv = grid_index(point[va] - (center[va] - half[va]), cell_dv(face), nv[face]);
    return first_cell[face] + iu * nv[face] + iv;
}

void DomeGrid::cell_corners(std::int32_t cell, Eigen::Vector3d corners[4]) const {
    corners[0] = cell_point(cell, 0.0, 0.0);
    corners[1] = cell_point(cell, 1.0, 0.0);
    corners[2] = cell_point(cell, 1.0, 1.0);
    corners[3] = cell_point(cell, 0.0, 1.0);
}

Eigen::Vector3d DomeGrid::cell_point(std::int32_t cell, double fu, double fv) const {
    const int f = face_of_cell(cell);
    const std::int32_t local = cell - first_cell[f];
    const std::int32_t iu = local / nv[f];
    const std::int32_t iv = local % nv[f];
    const int a = face_axis(f);
    const int ua = face_u_axis(f);
    const int va = face_v_axis(f);
    Eigen::Vector3d p;
    p[a] = center[a] + face_sign(f) * half[a];
    p[ua] = center[ua] - half[ua] + (iu + fu) * cell_du(f);
    p[va] = center[va] - half[va] + (iv + fv) * cell_dv(f);
    return p;
}

int DomeGrid::neighbourhood(std::int32_t cell, std::int32_t out[9]) const {
    const int f = face_of_cell(cell);
    if (f < 0) return 0;
    const std::int32_t local = cell - first_cell[f];
    const std::int32_t iu = local / nv[f];
    const std::int32_t iv = local % nv[f];
    int count = 0;
    for (std::int32_t du = -1; du <= 1; ++du) {
        for (std::int32_t dv = -1; dv <= 1; ++dv) {
            const std::int32_t u = iu + du;
            const std::int32_t v = iv + dv;
            if (u < 0 || v < 0 || u >= nu[f] || v >= nv[f]) continue;
            out[count++] = first_cell[f] + u * nv[f] + v;
        }
    }
    return count;
}

BoxEntry first_entry(const Eigen::Vector3d& center, const Eigen::Vector3d& half, const BallisticPath& path) {
    BoxEntry best;
    const Eigen::Vector3d rel = path.p0 - center;
    if ((rel.cwiseAbs() - half).maxCoeff() < 0.0) {
        best.started_inside = true;
        return best;
    }
    constexpr double kEdgeSlack = 1e-9;  // m: a crossing exactly on an edge still counts
    for (int f = 0; f < kFaceCount; ++f) {
        const int a = face_axis(f);
        const double plane = face_sign(f) * half[a];
        // rel[a] + v t + g t^2 / 2 = plane
        const double qa = 0.5 * path.gravity[a];
        const double qb = path.v0[a];
        const double qc = rel[a] - plane;
        double roots[2];
        const int root_count = quadratic_roots(qa, qb, qc, roots);
        for (int r = 0; r < root_count; ++r) {
            const double t = roots[r];
            if (!(t >= 0.0) || (best.found && t >= best.time)) continue;
            // Entering through face f means moving against its outward normal.
            if (path.velocity(t)[a] * face_sign(f) >= 0.0) continue;
            const Eigen::Vector3d p = path.position(t) - center;
            const int ua = face_u_axis(f);
            const int va = face_v_axis(f);
            if (std::abs(p[ua]) > half[ua] + kEdgeSlack || std::abs(p[va]) > half[va] + kEdgeSlack) continue;
            best.found = true;
            best.time = t;
            best.face = f;
            best.point = path.position(t);
            best.point[a] = center[a] + plane;  // exactly on the face
        }
    }
    return best;
}

}  // namespace parry
