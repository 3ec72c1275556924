#pragma once
// The hand-eye calibration file: T_base_camera, the stereo camera's (left lens) frame expressed
// in the robot base frame, as `parry-calib handeye` writes it and the firmware loads it at
// start-up to bring detections into the base frame. TOML:
//
//   # parry hand-eye calibration
//   format = 1
//   [T_base_camera]
//   rotation = [r00, r01, r02, r10, r11, r12, r20, r21, r22]   # row-major, orthonormal, det +1
//   translation = [x, y, z]                                     # m
//   [residuals]                 # what the calibration left unexplained, over its samples
//   samples = 24
//   position_rms = 0.0008       # m
//   position_max = 0.0019       # m
//   angle_rms = 0.0011          # rad
//   angle_max = 0.0027          # rad
//
// Every key is required; the rotation must be orthonormal to 1e-6 (it is re-orthonormalised
// on load, so printing 17 digits round-trips exactly). Like the cell loader this allocates
// (toml++ builds a DOM): call it before the real-time loop locks its memory.
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "parry/cell_config.hpp"
#include "parry/error_text.hpp"

namespace parry {

inline constexpr std::int64_t kHandEyeFormat = 1;
inline constexpr std::size_t kMaxHandEyeFileBytes = 64 * 1024;
inline constexpr int kMaxHandEyeSamples = 1000000;  // fits the int it is stored in

struct HandEyeCalibration {
    Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
    int samples = 0;
    double position_rms = 0.0;  // m
    double position_max = 0.0;  // m
    double angle_rms = 0.0;     // rad
    double angle_max = 0.0;     // rad
};

// Parses the text of a calibration file; `path` names it in messages.
[[nodiscard]] bool parse_hand_eye(std::string_view text, const char* path, HandEyeCalibration& out, ErrorText& error);

[[nodiscard]] bool load_hand_eye(const char* path, HandEyeCalibration& out, ErrorText& error);

// [camera] hand_eye: loads the file into `camera` (T_base_camera() is then the file's); a no-op
// for a cell without one. The error names the key and the file.
[[nodiscard]] bool load_camera_hand_eye(CameraConfig& camera, HandEyeCalibration& out, ErrorText& error);

}  // namespace parry
