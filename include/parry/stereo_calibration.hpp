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
#include <Eigen/Geometry>
#include <cmath>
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

[[nodiscard]] constexpr const char* calibration_status_name(CalibrationStatus s) {
    switch (s) {
        case CalibrationStatus::kOk: return "ok";
        case CalibrationStatus::kFileError: return "file-error";
        case CalibrationStatus::kSyntaxError: return "syntax-error";
        case CalibrationStatus::kMissingKey: return "missing-key";
        case CalibrationStatus::kBadValue: return "bad-value";
    }
    return "?";
}

// ---- geometry ----

// Normalised undistorted (x, y) on the z = 1 plane -> normalised distorted, OpenCV's model.
[[nodiscard]] inline Eigen::Vector2d distort_normalized(const CameraIntrinsics& c, const Eigen::Vector2d& p) {
    const double* d = c.distortion;
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = (1.0 + ((d[4] * r2 + d[1]) * r2 + d[0]) * r2) / (1.0 + ((d[7] * r2 + d[6]) * r2 + d[5]) * r2);
    return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x),
            y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y};
}

// A point in the eye's frame -> raw (distorted) pixel. z must be > 0.
[[nodiscard]] inline Eigen::Vector2d project_point(const CameraIntrinsics& c, const Eigen::Vector3d& X) {
    const Eigen::Vector2d d = distort_normalized(c, Eigen::Vector2d(X.x() / X.z(), X.y() / X.z()));
    return {c.K(0, 0) * d.x() + c.K(0, 1) * d.y() + c.K(0, 2), c.K(1, 1) * d.y() + c.K(1, 2)};
}

// Whether a ball of radius `ball_radius` centred at `X_left` (the left eye's frame) lies whole
// inside both eyes' images and at a depth in [camera.depth_min, camera.depth_max]: what a detector
// can find at all, occlusions aside. The distortion polynomial folds points far outside the view
// back into the image, so the pinhole projection must be inside too (a lens's mild barrel: a few
// px of margin).
[[nodiscard]] inline bool ball_in_view(const StereoCalibration& calibration, const CameraConfig& camera,
                                       double ball_radius, const Eigen::Vector3d& X_left) {
    if (!(X_left.z() >= camera.depth_min && X_left.z() <= camera.depth_max)) return false;
    for (int eye = 0; eye < 2; ++eye) {
        const Eigen::Vector3d c = eye == 0 ? X_left : Eigen::Vector3d(calibration.R * X_left + calibration.T);
        if (!(c.z() > ball_radius)) return false;
        const CameraIntrinsics& intrinsics = eye == 0 ? calibration.left : calibration.right;
        const double r = intrinsics.K(0, 0) * ball_radius / c.z();
        auto inside = [&](const Eigen::Vector2d& px) {
            return std::isfinite(px.x()) && std::isfinite(px.y()) && px.x() >= r && px.y() >= r &&
                   px.x() <= camera.width - 1 - r && px.y() <= camera.height - 1 - r;
        };
        const Eigen::Vector3d pinhole = intrinsics.K * (c / c.z());
        if (!inside(project_point(intrinsics, c)) || !inside(pinhole.head<2>())) return false;
    }
    return true;
}

// Raw pixel -> normalised undistorted (x, y): fixed-point iteration of the inverse model, run
// until it moves less than 1e-12 (at most 50 steps; OpenCV's default stops after 5).
[[nodiscard]] inline Eigen::Vector2d undistort_pixel(const CameraIntrinsics& c, const Eigen::Vector2d& uv) {
    const double* d = c.distortion;
    const double yd = (uv.y() - c.K(1, 2)) / c.K(1, 1);
    const double xd = (uv.x() - c.K(0, 2) - c.K(0, 1) * yd) / c.K(0, 0);
    double x = xd, y = yd;
    for (int i = 0; i < 50; ++i) {
        const double r2 = x * x + y * y;
        const double inverse_radial =
            (1.0 + ((d[7] * r2 + d[6]) * r2 + d[5]) * r2) / (1.0 + ((d[4] * r2 + d[1]) * r2 + d[0]) * r2);
        const double dx = 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
        const double dy = d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
        const double nx = (xd - dx) * inverse_radial;
        const double ny = (yd - dy) * inverse_radial;
        const bool settled = std::fabs(nx - x) + std::fabs(ny - y) < 1e-12;
        x = nx;
        y = ny;
        if (settled) break;
    }
    return {x, y};
}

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

