#pragma once
// Eye-to-hand calibration (the paper's camera on the pedestal, sec. IV-F): the robot holds a
// calibration board (circle grid or ChArUco on the shield) in N poses; for each, the robot's
// tool0 pose in base (from the joint angles by forward kinematics, or given directly) and the
// board's pose in the camera (cv::solvePnP on the detected board points). Unknowns: the
// camera in base, X = T_base_camera, and the board on the flange, Y = T_tool0_board, with
//   T_base_tool0_i * Y = X * T_camera_board_i   for every sample i.
// OpenCV's cv::calibrateHandEye solves it with the robot poses inverted (the eye-to-hand
// form), Y follows by averaging, and a Gauss-Newton refinement over both minimises the
// board-pose residuals (rotation in rad weighted as 0.1 m per rad).
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "parry/hand_eye_file.hpp"

namespace parry::calib {

struct HandEyeSample {
    Eigen::Isometry3d T_base_tool0 = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
};

enum class HandEyeMethod { kTsai, kPark, kHoraud, kAndreff, kDaniilidis };
[[nodiscard]] bool parse_hand_eye_method(const std::string& name, HandEyeMethod& out);

struct HandEyeSolution {
    Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d T_tool0_board = Eigen::Isometry3d::Identity();
    HandEyeCalibration calibration;          // T_base_camera and the residual statistics
    std::vector<double> position_residuals;  // m, per sample
    std::vector<double> angle_residuals;     // rad, per sample
};

// Samples, one a line; '#' starts a comment. Either
//   joints q1 q2 q3 q4 q5 q6  board rx ry rz tx ty tz
//   tool0  x y z rx ry rz     board rx ry rz tx ty tz
// joints in rad (IRB 1600-6/1.2 forward kinematics); tool0 = T_base_tool0 as translation (m)
// and rotation vector (rad); board = T_camera_board as cv::solvePnP gives it: rvec (rad), tvec (m).
[[nodiscard]] bool parse_hand_eye_samples(const std::string& text, const std::string& name,
                                          std::vector<HandEyeSample>& out, std::string& error);

// At least 3 samples with rotations about non-parallel axes.
[[nodiscard]] bool solve_hand_eye(const std::vector<HandEyeSample>& samples, HandEyeMethod method, HandEyeSolution& out,
                                  std::string& error);

// Whether the samples' robot rotations determine the calibration: false with `error` when no
// two poses differ by more than 3 deg of rotation, or when every rotation between two poses is
// about (nearly) one axis of the flange (the axes' spread below 5 deg), e.g. only J6 turned.
[[nodiscard]] bool check_rotation_spread(const std::vector<HandEyeSample>& samples, std::string& error);

// A sample left out of the solution, and why.
struct RejectedSample {
    std::size_t index = 0;
    std::string reason;
};

// solve_hand_eye, then outliers out: a sample whose residual (position and 0.1 m per rad of
// angle) exceeds the median by more than 5 robust sigmas (1.4826 MAD, at least 0.1 mm) is left
// out and the rest solved again, until none is; at most a third of the samples go. The
// residuals of `out` are those of every sample against the final solution.
[[nodiscard]] bool solve_hand_eye_rejecting(const std::vector<HandEyeSample>& samples, HandEyeMethod method,
                                            HandEyeSolution& out, std::vector<RejectedSample>& rejected,
                                            std::string& error);

// The calibration file text (include/parry/hand_eye_file.hpp), exact to the last bit.
[[nodiscard]] std::string format_hand_eye(const HandEyeCalibration& calibration);

}  // namespace parry::calib
