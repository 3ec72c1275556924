// The frames of include/parry/cell_config.hpp's cell.
#include "parry/cell_config.hpp"

namespace parry {

Eigen::Isometry3d RobotConfig::T_world_base() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(base_xy.x(), base_xy.y(), pedestal_height));
    T.rotate(Eigen::AngleAxisd(base_yaw, Eigen::Vector3d::UnitZ()));
    return T;
}

Eigen::Isometry3d CameraConfig::T_base_camera() const {
    if (hand_eye_loaded) return hand_eye_T_base_camera;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(base_camera_translation);
    T.rotate(Eigen::AngleAxisd(base_camera_rpy.z(), Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(base_camera_rpy.y(), Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(base_camera_rpy.x(), Eigen::Vector3d::UnitX()));
    return T;
}

}  // namespace parry
