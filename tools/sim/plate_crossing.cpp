#include "sim/plate_crossing.hpp"

#include <algorithm>

namespace parry::sim {

void PlateCrossingTracker::reset() {
    samples_ = 0;
    crossing_ = PlateCrossing{};
}

PlateCrossing PlateCrossingTracker::at(double time, const Eigen::Vector2d& in_plane) const {
    PlateCrossing c;
    c.crossed = true;
    c.time = time;
    c.offset = in_plane.norm();
    c.edge_margin = half_side_ - in_plane.cwiseAbs().maxCoeff();
    return c;
}

void PlateCrossingTracker::step(double time, const Eigen::Vector3d& ball_centre, const Eigen::Vector3d& face_centre,
                                const Eigen::Matrix3d& face_axes) {
    if (crossing_.crossed) return;
    Sample s;
    s.time = time;
    s.local = face_axes.transpose() * (ball_centre - face_centre);
    s.local.z() -= radius_;
    previous_ = last_;
    last_ = s;
    ++samples_;
    if (samples_ < 2) return;
    const double z0 = previous_.local.z(), z1 = last_.local.z();
    if (z0 > 0.0 && z1 <= 0.0) {
        const double f = z0 / (z0 - z1);
        const Eigen::Vector3d p = previous_.local + f * (last_.local - previous_.local);
        crossing_ = at(previous_.time + f * (last_.time - previous_.time), p.head<2>());
    }
}

PlateCrossing PlateCrossingTracker::result() const {
    if (crossing_.crossed || samples_ < 2) return crossing_;
    const double dt = last_.time - previous_.time;
    if (!(dt > 0.0)) return crossing_;
    const Eigen::Vector3d rate = (last_.local - previous_.local) / dt;
    if (!(last_.local.z() > 0.0) || !(rate.z() < 0.0)) return crossing_;  // behind it already, or moving away
    const double t = last_.local.z() / -rate.z();
    PlateCrossing c = at(last_.time + t, (last_.local + t * rate).head<2>());
    c.extrapolated = true;
    return c;
}

}  // namespace parry::sim