[[nodiscard]] inline Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& v) {
    const double angle = v.norm();
    if (angle < 1e-300) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

// The file's R1/R2/P1/P2 when it has them; otherwise Bouguet's construction (what
// cv::stereoRectify does): each eye turns half of R, then both turn so the baseline is the x
// axis. f is the smaller fy, the principal points the eyes' own (zero disparity at infinity
// needs no common cx for a sparse triangulation).
[[nodiscard]] inline Rectification make_rectification(const StereoCalibration& cal) {
    Rectification r;
    if (cal.has_rectification) {
        r.R1 = cal.R1;
        r.R2 = cal.R2;
        r.f = cal.P1(0, 0);
        r.cx_left = cal.P1(0, 2);
        r.cx_right = cal.P2(0, 2);
        r.cy = cal.P1(1, 2);
        r.baseline = -cal.P2(0, 3) / cal.P2(0, 0);
        return r;
    }
    const Eigen::AngleAxisd whole(cal.R);
    const Eigen::Matrix3d half_back = rotation_from_vector(-0.5 * whole.angle() * whole.axis());
    const Eigen::Vector3d t = half_back * cal.T;
    const int axis = std::fabs(t.x()) > std::fabs(t.y()) ? 0 : 1;
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    target[axis] = t[axis] > 0.0 ? 1.0 : -1.0;
    Eigen::Vector3d w = t.cross(target);
    const double nw = w.norm();
    if (nw > 0.0) w *= std::acos(std::fabs(t[axis]) / t.norm()) / nw;
    const Eigen::Matrix3d turn = rotation_from_vector(w);
    r.R1 = turn * half_back.transpose();
    r.R2 = turn * half_back;
    r.f = cal.left.K(1, 1) < cal.right.K(1, 1) ? cal.left.K(1, 1) : cal.right.K(1, 1);
    r.cx_left = cal.left.K(0, 2);
    r.cx_right = cal.right.K(0, 2);
    r.cy = 0.5 * (cal.left.K(1, 2) + cal.right.K(1, 2));
    r.baseline = t.norm();
    return r;
}

// Raw pixel of one eye -> rectified pixel of that eye.
[[nodiscard]] inline Eigen::Vector2d rectify_pixel(const CameraIntrinsics& eye, const Eigen::Matrix3d& R_rect, double f,
                                                   double cx, double cy, const Eigen::Vector2d& uv) {
    const Eigen::Vector2d n = undistort_pixel(eye, uv);
    const Eigen::Vector3d ray = R_rect * Eigen::Vector3d(n.x(), n.y(), 1.0);
    return {f * ray.x() / ray.z() + cx, f * ray.y() / ray.z() + cy};
}

// Rectified pixels (left, right) -> point in the LEFT eye's frame (not the rectified one).
// The row is the mean of the two; disparity must be > 0 (the caller checks).
[[nodiscard]] inline Eigen::Vector3d triangulate_rectified(const Rectification& r, const Eigen::Vector2d& left,
                                                           const Eigen::Vector2d& right) {
    const double disparity = (left.x() - r.cx_left) - (right.x() - r.cx_right);
    const double z = r.f * r.baseline / disparity;
    const double v = 0.5 * (left.y() + right.y());
    const Eigen::Vector3d rectified((left.x() - r.cx_left) * z / r.f, (v - r.cy) * z / r.f, z);
    return r.R1.transpose() * rectified;
}

// ---- loading ----

// A ZED 2i-like pair with no distortion: 0.12 m baseline, fx = fy = 530 px at 1280 px width
// (scaled with the width), principal point in the middle.
[[nodiscard]] inline StereoCalibration nominal_stereo_calibration(int width, int height) {
    StereoCalibration cal;
    cal.width = width;
    cal.height = height;
    const double f = 530.0 * width / 1280.0;
    for (CameraIntrinsics* eye : {&cal.left, &cal.right}) {
        eye->K << f, 0.0, 0.5 * (width - 1), 0.0, f, 0.5 * (height - 1), 0.0, 0.0, 1.0;
    }
    cal.T = Eigen::Vector3d(-0.12, 0.0, 0.0);
    return cal;
}

// OpenCV stereoCalibrate output (see the top of this file).
[[nodiscard]] CalibrationStatus load_opencv_stereo_yaml(const char* path, StereoCalibration& out, ErrorText& error);

// The ZED factory file for an image `eye_width` x `eye_height` per eye (see the top of this file).
[[nodiscard]] CalibrationStatus load_zed_conf(const char* path, int eye_width, int eye_height, StereoCalibration& out,
                                              ErrorText& error);

// The calibration [camera] names, checked against its image size.
[[nodiscard]] CalibrationStatus load_stereo_calibration(const CameraConfig& camera, StereoCalibration& out,
                                                        ErrorText& error);

}  // namespace parry
