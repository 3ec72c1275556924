#pragma once
// The stereo camera's calibration and its sparse geometry: loading it (OpenCV's stereoCalibrate
// YAML, the ZED factory SN<serial>.conf, or a nominal ZED 2i-like pair), projecting a point
// into a raw (distorted) image, undistorting and rectifying a pixel, and triangulating one
// rectified pixel pair. Firmware-grade (no exceptions, no RTTI, no heap): the parsers read line
// by line into fixed buffers. Load at init: they do file I/O.
//
// Conventions (OpenCV's): the camera frame of each eye is x right, y down, z forward; a point
// X_left in the left eye's frame is X_right = R * X_left + T in the right eye's (metres). The
// distortion is OpenCV's rational/plumb-bob model, coefficients k1 k2 p1 p2 [k3 [k4 k5 k6]].
// The rectified frame of the left eye is R1 * X_left, of the right eye R2 * X_right; P1/P2 are
// the rectified projections (P2 carries -f*baseline in its (0,3) entry).
//
// File formats:
//   * OpenCV YAML (cv::FileStorage): "%YAML:1.0", then top-level `KEY: !!opencv-matrix` maps
//     with rows, cols, dt (d or f) and data: [ ... ] (data may span lines). Required: K1 D1 K2
//     D2 R T; optional R1 R2 P1 P2 (then used as given), Q, and scalars image_width/image_height.
//     T must be in metres (a baseline above 1 m is refused as "probably millimetres").
//   * ZED SN*.conf (ini): [LEFT_CAM_<RES>] and [RIGHT_CAM_<RES>] with fx fy cx cy k1 k2 p1 p2
//     k3 (k4 k5 k6 optional), RES = 2K/FHD/HD/VGA picked by the image width (2208/1920/1280/672);
//     [STEREO] Baseline, TY, TZ (mm: the right eye's optical centre in the left eye's frame) and
//     RX_<RES>, CV_<RES>, RZ_<RES> (rad: the rotation vector (RX, CV, RZ) of R). Other keys and
//     sections are ignored.
// Errors name the file, the key and the line.
#include <Eigen/Core>
#include <cstdint>

#include "parry/cell_config.hpp"
#include "parry/error_text.hpp"

namespace parry {

inline constexpr int kMaxDistortion = 8;

struct CameraIntrinsics {
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    double distortion[kMaxDistortion] = {};  // k1 k2 p1 p2 k3 k4 k5 k6; unused ones are 0
};

struct StereoCalibration {
    int width = 0;  // px per eye, 0 = not stated by the file
    int height = 0;
    CameraIntrinsics left;
    CameraIntrinsics right;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // X_right = R X_left + T
    Eigen::Vector3d T = Eigen::Vector3d::Zero();      // m
    bool has_rectification = false;                   // R1 R2 P1 P2 given by the file
    Eigen::Matrix3d R1 = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d R2 = Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero();
    Eigen::Matrix<double, 3, 4> P2 = Eigen::Matrix<double, 3, 4>::Zero();
};

enum class CalibrationStatus : std::uint8_t {
    kOk = 0,
    kFileError,    // cannot open or read, or a line too long
    kSyntaxError,  // not the expected file structure
    kMissingKey,   // a required matrix, section or key is absent
    kBadValue,     // a number that does not parse, a wrong matrix shape, an implausible value
};

[[nodiscard]] const char* calibration_status_name(CalibrationStatus s);

// ---- geometry ----

// Normalised undistorted (x, y) on the z = 1 plane -> normalised distorted, OpenCV's model.
[[nodiscard]] Eigen::Vector2d distort_normalized(const CameraIntrinsics& c, const Eigen::Vector2d& p);

// A point in the eye's frame -> raw (distorted) pixel. z must be > 0.
[[nodiscard]] Eigen::Vector2d project_point(const CameraIntrinsics& c, const Eigen::Vector3d& X);

// Whether a ball of radius `ball_radius` centred at `X_left` (the left eye's frame) lies whole
// inside both eyes' images and at a depth in [camera.depth_min, camera.depth_max]: what a detector
// can find at all, occlusions aside. The distortion polynomial folds points far outside the view
// back into the image, so the pinhole projection must be inside too (a lens's mild barrel: a few
// px of margin).
[[nodiscard]] bool ball_in_view(const StereoCalibration& calibration, const CameraConfig& camera, double ball_radius,
                                const Eigen::Vector3d& X_left);

// Raw pixel -> normalised undistorted (x, y): fixed-point iteration of the inverse model, run
// until it moves less than 1e-12 (at most 50 steps; OpenCV's default stops after 5).
[[nodiscard]] Eigen::Vector2d undistort_pixel(const CameraIntrinsics& c, const Eigen::Vector2d& uv);

// The rectified pair: rotations into the common rectified orientation and one pinhole per eye
// that shares f and cy (rows line up; cx may differ between the eyes).
struct Rectification {
    Eigen::Matrix3d R1 = Eigen::Matrix3d::Identity();  // left eye -> rectified left
    Eigen::Matrix3d R2 = Eigen::Matrix3d::Identity();  // right eye -> rectified right
    double f = 1.0;                                    // px
    double cx_left = 0.0;                              // px
    double cx_right = 0.0;                             // px
    double cy = 0.0;                                   // px
    double baseline = 0.0;                             // m, > 0: the right eye sits at +baseline along rectified x
};

[[nodiscard]] Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v);

// The file's R1/R2/P1/P2 when it has them; otherwise Bouguet's construction (what
// cv::stereoRectify does): each eye turns half of R, then both turn so the baseline is the x
// axis. f is the smaller fy, the principal points the eyes' own (zero disparity at infinity
// needs no common cx for a sparse triangulation).
[[nodiscard]] Rectification make_rectification(const StereoCalibration& cal);

// Raw pixel of one eye -> rectified pixel of that eye.
[[nodiscard]] Eigen::Vector2d rectify_pixel(const CameraIntrinsics& eye, const Eigen::Matrix3d& R_rect, double f,
                                            double cx, double cy, const Eigen::Vector2d& uv);

// Rectified pixels (left, right) -> point in the LEFT eye's frame (not the rectified one).
// The row is the mean of the two; disparity must be > 0 (the caller checks).
[[nodiscard]] Eigen::Vector3d triangulate_rectified(const Rectification& r, const Eigen::Vector2d& left,
                                                    const Eigen::Vector2d& right);

// ---- loading ----

// A ZED 2i-like pair with no distortion: 0.12 m baseline, fx = fy = 530 px at 1280 px width
// (scaled with the width), principal point in the middle.
[[nodiscard]] StereoCalibration nominal_stereo_calibration(int width, int height);

// OpenCV stereoCalibrate output (see the top of this file).
[[nodiscard]] CalibrationStatus load_opencv_stereo_yaml(const char* path, StereoCalibration& out, ErrorText& error);

// The ZED factory file for an image `eye_width` x `eye_height` per eye (see the top of this file).
[[nodiscard]] CalibrationStatus load_zed_conf(const char* path, int eye_width, int eye_height, StereoCalibration& out,
                                              ErrorText& error);

// The calibration [camera] names, checked against its image size.
[[nodiscard]] CalibrationStatus load_stereo_calibration(const CameraConfig& camera, StereoCalibration& out,
                                                        ErrorText& error);

}  // namespace parry
