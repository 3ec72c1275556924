#pragma once
// Shared by the detector tests and benchmark: the simulated cell's camera and a detector with
// the same [camera] settings, plus helpers to place a ball in the camera's view.
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "detect/ball_detector.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/stereo_calibration.hpp"
#include "../repo_file.hpp"
#include "sim/stereo_camera.hpp"

namespace parry::testing {

struct SimCamera {
    CellConfig cell;
    std::unique_ptr<sim::StereoCamera> camera;
    std::unique_ptr<detect::BallDetector> detector;
    std::string error;

    // board/sim/cell.toml, optionally at another image size (the calibration then nominal or the
    // ZED file's matching section) and with other [camera.sim] settings.
    bool make(std::uint64_t seed, int width = 0, int height = 0, int distractors = -1) {
        ErrorText e;
        if (load_cell_config(repo_file("board/sim/cell.toml").c_str(), cell, e) != ConfigStatus::kOk) {
            error = e.c_str();
            return false;
        }
        if (width > 0) {
            cell.camera.width = width;
            cell.camera.height = height;
        }
        if (distractors >= 0) cell.camera.sim_distractors = distractors;
        camera = sim::StereoCamera::create(cell, seed, error);
        if (!camera) return false;
        detector = std::make_unique<detect::BallDetector>();
        if (!detector->init(cell.camera, camera->calibration(), cell.ball_radius, e)) {
            error = e.c_str();
            return false;
        }
        return true;
    }

    [[nodiscard]] Eigen::Vector3d base_to_world(const Eigen::Vector3d& base) const {
        return cell.robot.T_world_base() * base;
    }
    [[nodiscard]] Eigen::Vector3d camera_to_base(const Eigen::Vector3d& in_camera) const {
        return cell.camera.T_base_camera() * in_camera;
    }

    // A point in the left eye's frame at `depth` whose projection lies inside both images with
    // `margin` px to spare, and inside the [camera] bounds box.
    [[nodiscard]] Eigen::Vector3d random_visible(std::mt19937_64& rng, double depth, double margin) const {
        const StereoCalibration& cal = camera->calibration();
        std::uniform_real_distribution<double> u(0.0, 1.0);
        for (;;) {
            const Eigen::Vector2d px(margin + u(rng) * (cal.width - 2 * margin),
                                     margin + u(rng) * (cal.height - 2 * margin));
            const Eigen::Vector2d n = undistort_pixel(cal.left, px);
            const Eigen::Vector3d p = Eigen::Vector3d(n.x(), n.y(), 1.0) * depth;
            const Eigen::Vector2d r = project_point(cal.right, cal.R * p + cal.T);
            const Eigen::Vector3d base = camera_to_base(p);
            const bool in_bounds = (base.array() > cell.camera.bounds_min.array() + 0.1).all() &&
                                   (base.array() < cell.camera.bounds_max.array() - 0.1).all();
            if (in_bounds && r.x() > margin && r.x() < cal.width - margin && r.y() > margin &&
                r.y() < cal.height - margin) {
                return p;
            }
        }
    }

    [[nodiscard]] sim::BallPath still_ball(const Eigen::Vector3d& base) const {
        const Eigen::Vector3d world = base_to_world(base);
        return [world](double) -> std::optional<Eigen::Vector3d> { return world; };
    }
};

}  // namespace parry::testing
