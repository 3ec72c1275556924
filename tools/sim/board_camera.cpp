#include "sim/board_camera.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace parry::sim {

namespace {

constexpr int kSubsamples = 4;                                 // per pixel and axis
constexpr double kBlack = 30.0, kWhite = 220.0, kBack = 50.0;  // 8-bit grey of the board
constexpr double kBlurSigma = 0.6;                             // px

}  // namespace

BoardCamera::BoardCamera(const CameraIntrinsics& eye, int width, int height, double noise, std::uint64_t seed)
    : width_(width), height_(height), noise_(noise), rng_(seed) {
    corner_rays_.resize(static_cast<std::size_t>(width + 1) * (height + 1));
    for (int y = 0; y <= height; ++y) {
        for (int x = 0; x <= width; ++x) {
            corner_rays_[static_cast<std::size_t>(y) * (width + 1) + x] =
                undistort_pixel(eye, Eigen::Vector2d(x - 0.5, y - 0.5));
        }
    }
}

cv::Mat BoardCamera::render(const calib::BoardSpec& board, const Eigen::Isometry3d& T_camera_board) {
    const Eigen::Matrix3d R = T_camera_board.linear();
    const Eigen::Vector3d origin = T_camera_board.translation();
    const Eigen::Vector3d normal = R.col(2);
    // The camera's centre in the board frame: in front of the printed face when its z < 0.
    const bool face_visible = (R.transpose() * -origin).z() < 0.0;
    cv::Mat image(height_, width_, CV_64F);
    const std::size_t row = static_cast<std::size_t>(width_) + 1;
    for (int y = 0; y < height_; ++y) {
        for (int x = 0; x < width_; ++x) {
            const Eigen::Vector2d& a = corner_rays_[y * row + x];
            const Eigen::Vector2d& b = corner_rays_[y * row + x + 1];
            const Eigen::Vector2d& c = corner_rays_[(y + 1) * row + x];
            const Eigen::Vector2d& d = corner_rays_[(y + 1) * row + x + 1];
            // A wall behind the board: a grey gradient.
            const double wall = 120.0 + 40.0 * y / height_;
            double sum = 0.0;
            for (int j = 0; j < kSubsamples; ++j) {
                const double v = (j + 0.5) / kSubsamples;
                for (int i = 0; i < kSubsamples; ++i) {
                    const double u = (i + 0.5) / kSubsamples;
                    const Eigen::Vector2d n = (1 - v) * ((1 - u) * a + u * b) + v * ((1 - u) * c + u * d);
                    const Eigen::Vector3d ray(n.x(), n.y(), 1.0);
                    const double along = normal.dot(ray);
                    const double t = along != 0.0 ? normal.dot(origin) / along : -1.0;
                    double shade = -1.0;
                    if (t > 0.0) {
                        const Eigen::Vector3d p = R.transpose() * (t * ray - origin);
                        shade = board.shade(p.x(), p.y());
                    }
                    sum += shade < 0.0 ? wall : !face_visible ? kBack : kBlack + (kWhite - kBlack) * shade;
                }
            }
            image.at<double>(y, x) = sum / (kSubsamples * kSubsamples);
        }
    }
    cv::GaussianBlur(image, image, cv::Size(0, 0), kBlurSigma);
    std::normal_distribution<double> gauss(0.0, noise_);
    cv::Mat out(height_, width_, CV_8U);
    for (int y = 0; y < height_; ++y) {
        for (int x = 0; x < width_; ++x) {
            const double value = image.at<double>(y, x) + (noise_ > 0.0 ? gauss(rng_) : 0.0);
            out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
        }
    }
    return out;
}

}  // namespace parry::sim
