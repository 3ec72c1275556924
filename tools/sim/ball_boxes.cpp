#include "sim/ball_boxes.hpp"

#include <algorithm>
#include <cmath>

namespace parry::sim {

std::optional<std::array<EyeBox, 2>> ball_boxes(const StereoCamera& camera, const BallPath& ball, double capture_time,
                                                double ball_radius) {
    const std::optional<Eigen::Vector3d> centre = ball(capture_time);
    if (!centre || !camera.sees(*centre)) return std::nullopt;
    const CameraConfig& config = camera.camera();
    const StereoCalibration& calibration = camera.calibration();
    const Eigen::Isometry3d camera_world = camera.T_world_camera().inverse();
    std::array<EyeBox, 2> boxes;
    for (int eye = 0; eye < 2; ++eye) {
        const CameraIntrinsics& intrinsics = eye == 0 ? calibration.left : calibration.right;
        double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
        // The instants the renderer averages over the exposure, and its two ends.
        for (int k = 0; k <= StereoCamera::kExposureSamples; ++k) {
            const double t =
                capture_time + config.exposure * (static_cast<double>(k) / StereoCamera::kExposureSamples - 0.5);
            const std::optional<Eigen::Vector3d> p = ball(t);
            if (!p) continue;
            const Eigen::Vector3d left = camera_world * *p;
            const Eigen::Vector3d c = eye == 0 ? left : Eigen::Vector3d(calibration.R * left + calibration.T);
            const Eigen::Vector2d px = project_point(intrinsics, c);
            const double r = intrinsics.K(0, 0) * ball_radius / c.z();
            x0 = std::min(x0, px.x() - r);
            y0 = std::min(y0, px.y() - r);
            x1 = std::max(x1, px.x() + r);
            y1 = std::max(y1, px.y() + r);
        }
        // The pixels whose centres (pixel k's is at k) the swept disc covers, inside the image.
        const int left_px = std::max(0, static_cast<int>(std::ceil(x0)));
        const int top_px = std::max(0, static_cast<int>(std::ceil(y0)));
        const int right_px = std::min(config.width - 1, static_cast<int>(std::floor(x1)));
        const int bottom_px = std::min(config.height - 1, static_cast<int>(std::floor(y1)));
        if (right_px < left_px || bottom_px < top_px) return std::nullopt;
        boxes[static_cast<std::size_t>(eye)] = {left_px, top_px, right_px - left_px + 1, bottom_px - top_px + 1};
    }
    return boxes;
}

}  // namespace parry::sim
