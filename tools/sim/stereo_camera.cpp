#include "sim/stereo_camera.hpp"

#include <algorithm>
#include <cmath>

#include "parry/error_text.hpp"
#include "parry/hand_eye_file.hpp"

namespace parry::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kNoiseTableSize = std::size_t{1} << 20;  // a power of two: cheap wrap-around

std::uint8_t saturate(double v) { return static_cast<std::uint8_t>(std::clamp(v + 0.5, 0.0, 255.0)); }

}  // namespace

void bgr_to_yuyv(const StereoImage& image, std::vector<std::uint8_t>& yuyv) {
    yuyv.resize(static_cast<std::size_t>(image.width) * image.height * 2);
    for (int y = 0; y < image.height; ++y) {
        const std::uint8_t* in = image.bgr.data() + static_cast<std::size_t>(y) * image.stride();
        std::uint8_t* out = yuyv.data() + static_cast<std::size_t>(y) * image.width * 2;
        for (int x = 0; x < image.width; x += 2) {
            double u = 0.0, v = 0.0;
            for (int k = 0; k < 2; ++k) {
                const double b = in[3 * (x + k)], g = in[3 * (x + k) + 1], r = in[3 * (x + k) + 2];
                out[2 * (x + k)] = saturate(16.0 + 0.2568 * r + 0.5041 * g + 0.0979 * b);
                u += 128.0 - 0.1482 * r - 0.2910 * g + 0.4392 * b;
                v += 128.0 + 0.4392 * r - 0.3678 * g - 0.0714 * b;
            }
            out[2 * x + 1] = saturate(0.5 * u);
            out[2 * x + 3] = saturate(0.5 * v);
        }
    }
}

std::unique_ptr<StereoCamera> StereoCamera::create(const CellConfig& cell, std::uint64_t seed, std::string& error) {
    std::unique_ptr<StereoCamera> c(new StereoCamera());
    c->camera_ = cell.camera;
    c->ball_radius_ = cell.ball_radius;
    ErrorText why;
    if (load_stereo_calibration(cell.camera, c->calibration_, why) != CalibrationStatus::kOk) {
        error = why.c_str();
        return nullptr;
    }
    // The simulated camera stands where the cell places it, from whichever source parryd reads
    // (the hand-eye file or the inline mount), so the two can never disagree.
    HandEyeCalibration hand_eye;
    if (!load_camera_hand_eye(c->camera_, hand_eye, why)) {
        error = why.c_str();
        return nullptr;
    }
    c->T_world_camera_ = cell.robot.T_world_base() * c->camera_.T_base_camera();
    c->rng_.seed(seed);
    const int w = c->camera_.width, h = c->camera_.height;
    for (int eye = 0; eye < 2; ++eye) {
        const CameraIntrinsics& intrinsics = eye == 0 ? c->calibration_.left : c->calibration_.right;
        std::vector<float>& rays = c->rays_[eye];
        rays.resize(static_cast<std::size_t>(w) * h * 3);
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                const Eigen::Vector2d n = undistort_pixel(intrinsics, Eigen::Vector2d(x, y));
                const Eigen::Vector3d ray = Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
                float* out = &rays[(static_cast<std::size_t>(y) * w + x) * 3];
                out[0] = static_cast<float>(ray.x());
                out[1] = static_cast<float>(ray.y());
                out[2] = static_cast<float>(ray.z());
            }
        }
    }
    c->noise_.resize(kNoiseTableSize);
    std::normal_distribution<double> gauss(0.0, c->camera_.sim_noise);
    for (std::int8_t& n : c->noise_) n = static_cast<std::int8_t>(std::clamp(std::lround(gauss(c->rng_)), -127L, 127L));
    c->make_background();
    return c;
}

bool StereoCamera::sees(const Eigen::Vector3d& world) const {
    return ball_in_view(calibration_, camera_, ball_radius_, T_world_camera_.inverse() * world);
}

