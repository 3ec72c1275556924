#pragma once
// Finds the calibration board (calibration_board.hpp) in one raw image of the left eye and
// its pose in that eye's frame: cv::findChessboardCorners, cv::cornerSubPix (a window of 0.4
// of the corner spacing), cv::solvePnP with the eye's intrinsics and distortion (the cell's
// stereo calibration), and the corners' reprojection error.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/calibration_board.hpp"
#include "parry/stereo_calibration.hpp"

namespace parry::calib {

struct BoardView {
    bool found = false;
    std::string reason;                    // when not found: why
    std::vector<Eigen::Vector2d> corners;  // px, raw image, the board's corner order
    Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
    double reprojection_rms = 0.0;  // px
    double reprojection_max = 0.0;  // px
};

// `grey`: 8-bit, one channel.
[[nodiscard]] BoardView detect_board(const cv::Mat& grey, const BoardSpec& board, const CameraIntrinsics& eye);

}  // namespace parry::calib
