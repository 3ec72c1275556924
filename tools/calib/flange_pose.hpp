#pragma once
// The robot poses of a hand-eye calibration, one a line, as EGM feedback gives the flange:
//
//   IMAGE  X Y Z  QW QX QY QZ
//
// IMAGE a file name (relative to the images folder), X Y Z = tool0's origin in the robot base
// frame in mm, QW QX QY QZ its orientation as a unit quaternion (EGM's u0 u1 u2 u3). '#' starts
// a comment. `parry-sim camera --board` writes such a file next to its images, `parryctl pose
// IMAGE` prints one line for the robot's current pose, `parry-calib handeye --poses` reads it.
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace parry::calib {

struct FlangePose {
    std::string image;
    Eigen::Isometry3d T_base_tool0 = Eigen::Isometry3d::Identity();  // SI (m)
};

// One line (with its '\n'), 4 decimals in mm and 9 in the quaternion: below the feedback's noise.
[[nodiscard]] std::string format_flange_pose(const std::string& image, const Eigen::Isometry3d& T_base_tool0);

// False with `error` naming the file (`name`), the line and what is wrong: a missing or extra
// field, a non-finite number, a quaternion whose norm is not 1 within 1e-3 (it is normalised).
[[nodiscard]] bool parse_flange_poses(const std::string& text, const std::string& name, std::vector<FlangePose>& out,
                                      std::string& error);

}  // namespace parry::calib
