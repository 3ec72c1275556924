#pragma once
// The simulated cell's stereo camera: a ZED 2i-like pair (calibration and mount from the cell's
// [camera] section, nominal: 0.12 m baseline) that renders the ball ANALYTICALLY: for every
// pixel of the ball's neighbourhood the pixel's undistorted ray is tested against the sphere
// (angular radius asin(R/|c|)), anti-aliased over one pixel, averaged over kExposureSamples
// instants of the exposure (motion blur), shaded darker towards the rim. The background is
// generated once per seed: a gradient, grey-ish clutter and [camera.sim] distractors of the
// ball's own colour or distractor_rgb (rectangles, tilted squares, elongated ellipses, single-eye discs).
// Sensor noise ([camera.sim] noise, 8-bit counts) is added to every pixel of every frame.
//
//   std::string error;
//   auto camera = StereoCamera::create(cell, seed, error);
//   StereoImage image;
//   BallPath ball = [&](double t) -> std::optional<Eigen::Vector3d> { return flight.at(t); };  // world frame
//   camera->render({&ball, 1}, capture_time, image);      // or render_to(writer, ...)
//
// capture_time is the middle of the exposure; the frame becomes available capture_latency
// later (the caller's clock decides when it publishes).
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "parry/camera_frame.hpp"
#include "parry/cell_config.hpp"
#include "parry/stereo_calibration.hpp"
#include "sim/camera_shm_writer.hpp"

namespace parry::sim {

// The ball's centre in the WORLD frame at time t (s), or nullopt while there is none.
using BallPath = std::function<std::optional<Eigen::Vector3d>(double)>;

// Both eyes side by side, BGR24.
struct StereoImage {
    int width = 0;  // whole image, px (2 x eye width)
    int height = 0;
    double capture_time = 0.0;
    std::vector<std::uint8_t> bgr;

    [[nodiscard]] int stride() const { return 3 * width; }
    [[nodiscard]] StereoFrameView view(std::uint64_t sequence = 1) const {
        return {bgr.data(), width, height, stride(), PixelFormat::kBgr24, capture_time, sequence};
    }
};

// The same image as YUYV (BT.601 video range), what a UVC camera sends.
void bgr_to_yuyv(const StereoImage& image, std::vector<std::uint8_t>& yuyv);

class StereoCamera {
public:
    static constexpr int kExposureSamples = 8;

    // nullptr with `error` set when the calibration cannot be loaded.
    static std::unique_ptr<StereoCamera> create(const CellConfig& cell, std::uint64_t seed, std::string& error);

    void render(std::span<const BallPath> balls, double capture_time, StereoImage& out);
    // Renders and publishes; returns the frame number (CameraShmWriter::publish).
    std::uint64_t render_to(CameraShmWriter& writer, std::span<const BallPath> balls, double capture_time);

    // Whether the whole ball (centre `world`, world frame) lies inside both eyes' images and the
    // [camera] depth range: what the detector could find at all (occlusions aside).
    [[nodiscard]] bool sees(const Eigen::Vector3d& world) const;
    [[nodiscard]] const StereoCalibration& calibration() const { return calibration_; }
    [[nodiscard]] const Eigen::Isometry3d& T_world_camera() const { return T_world_camera_; }
    [[nodiscard]] double frame_period() const { return 1.0 / camera_.fps; }
    [[nodiscard]] const CameraConfig& camera() const { return camera_; }

private:
    StereoCamera() = default;
    void make_background();
    void draw_ball(int eye, const BallPath& ball, double capture_time, std::uint8_t* image);
    void add_noise(std::uint8_t* image, std::size_t bytes);

    CameraConfig camera_;
    double ball_radius_ = 0.0;
    StereoCalibration calibration_;
    Eigen::Isometry3d T_world_camera_ = Eigen::Isometry3d::Identity();
    std::vector<float> rays_[2];  // unit ray per pixel, eye frame, xyz
    std::vector<std::uint8_t> background_;
    std::vector<std::int8_t> noise_;
    std::mt19937_64 rng_;
    StereoImage scratch_;
};

}  // namespace parry::sim
