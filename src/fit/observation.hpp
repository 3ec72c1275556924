#pragma once
// One stereo detection of the ball, as the detector hands it to the fit: the capture time on the
// clock the whole perception chain shares, the ball centre in the robot BASE frame and its 3x3
// covariance in that frame (it grows with range: the detector's stereo error model).
#include <Eigen/Core>

namespace parry::fit {

struct Observation {
    double t = 0.0;                                            // s, capture time
    Eigen::Vector3d p = Eigen::Vector3d::Zero();               // m, base frame
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // m^2, base frame
};

}  // namespace parry::fit
