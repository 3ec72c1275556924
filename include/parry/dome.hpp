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
[[nodiscard]] const char* face_name(int face);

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
                                       double cell_size);

    [[nodiscard]] bool face_is_cut(int face) const { return (faces & (1u << face)) != 0; }
    [[nodiscard]] double cell_du(int face) const { return 2.0 * half[face_u_axis(face)] / nu[face]; }
    [[nodiscard]] double cell_dv(int face) const { return 2.0 * half[face_v_axis(face)] / nv[face]; }

    [[nodiscard]] int face_of_cell(std::int32_t cell) const;

    // The cell containing a point that lies on `face` (clamped onto the face, so a point a
    // rounding error outside an edge still maps to the edge cell); -1 if the face is not cut.
    [[nodiscard]] std::int32_t cell_at(int face, const Eigen::Vector3d& point) const;

    // Centre and the four corners (counter-clockwise in (u, v)) of a cell, in world.
    [[nodiscard]] Eigen::Vector3d cell_center(std::int32_t cell) const { return cell_point(cell, 0.5, 0.5); }
    void cell_corners(std::int32_t cell, Eigen::Vector3d corners[4]) const;
    // A point of a cell given fractions (fu, fv) in [0, 1] across it.
    [[nodiscard]] Eigen::Vector3d cell_point(std::int32_t cell, double fu, double fv) const;

    // `cell` and its neighbours on the same face (up to 9), into `out`; returns how many.
    [[nodiscard]] int neighbourhood(std::int32_t cell, std::int32_t out[9]) const;

    [[nodiscard]] bool contains(const Eigen::Vector3d& p) const {
        return ((p - center).cwiseAbs() - half).maxCoeff() <= 0.0;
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
[[nodiscard]] BoxEntry first_entry(const Eigen::Vector3d& center, const Eigen::Vector3d& half,
                                   const BallisticPath& path);

}  // namespace parry
