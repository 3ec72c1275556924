// The out-of-line definitions of include/parry/collision_distance.hpp.
#include "core/collision_distance_kernels.hpp"

namespace parry::geom {

double point_segment_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return kernels::point_segment_sq(p, a, b);
}

double point_box_sq(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                    const Eigen::Vector3d& half) {
    return kernels::point_box_sq(p, centre, axes, half);
}

double segment_segment_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                          const Eigen::Vector3d& q1) {
    return kernels::segment_segment_sq(p0, p1, q0, q1);
}

double segment_aabb_sq_local(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const Eigen::Vector3d& half) {
    return kernels::segment_aabb_sq_local(p, d, half);
}

double segment_box_sq(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& centre,
                      const Eigen::Matrix3d& axes, const Eigen::Vector3d& half) {
    return kernels::segment_box_sq(p0, p1, centre, axes, half);
}

double gjk_core_distance(const Shape& s, const Shape& t) { return kernels::gjk_core_distance(s, t); }
double core_min_along(const Shape& s, const Eigen::Vector3d& normal) { return kernels::core_min_along(s, normal); }
double distance(const Shape& s, const Shape& t, double inflate) { return kernels::distance(s, t, inflate); }
double distance(const Shape& s, const HalfSpace& h, double inflate) { return kernels::distance(s, h, inflate); }

Shape sphere(const Eigen::Vector3d& centre, double radius) {
    Shape s;
    s.kind = CoreKind::kPoint;
    s.a = centre;
    s.radius = radius;
    return s;
}

Shape capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius) {
    Shape s;
    s.kind = CoreKind::kSegment;
    s.a = p0;
    s.b = p1;
    s.radius = radius;
    return s;
}

Shape box(const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half, double radius) {
    Shape s;
    s.kind = CoreKind::kBox;
    s.a = centre;
    s.axes = axes;
    s.half = half;
    s.radius = radius;
    return s;
}

}  // namespace parry::geom
