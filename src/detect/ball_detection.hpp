#pragma once
// What the ball detector reports for one stereo frame (ball_detector.hpp makes it): the one
// best ball (BallDetection), or every ball (BallDetections). The fitter consumes position_base,
// covariance_base and capture_time of the kOk ones.
#include <Eigen/Core>
#include <cstdint>

namespace parry::detect {

enum class DetectionStatus : std::uint8_t {
    kOk = 0,
    kNoBall,       // no blob pair of the ball's colour, size, shape and epipolar geometry
    kAmbiguous,    // acquisition (no prediction) found two or more distinct balls; the best is filled in
    kOutOfDepth,   // the only consistent pairs lie outside [camera] depth_min..depth_max
    kOutOfBounds,  // ... or outside the [camera] bounds box (base frame)
    kWrongFrame,   // the frame's size or format is not the calibrated camera's
    kClutter,      // more colour runs than the detector's buffers hold: the thresholds match the scene
};

[[nodiscard]] constexpr const char* detection_status_name(DetectionStatus s) {
    switch (s) {
        case DetectionStatus::kOk: return "ok";
        case DetectionStatus::kNoBall: return "no-ball";
        case DetectionStatus::kAmbiguous: return "ambiguous";
        case DetectionStatus::kOutOfDepth: return "out-of-depth";
        case DetectionStatus::kOutOfBounds: return "out-of-bounds";
        case DetectionStatus::kWrongFrame: return "wrong-frame";
        case DetectionStatus::kClutter: return "clutter";
    }
    return "?";
}

// A pixel rectangle of one eye, [x0, x1) x [y0, y1), eye-local columns.
struct PixelWindow {
    int x0 = 0;
    int y0 = 0;
    int x1 = 0;
    int y1 = 0;
};

struct BallDetection {
    DetectionStatus status = DetectionStatus::kNoBall;
    double capture_time = 0.0;  // s, the frame's (mid-exposure)
    std::uint64_t frame_sequence = 0;
    Eigen::Vector3d position_camera = Eigen::Vector3d::Zero();  // m, left eye's optical frame
    Eigen::Vector3d position_base = Eigen::Vector3d::Zero();    // m, robot base frame
    // m^2, base frame: centroid noise ([camera] centroid_sigma_px, plus 5 % of the blob's radius
    // for blur and silhouette effects) through the stereo geometry; the depth's sigma grows as
    // z^2 / (f * baseline).
    Eigen::Matrix3d covariance_base = Eigen::Matrix3d::Zero();
    double pixel_radius = 0.0;                                // px, mean of both eyes
    Eigen::Vector2d centroid_left = Eigen::Vector2d::Zero();  // px, raw image, sub-pixel
    Eigen::Vector2d centroid_right = Eigen::Vector2d::Zero();
    double disparity = 0.0;  // px, rectified
    int pixel_count_left = 0;
    int pixel_count_right = 0;
    int candidates_left = 0;  // blobs that passed size and shape
    int candidates_right = 0;
    bool full_frame = true;  // searched the whole image (acquisition) rather than a predicted window
    PixelWindow window_left;
    PixelWindow window_right;
};

// Every ball of one frame (BallDetector::detect_all): each blob pair that passes the shape,
// size, epipolar, depth, bounds and static-clutter checks, each blob in one pair at most.
struct BallDetections {
    static constexpr int kMaxBalls = 8;
    // kOk with count >= 1; otherwise why there is none (kAmbiguous never: several are the point).
    DetectionStatus status = DetectionStatus::kNoBall;
    double capture_time = 0.0;  // s, the frame's (mid-exposure)
    std::uint64_t frame_sequence = 0;
    bool full_frame = true;  // searched the whole image rather than the tracks' windows
    int count = 0;
    int overflow = 0;  // balls found beyond kMaxBalls: not reported (the least ball-like ones)
    BallDetection balls[kMaxBalls];  // status kOk each, most ball-like first
};

}  // namespace parry::detect