void StereoCamera::make_background() {
    const int w = camera_.width, h = camera_.height, stride = 6 * w;
    background_.assign(static_cast<std::size_t>(stride) * h, 0);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double scale = w / 1280.0;
    const double* distractor_rgb = camera_.sim_distractor_rgb[0] >= 0.0 ? camera_.sim_distractor_rgb : camera_.ball_rgb;
    const double distractor_bgr[3] = {distractor_rgb[2], distractor_rgb[1], distractor_rgb[0]};
    for (int eye = 0; eye < 2; ++eye) {
        std::uint8_t* base = background_.data() + 3 * eye * w;
        auto put = [&](int x, int y, const double* bgr) {
            if (x < 0 || y < 0 || x >= w || y >= h) return;
            std::uint8_t* p = base + static_cast<std::size_t>(y) * stride + 3 * x;
            for (int k = 0; k < 3; ++k) p[k] = saturate(bgr[k]);
        };
        // A wall: a vertical grey-blue gradient, a darker floor below the horizon.
        for (int y = 0; y < h; ++y) {
            const double t = static_cast<double>(y) / h;
            const double wall[3] = {150.0 - 40.0 * t, 140.0 - 40.0 * t, 125.0 - 40.0 * t};
            const double floor[3] = {70.0, 75.0, 80.0};
            for (int x = 0; x < w; ++x) put(x, y, t > 0.7 ? floor : wall);
        }
        // Clutter: boxes of muted colours (low saturation, never the ball's hue band).
        for (int i = 0; i < 40; ++i) {
            const int bw = static_cast<int>((20 + 140 * unit(rng_)) * scale),
                      bh = static_cast<int>((20 + 140 * unit(rng_)) * scale);
            const int x0 = static_cast<int>(unit(rng_) * w), y0 = static_cast<int>(unit(rng_) * h);
            const double grey = 40.0 + 170.0 * unit(rng_);
            const double tint[3] = {grey + 30.0 * (unit(rng_) - 0.5), grey + 30.0 * (unit(rng_) - 0.5),
                                    grey + 30.0 * (unit(rng_) - 0.5)};
            for (int y = y0; y < y0 + bh; ++y) {
                for (int x = x0; x < x0 + bw; ++x) put(x, y, tint);
            }
        }
        // Distractors of the ball's colour (or [camera.sim] distractor_rgb), different in each eye (no stereo partner).
        for (int i = 0; i < camera_.sim_distractors; ++i) {
            const double cx = unit(rng_) * w, cy = unit(rng_) * h;
            const double size = (6.0 + 24.0 * unit(rng_)) * scale + 4.0;
            const int kind = i % 4;
            const double cos45 = std::sqrt(0.5);
            for (int y = static_cast<int>(cy - 2 * size); y <= static_cast<int>(cy + 2 * size); ++y) {
                for (int x = static_cast<int>(cx - 2 * size); x <= static_cast<int>(cx + 2 * size); ++x) {
                    const double dx = x - cx, dy = y - cy;
                    bool inside = false;
                    switch (kind) {
                        case 0: inside = std::fabs(dx) <= size && std::fabs(dy) <= 0.6 * size; break;  // rectangle
                        case 1:  // a square turned 45 degrees
                            inside = std::fabs(cos45 * (dx + dy)) <= 0.7 * size &&
                                     std::fabs(cos45 * (dx - dy)) <= 0.7 * size;
                            break;
                        case 2:
                            inside = (dx * dx) / (4.0 * size * size) + (dy * dy) / (0.16 * size * size) <= 1.0;
                            break;
                        default: inside = dx * dx + dy * dy <= 0.36 * size * size; break;  // a disc, one eye only
                    }
                    if (inside) put(x, y, distractor_bgr);
                }
            }
        }
    }
}

