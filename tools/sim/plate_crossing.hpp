#pragma once
// Where the ball met the shield's plane: the measure of aim behind a block or a miss.
//
// The contact plane lies one ball radius in front of the plate's front face; a ball meeting the
// face touches the plate when its centre reaches it. Each physics step gives the ball's centre and
// the plate's front face (centre and axes, both moving); the first step at which the centre passes
// the contact plane from the front, interpolated linearly between the two steps, is the crossing.
// There the ball centre's in-plane offset from the face centre is the miss distance's base:
//   offset      = the distance from the face centre, m;
//   edge_margin = side/2 - max(|x|, |y|), m, > 0 inside the square plate, < 0 outside (a miss
//                 by that much, or a touch of the edge when within one ball radius).
// A throw decided before its ball reached the plane (it entered D_i first, or touched the edge
// before the face) is extrapolated from the last step along the ball's motion relative to the
// plate, when it was approaching; one moving away never crosses (crossed = false).
// Pure logic.
#include <Eigen/Core>
#include <cmath>

namespace parry::sim {

struct PlateCrossing {
    bool crossed = false;
    bool extrapolated = false;          // computed from the last step, not seen
    double time = std::nan("");         // s, the simulated time of the crossing
    double offset = std::nan("");       // m
    double edge_margin = std::nan("");  // m
};

class PlateCrossingTracker {
public:
    PlateCrossingTracker(double plate_side, double ball_radius) : half_side_(0.5 * plate_side), radius_(ball_radius) {}

    void reset();
    // face_axes: columns x, y in the plate, z its outward normal (world).
    void step(double time, const Eigen::Vector3d& ball_centre, const Eigen::Vector3d& face_centre,
              const Eigen::Matrix3d& face_axes);
    [[nodiscard]] PlateCrossing result() const;

private:
    struct Sample {
        double time = 0.0;
        Eigen::Vector3d local = Eigen::Vector3d::Zero();  // ball centre in the face frame, z less the radius
    };
    [[nodiscard]] PlateCrossing at(double time, const Eigen::Vector2d& in_plane) const;
    double half_side_;
    double radius_;
    int samples_ = 0;
    Sample previous_, last_;
    PlateCrossing crossing_;
};

}  // namespace parry::sim
