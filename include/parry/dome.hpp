#pragma once
// Dome geometry shared by the table builder and the firmware query, so the two can never
// disagree about which cell a point lies in.
//
// A dome is an axis-aligned cuboid in the world frame. Each of its six faces may be cut into a
// grid of square-ish cells no larger than the configured cell size. Cells of all cut faces are
// numbered densely: face by face in DomeFace order, then row-major (u, v) within the face.
// For the face whose normal is along axis a, u is axis (a+1)%3 and v is axis (a+2)%3.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>

namespace parry {

enum class DomeFace : std::uint8_t { kPosX = 0, kNegX = 1, kPosY = 2, kNegY = 3, kPosZ = 4, kNegZ = 5 };
inline constexpr int kFaceCount = 6;
inline constexpr std::uint8_t kAllFaces = 0x3f;

[[nodiscard]] inline int face_axis(int face) { return face / 2; }
[[nodiscard]] inline double face_sign(int face) { return (face % 2 == 0) ? 1.0 : -1.0; }
[[nodiscard]] inline int face_u_axis(int face) { return (face_axis(face) + 1) % 3; }
[[nodiscard]] inline int face_v_axis(int face) { return (face_axis(face) + 2) % 3; }
[[nodiscard]] inline Eigen::Vector3d face_normal(int face) {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    n[face_axis(face)] = face_sign(face);
    return n;
}
[[nodiscard]] inline const char* face_name(int face) {
    static constexpr const char* kNames[kFaceCount] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    return (face >= 0 && face < kFaceCount) ? kNames[face] : "?";
}

struct DomeGrid {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
    std::uint8_t faces = 0;  // bit f set: face f is cut into cells
    std::int32_t nu[kFaceCount] = {};
    std::int32_t nv[kFaceCount] = {};
    std::int32_t first_cell[kFaceCount] = {};
    std::int32_t cell_count = 0;

    // Cells per face edge: the fewest that keep every cell side <= cell_size.
    [[nodiscard]] static DomeGrid make(const Eigen::Vector3d& center, const Eigen::Vector3d& half, std::uint8_t faces,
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

    [[nodiscard]] bool face_is_cut(int face) const { return (faces & (1u << face)) != 0; }
    [[nodiscard]] double cell_du(int face) const { return 2.0 * half[face_u_axis(face)] / nu[face]; }
    [[nodiscard]] double cell_dv(int face) const { return 2.0 * half[face_v_axis(face)] / nv[face]; }

    [[nodiscard]] int face_of_cell(std::int32_t cell) const {
        for (int f = kFaceCount - 1; f >= 0; --f) {
            if (face_is_cut(f) && cell >= first_cell[f]) return f;
        }
        return -1;
    }

    // The cell containing a point that lies on `face` (clamped onto the face, so a point a
    // rounding error outside an edge still maps to the edge cell); -1 if the face is not cut.
    [[nodiscard]] std::int32_t cell_at(int face, const Eigen::Vector3d& point) const {
        if (face < 0 || face >= kFaceCount || !face_is_cut(face)) return -1;
        const int ua = face_u_axis(face);
        const int va = face_v_axis(face);
        const std::int32_t iu = grid_index(point[ua] - (center[ua] - half[ua]), cell_du(face), nu[face]);
        const std::int32_t iv = grid_index(point[va] - (center[va] - half[va]), cell_dv(face), nv[face]);
        return first_cell[face] + iu * nv[face] + iv;
    }

    // Centre and the four corners (counter-clockwise in (u, v)) of a cell, in world.
    [[nodiscard]] Eigen::Vector3d cell_center(std::int32_t cell) const { return cell_point(cell, 0.5, 0.5); }
    void cell_corners(std::int32_t cell, Eigen::Vector3d corners[4]) const {
        corners[0] = cell_point(cell, 0.0, 0.0);
        corners[1] = cell_point(cell, 1.0, 0.0);
        corners[2] = cell_point(cell, 1.0, 1.0);
        corners[3] = cell_point(cell, 0.0, 1.0);
    }
    // A point of a cell given fractions (fu, fv) in [0, 1] across it.
    [[nodiscard]] Eigen::Vector3d cell_point(std::int32_t cell, double fu, double fv) const {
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

    // `cell` and its neighbours on the same face (up to 9), into `out`; returns how many.
    [[nodiscard]] int neighbourhood(std::int32_t cell, std::int32_t out[9]) const {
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

    [[nodiscard]] bool contains(const Eigen::Vector3d& p) const {
        return ((p - center).cwiseAbs() - half).maxCoeff() <= 0.0;
    }

private:
    [[nodiscard]] static std::int32_t cells_along(double length, double cell_size) {
        const double n = std::ceil(length / cell_size - 1e-9);
        return n < 1.0 ? 1 : static_cast<std::int32_t>(n);
    }
    [[nodiscard]] static std::int32_t grid_index(double offset, double step, std::int32_t count) {
        const double i = std::floor(offset / step);
        if (!(i >= 0.0)) return 0;  // also catches NaN
        return i >= count ? count - 1 : static_cast<std::int32_t>(i);
    }
};

// A projectile path p(t) = p0 + v0 t + g t^2 / 2 in the world frame. Between the domes the
// paper approximates it by a line; we intersect the parabola itself, which costs the same.
struct BallisticPath {
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
    Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);

    [[nodiscard]] Eigen::Vector3d position(double t) const { return p0 + v0 * t + 0.5 * gravity * t * t; }
    [[nodiscard]] Eigen::Vector3d velocity(double t) const { return v0 + gravity * t; }
};

// Real roots of a t^2 + b t + c = 0 (linear when a vanishes), in the numerically stable form;
// returns how many it wrote. The path crosses a plane wherever such a quadratic is zero.
[[nodiscard]] inline int quadratic_roots(double a, double b, double c, double roots[2]) {
    if (std::abs(a) < 1e-12) {
        if (std::abs(b) <= 1e-15) return 0;
        roots[0] = -c / b;
        return 1;
    }
    const double disc = b * b - 4.0 * a * c;
    if (!(disc >= 0.0)) return 0;
    const double s = std::sqrt(disc);
    const double q = -0.5 * (b + (b >= 0.0 ? s : -s));
    roots[0] = q / a;
    if (q == 0.0) return 1;
    roots[1] = c / q;
    return 2;
}

struct BoxEntry {
    bool found = false;
    bool started_inside = false;  // p0 is already inside the box: no entry crossing exists
    double time = 0.0;
    int face = -1;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// The first crossing at t >= 0 at which the path enters the box through one of its faces.
// Constant time: per face one quadratic in t.
[[nodiscard]] inline BoxEntry first_entry(const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                                          const BallisticPath& path) {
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