void StereoCamera::draw_ball(int eye, const BallPath& ball, double capture_time, std::uint8_t* image) {
    const int w = camera_.width, h = camera_.height, stride = 6 * w;
    const CameraIntrinsics& intrinsics = eye == 0 ? calibration_.left : calibration_.right;
    const Eigen::Isometry3d camera_world = T_world_camera_.inverse();
    Eigen::Vector3d centres[kExposureSamples];
    double radii[kExposureSamples];  // angular radius, rad
    bool visible[kExposureSamples] = {};
    int x0 = w, y0 = h, x1 = -1, y1 = -1;
    for (int k = 0; k < kExposureSamples; ++k) {
        const double t = capture_time + camera_.exposure * ((k + 0.5) / kExposureSamples - 0.5);
        const std::optional<Eigen::Vector3d> world = ball(t);
        if (!world) continue;
        Eigen::Vector3d c = camera_world * *world;
        if (eye == 1) c = calibration_.R * c + calibration_.T;
        const double distance = c.norm();
        if (c.z() < ball_radius_ + 0.05 || distance <= ball_radius_) continue;
        visible[k] = true;
        centres[k] = c / distance;
        radii[k] = std::asin(ball_radius_ / distance);
        const Eigen::Vector2d px = project_point(intrinsics, c);
        const double r = intrinsics.K(0, 0) * std::tan(radii[k]) * 1.3 + 3.0;
        if (!std::isfinite(px.x()) || !std::isfinite(px.y())) continue;
        x0 = std::min(x0, static_cast<int>(std::floor(px.x() - r)));
        x1 = std::max(x1, static_cast<int>(std::ceil(px.x() + r)));
        y0 = std::min(y0, static_cast<int>(std::floor(px.y() - r)));
        y1 = std::max(y1, static_cast<int>(std::ceil(px.y() + r)));
    }
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, w - 1);
    y1 = std::min(y1, h - 1);
    const double pixel_angle = 1.0 / intrinsics.K(0, 0);
    const double ball_bgr[3] = {camera_.ball_rgb[2], camera_.ball_rgb[1], camera_.ball_rgb[0]};
    const std::vector<float>& rays = rays_[eye];
    for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
            const float* ray = &rays[(static_cast<std::size_t>(y) * w + x) * 3];
            const Eigen::Vector3d d(ray[0], ray[1], ray[2]);
            double coverage = 0.0, light = 0.0;
            for (int k = 0; k < kExposureSamples; ++k) {
                if (!visible[k]) continue;
                const double angle = std::atan2(d.cross(centres[k]).norm(), d.dot(centres[k]));
                const double c = std::clamp((radii[k] - angle) / pixel_angle + 0.5, 0.0, 1.0);
                if (c <= 0.0) continue;
                const double rim = std::min(angle / radii[k], 1.0);
                coverage += c;
                light += c * (1.0 - 0.3 * rim * rim);
            }
            if (coverage <= 0.0) continue;
            coverage /= kExposureSamples;
            light /= kExposureSamples;
            std::uint8_t* p = image + static_cast<std::size_t>(y) * stride + 3 * (eye * w + x);
            for (int k = 0; k < 3; ++k) p[k] = saturate(p[k] * (1.0 - coverage) + ball_bgr[k] * light);
        }
    }
}

void StereoCamera::add_noise(std::uint8_t* image, std::size_t bytes) {
    if (camera_.sim_noise <= 0.0) return;
    std::size_t at = rng_() & (kNoiseTableSize - 1);
    const std::size_t stride = 1 + 2 * (rng_() % 64);  // odd: walks the whole table
    for (std::size_t i = 0; i < bytes; ++i) {
        const int v = image[i] + noise_[at];
        image[i] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
        at = (at + stride) & (kNoiseTableSize - 1);
    }
}

void StereoCamera::render(std::span<const BallPath> balls, double capture_time, StereoImage& out) {
    out.width = 2 * camera_.width;
    out.height = camera_.height;
    out.capture_time = capture_time;
    out.bgr = background_;
    for (const BallPath& ball : balls) {
        for (int eye = 0; eye < 2; ++eye) draw_ball(eye, ball, capture_time, out.bgr.data());
    }
    add_noise(out.bgr.data(), out.bgr.size());
}

std::uint64_t StereoCamera::render_to(CameraShmWriter& writer, std::span<const BallPath> balls, double capture_time) {
    render(balls, capture_time, scratch_);
    return writer.publish(scratch_.bgr.data(), scratch_.bgr.size(), capture_time);
}

}  // namespace parry::sim
