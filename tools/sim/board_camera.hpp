#pragma once
// The simulated cell's left eye looking at the hand-eye calibration board (tools/calib/
// calibration_board.hpp): every pixel's ray, through the eye's distortion (undistorted at the
// pixel corners, interpolated inside), meets the board's plane at 4 x 4 points per pixel, the
// printed face's shade averaged over them (the back of the board is dark); then the optics'
// blur (Gaussian, 0.6 px) and the sensor noise of [camera.sim] noise (8-bit counts, 1-sigma).
// The arm and the shield are not drawn: nothing hides the board.
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "calib/calibration_board.hpp"
#include "parry/stereo_calibration.hpp"

namespace parry::sim {

class BoardCamera {
public:
    BoardCamera(const CameraIntrinsics& eye, int width, int height, double noise, std::uint64_t seed);

    // An 8-bit grey image of one eye, width x height.
    [[nodiscard]] cv::Mat render(const calib::BoardSpec& board, const Eigen::Isometry3d& T_camera_board);

private:
    int width_, height_;
    double noise_;
    std::mt19937_64 rng_;
    std::vector<Eigen::Vector2d> corner_rays_;  // undistorted (x, y) at pixel corners, (width+1) x (height+1)
};

}  // namespace parry::sim
