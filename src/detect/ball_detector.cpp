#include "detect/ball_detector.hpp"

#include <cmath>
#include <new>

namespace parry::detect {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Blobs this small are too coarse for shape statistics; they are judged by size and geometry.
constexpr double kMinShapeRadius = 4.0;  // px
constexpr double kMaxElongation = 3.0;   // major/minor axis: blur stretches a moving ball
constexpr double kMinMomentFill = 0.8;   // count / ellipse area from the second moments
constexpr double kMaxMomentFill = 1.15;
constexpr double kMinBoxFill = 0.55;     // count / bounding box: a disc has pi/4
constexpr double kMaxBoxFill = 0.92;     // an axis-aligned rectangle has 1
constexpr double kMaxCountRatio = 1.5;   // the two eyes see nearly the same ball
constexpr double kMinRadiusRatio = 0.5;  // measured / expected pixel radius at that depth
constexpr double kMaxRadiusRatio = 1.8;
constexpr double kRadiusSlack = 1.5;  // px, digitisation of tiny balls
// The centroid's error grows with the blob beyond the pixel noise: motion blur, shading and the
// perspective shift of a sphere's silhouette off the optical axis. Measured on the simulated
// camera's close passes (sim_camera_replay_test): a few percent of the radius.
constexpr double kCentroidSigmaPerRadius = 0.05;
constexpr double kDistinctBalls = 2.0;    // ball radii between two detections that are two balls
constexpr double kStaticPixels = 0.3;     // px: a pair this close to where it was first seen ...
constexpr double kStaticDisparity = 0.2;  // px  ... with this little change of disparity ...
constexpr double kStaticSpan = 0.1;       // s   ... for this long is part of the scene

int clamp(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace

HsvBand HsvBand::from_config(const CameraConfig& camera) {
    HsvBand b;
    b.h_lower = static_cast<float>(camera.hsv_lower[0]);
    b.h_upper = static_cast<float>(camera.hsv_upper[0]);
    b.s_lower = static_cast<float>(camera.hsv_lower[1]);
    b.s_upper = static_cast<float>(camera.hsv_upper[1]);
    b.v_lower = static_cast<int>(std::ceil(camera.hsv_lower[2]));
    b.v_upper = static_cast<int>(std::floor(camera.hsv_upper[2]));
    b.min_delta = static_cast<int>(std::floor(camera.hsv_lower[1] * camera.hsv_lower[2] / 255.0));
    return b;
}

bool BallDetector::init(const CameraConfig& camera, const StereoCalibration& calibration, double ball_radius,
                        ErrorText& error) {
    ready_ = false;
    if (calibration.width != camera.width || calibration.height != camera.height) {
        error.set("ball detector: calibration is for %dx%d per eye, [camera] says %dx%d", calibration.width,
                  calibration.height, camera.width, camera.height);
        return false;
    }
    if (!(ball_radius > 0.0)) {
        error.set("ball detector: ball radius %g m must be > 0", ball_radius);
        return false;
    }
    camera_ = camera;
    cal_ = calibration;
    rect_ = make_rectification(calibration);
    band_ = HsvBand::from_config(camera);
    T_base_camera_ = camera.T_base_camera();
    ball_radius_ = ball_radius;
    for (Sighting& s : sightings_) s = Sighting{};
    pairs_.reset(new (std::nothrow) Pair[kMaxPairs]);
    if (!pairs_) {
        error.set("ball detector: no memory for %d blob pairs", kMaxPairs);
        return false;
    }
    for (Eye& eye : eyes_) {
        eye.runs.reset(new (std::nothrow) Run[kMaxRuns]);
        eye.blobs.reset(new (std::nothrow) Blob[kMaxRuns]);
        if (!eye.runs || !eye.blobs) {
            error.set("ball detector: no memory for %d runs per eye", kMaxRuns);
            return false;
        }
    }
    ready_ = true;
    return true;
}

bool BallDetector::window_for(const Eigen::Vector3d& predicted_base, PixelWindow& left, PixelWindow& right) const {
    const Eigen::Vector3d in_left = T_base_camera_.inverse() * predicted_base;
    const Eigen::Vector3d in_right = cal_.R * in_left + cal_.T;
    if (in_left.z() < camera_.depth_min * 0.5 || in_right.z() < camera_.depth_min * 0.5) return false;
    const Eigen::Vector3d* points[2] = {&in_left, &in_right};
    const CameraIntrinsics* eyes[2] = {&cal_.left, &cal_.right};
    PixelWindow* windows[2] = {&left, &right};
    for (int i = 0; i < 2; ++i) {
        const Eigen::Vector2d px = project_point(*eyes[i], *points[i]);
        const double r = eyes[i]->K(0, 0) * ball_radius_ / points[i]->z();
        const double half = camera_.search_window_px + 2.0 * r;
        if (!std::isfinite(px.x()) || !std::isfinite(px.y()) || !(half < 1e6)) return false;
        PixelWindow& w = *windows[i];
        // Even columns: a YUYV pixel pair is converted together.
        w.x0 = clamp(static_cast<int>(std::floor(px.x() - half)), 0, cal_.width) & ~1;
        w.x1 = clamp(static_cast<int>(std::ceil(px.x() + half)) + 1, 0, cal_.width);
        w.x1 = clamp((w.x1 + 1) & ~1, 0, cal_.width);
        w.y0 = clamp(static_cast<int>(std::floor(px.y() - half)), 0, cal_.height);
        w.y1 = clamp(static_cast<int>(std::ceil(px.y() + half)) + 1, 0, cal_.height);
        if (w.x1 <= w.x0 || w.y1 <= w.y0) return false;
    }
    return true;
}

// A run of in-band pixels [x0, x1] on row y: joined to every run of the previous row it
// touches (8-connectivity).
void BallDetector::add_run(Eye& eye, int y, int x0, int x1, int& previous_begin, int previous_end) {
    if (eye.run_count == kMaxRuns) {
        eye.overflow = true;
        return;
    }
    const int index = eye.run_count++;
    Run& run = eye.runs[index];
    run = {y, x0, x1, index};
    auto root = [&](int i) {
        while (eye.runs[i].parent != i) {
            eye.runs[i].parent = eye.runs[eye.runs[i].parent].parent;
            i = eye.runs[i].parent;
        }
        return i;
    };
    // Previous-row runs ending left of this one can never touch a later run of this row.
    while (previous_begin < previous_end && eye.runs[previous_begin].x1 < x0 - 1) ++previous_begin;
    for (int p = previous_begin; p < previous_end && eye.runs[p].x0 <= x1 + 1; ++p) {
        const int a = root(p);
        const int b = root(index);
        if (a != b) {
            if (a < b)
                eye.runs[b].parent = a;
            else
                eye.runs[a].parent = b;
        }
    }
}

template <PixelFormat kFormat>
void BallDetector::scan_rows(const StereoFrameView& frame, int column_offset, const PixelWindow& window, Eye& eye) {
    int previous_begin = 0;
    int previous_end = 0;
    for (int y = window.y0; y < window.y1 && !eye.overflow; ++y) {
        const std::uint8_t* row = frame.data + static_cast<std::ptrdiff_t>(y) * frame.stride;
        const int row_begin = eye.run_count;
        int start = -1;
        auto pixel = [&](int x, bool in) {
            if (in) {
                if (start < 0) start = x;
            } else if (start >= 0) {
                add_run(eye, y, start, x - 1, previous_begin, previous_end);
                start = -1;
            }
        };
        if constexpr (kFormat == PixelFormat::kYuyv) {
            for (int x = window.x0; x < window.x1; x += 2) {
                const std::uint8_t* p = row + 2 * (column_offset + x);
                const HsvBand::Chroma chroma = HsvBand::chroma(p[1], p[3]);
                if (!band_.may_match(chroma)) {
                    pixel(x, false);
                    pixel(x + 1, false);
                    continue;
                }
                for (int k = 0; k < 2; ++k) {
                    const int c = 298 * (p[2 * k] - 16);
                    const int r = clamp((c + chroma.red) >> 8, 0, 255);
                    const int g = clamp((c + chroma.green) >> 8, 0, 255);
                    const int b = clamp((c + chroma.blue) >> 8, 0, 255);
                    pixel(x + k, band_.contains(r, g, b));
                }
            }
        } else {
            for (int x = window.x0; x < window.x1; ++x) {
                const std::uint8_t* p = row + 3 * (column_offset + x);
                pixel(x, band_.contains(p[2], p[1], p[0]));
            }
        }
        pixel(window.x1, false);
        previous_begin = row_begin;
        previous_end = eye.run_count;
    }
}

void BallDetector::scan(const StereoFrameView& frame, int eye_index, const PixelWindow& window) {
    Eye& eye = eyes_[eye_index];
    eye.run_count = 0;
    eye.overflow = false;
    eye.candidate_count = 0;
    const int offset = eye_index == 0 ? 0 : cal_.width;
    if (frame.format == PixelFormat::kYuyv) {
        scan_rows<PixelFormat::kYuyv>(frame, offset, window, eye);
    } else {
        scan_rows<PixelFormat::kBgr24>(frame, offset, window, eye);
    }
    collect(eye, eye_index, window);
}

// Component statistics, then the size and shape checks.
void BallDetector::collect(Eye& eye, int eye_index, const PixelWindow& window) {
    for (int i = 0; i < eye.run_count; ++i) {
        Run& run = eye.runs[i];
        int root = i;
        while (eye.runs[root].parent != root) root = eye.runs[root].parent;
        run.parent = root;
        Blob& blob = eye.blobs[root];
        if (root == i) blob = Blob{0.0, 0.0, 0.0, 0.0, 0.0, 0.0, run.x0, run.y, run.x1, run.y};
        const double n = run.x1 - run.x0 + 1;
        const double a = run.x0;
        const double b = run.x1;
        const double sum_x = n * (a + b) / 2.0;
        const double sum_xx = (b * (b + 1.0) * (2.0 * b + 1.0) - (a - 1.0) * a * (2.0 * a - 1.0)) / 6.0;
        const double y = run.y;
        blob.count += n;
        blob.sx += sum_x;
        blob.sy += n * y;
        blob.sxx += sum_xx;
        blob.syy += n * y * y;
        blob.sxy += y * sum_x;
        if (run.x0 < blob.x0) blob.x0 = run.x0;
        if (run.x1 > blob.x1) blob.x1 = run.x1;
        if (run.y > blob.y1) blob.y1 = run.y;
    }
    const CameraIntrinsics& intrinsics = eye_index == 0 ? cal_.left : cal_.right;
    const Eigen::Matrix3d& R_rect = eye_index == 0 ? rect_.R1 : rect_.R2;
    const double cx = eye_index == 0 ? rect_.cx_left : rect_.cx_right;
    for (int i = 0; i < eye.run_count; ++i) {
        if (eye.runs[i].parent != i) continue;
        const Blob& blob = eye.blobs[i];
        if (blob.count < camera_.min_pixels) continue;
        // Cut by the window (or the image): its centroid would be biased inwards.
        if (blob.x0 <= window.x0 || blob.y0 <= window.y0 || blob.x1 >= window.x1 - 1 || blob.y1 >= window.y1 - 1) {
            continue;
        }
        const double mx = blob.sx / blob.count;
        const double my = blob.sy / blob.count;
        const double radius = std::sqrt(blob.count / kPi);
        if (radius >= kMinShapeRadius) {
            const double vxx = blob.sxx / blob.count - mx * mx;
            const double vyy = blob.syy / blob.count - my * my;
            const double vxy = blob.sxy / blob.count - mx * my;
            const double mean = 0.5 * (vxx + vyy);
            const double spread = std::sqrt(0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy);
            const double major = mean + spread;
            const double minor = mean - spread;
            if (!(minor > 0.0) || major > kMaxElongation * kMaxElongation * minor) continue;
            const double moment_fill = blob.count / (4.0 * kPi * std::sqrt(major * minor));
            const double box_fill = blob.count / ((blob.x1 - blob.x0 + 1.0) * (blob.y1 - blob.y0 + 1.0));
            if (moment_fill < kMinMomentFill || moment_fill > kMaxMomentFill) continue;
            if (box_fill < kMinBoxFill || box_fill > kMaxBoxFill) continue;
        }
        int slot = eye.candidate_count;
        if (slot == kMaxCandidates) {
            // Keep the largest: noise specks are small, the ball is not.
            slot = 0;
            for (int c = 1; c < kMaxCandidates; ++c) {
                if (eye.candidates[c].count < eye.candidates[slot].count) slot = c;
            }
            if (eye.candidates[slot].count >= blob.count) continue;
        } else {
            ++eye.candidate_count;
        }
        Candidate& c = eye.candidates[slot];
        c.centroid = Eigen::Vector2d(mx, my);
        c.rectified = rectify_pixel(intrinsics, R_rect, rect_.f, cx, rect_.cy, c.centroid);
        c.radius = radius;
        c.count = static_cast<int>(blob.count);
    }
}

bool BallDetector::is_static(const Eigen::Vector2d& rectified_left, double disparity, double capture_time) {
    int oldest = 0;
    for (int i = 0; i < kMaxStatic; ++i) {
        Sighting& s = sightings_[i];
        if (s.used && (s.rectified_left - rectified_left).norm() <= kStaticPixels &&
            std::fabs(s.disparity - disparity) <= kStaticDisparity) {
            if (capture_time > s.last_seen) s.last_seen = capture_time;
            return s.last_seen - s.first_seen >= kStaticSpan;
        }
        if (!s.used || (sightings_[oldest].used && s.last_seen < sightings_[oldest].last_seen)) oldest = i;
    }
    sightings_[oldest] = Sighting{rectified_left, disparity, capture_time, capture_time, true};
    return false;
}

Eigen::Matrix3d BallDetector::covariance_camera(const Candidate& left, const Candidate& right) const {
    const double b = rect_.baseline;
    const double f = rect_.f;
    const double xl = left.rectified.x() - rect_.cx_left;
    const double yv = 0.5 * (left.rectified.y() + right.rectified.y()) - rect_.cy;
    const double d = xl - (right.rectified.x() - rect_.cx_right);
    const double d2 = d * d;
    // Jacobian of (X, Y, Z) in the rectified frame w.r.t. (u_left, u_right, v).
    Eigen::Matrix3d J;
    J << b / d - xl * b / d2, xl * b / d2, 0.0,  //
        -yv * b / d2, yv * b / d2, b / d,        //
        -f * b / d2, f * b / d2, 0.0;
    const double sl = camera_.centroid_sigma_px + kCentroidSigmaPerRadius * left.radius;
    const double sr = camera_.centroid_sigma_px + kCentroidSigmaPerRadius * right.radius;
    const Eigen::Vector3d variances(sl * sl, sr * sr, 0.25 * (sl * sl + sr * sr));  // v is the mean of two rows
    const Eigen::Matrix3d rectified = J * variances.asDiagonal() * J.transpose();
    return rect_.R1.transpose() * rectified * rect_.R1;
}

bool BallDetector::fits(const StereoFrameView& frame) const {
    return ready_ && frame.data != nullptr && known_pixel_format(static_cast<std::uint32_t>(frame.format)) &&
           frame.width == 2 * cal_.width && frame.height == cal_.height &&
           frame.stride >= frame.width * bytes_per_pixel(frame.format);
}

void BallDetector::find_pairs(double capture_time, bool& saw_depth, bool& saw_bounds) {
    pair_count_ = 0;
    for (int i = 0; i < eyes_[0].candidate_count; ++i) {
        const Candidate& l = eyes_[0].candidates[i];
        for (int j = 0; j < eyes_[1].candidate_count; ++j) {
            const Candidate& r = eyes_[1].candidates[j];
            const double row_error = std::fabs(l.rectified.y() - r.rectified.y());
            if (row_error > camera_.epipolar_tolerance_px + 0.1 * (l.radius + r.radius)) continue;
            const double disparity = (l.rectified.x() - rect_.cx_left) - (r.rectified.x() - rect_.cx_right);
            if (disparity <= 0.5) continue;
            if (l.count > kMaxCountRatio * r.count || r.count > kMaxCountRatio * l.count) continue;
            const Eigen::Vector3d in_camera = triangulate_rectified(rect_, l.rectified, r.rectified);
            const double depth = in_camera.z();
            const double expected = rect_.f * ball_radius_ / depth;
            const double measured = 0.5 * (l.radius + r.radius);
            if (measured < kMinRadiusRatio * expected - kRadiusSlack ||
                measured > kMaxRadiusRatio * expected + kRadiusSlack) {
                continue;
            }
            if (depth < camera_.depth_min || depth > camera_.depth_max) {
                saw_depth = true;
                continue;
            }
            const Eigen::Vector3d in_base = T_base_camera_ * in_camera;
            if ((in_base.array() < camera_.bounds_min.array()).any() ||
                (in_base.array() > camera_.bounds_max.array()).any()) {
                saw_bounds = true;
                continue;
            }
            if (is_static(l.rectified, disparity, capture_time)) continue;
            pairs_[pair_count_++] = Pair{i, j, row_error + std::fabs(measured - expected), in_camera, in_base};
        }
    }
}

void BallDetector::describe(const Pair& pair, BallDetection& out) const {
    const Candidate& l = eyes_[0].candidates[pair.left];
    const Candidate& r = eyes_[1].candidates[pair.right];
    const Eigen::Matrix3d R_base_camera = T_base_camera_.linear();
    out.position_camera = pair.camera;
    out.position_base = pair.base;
    out.covariance_base = R_base_camera * covariance_camera(l, r) * R_base_camera.transpose();
    out.pixel_radius = 0.5 * (l.radius + r.radius);
    out.centroid_left = l.centroid;
    out.centroid_right = r.centroid;
    out.disparity = (l.rectified.x() - rect_.cx_left) - (r.rectified.x() - rect_.cx_right);
    out.pixel_count_left = l.count;
    out.pixel_count_right = r.count;
    out.candidates_left = eyes_[0].candidate_count;
    out.candidates_right = eyes_[1].candidate_count;
}

BallDetection BallDetector::detect(const StereoFrameView& frame, const Eigen::Vector3d* predicted_base) {
    BallDetection out;
    out.capture_time = frame.capture_time;
    out.frame_sequence = frame.sequence;
    if (!fits(frame)) {
        out.status = DetectionStatus::kWrongFrame;
        return out;
    }
    PixelWindow windows[2] = {{0, 0, cal_.width, cal_.height}, {0, 0, cal_.width, cal_.height}};
    out.full_frame = predicted_base == nullptr || !window_for(*predicted_base, windows[0], windows[1]);
    if (out.full_frame) windows[0] = windows[1] = PixelWindow{0, 0, cal_.width, cal_.height};
    out.window_left = windows[0];
    out.window_right = windows[1];
    scan(frame, 0, windows[0]);
    scan(frame, 1, windows[1]);
    out.candidates_left = eyes_[0].candidate_count;
    out.candidates_right = eyes_[1].candidate_count;
    if (eyes_[0].overflow || eyes_[1].overflow) {
        out.status = DetectionStatus::kClutter;
        return out;
    }
    bool saw_depth = false, saw_bounds = false;
    find_pairs(frame.capture_time, saw_depth, saw_bounds);
    if (pair_count_ == 0) {
        out.status = saw_depth ? DetectionStatus::kOutOfDepth
                               : (saw_bounds ? DetectionStatus::kOutOfBounds : DetectionStatus::kNoBall);
        return out;
    }
    // With a prediction the nearest pair, else the most ball-like.
    auto score = [&](const Pair& p) { return predicted_base != nullptr ? (p.base - *predicted_base).norm() : p.score; };
    int best = 0;
    for (int k = 1; k < pair_count_; ++k) {
        if (score(pairs_[k]) < score(pairs_[best])) best = k;
    }
    bool distinct_second = false;
    for (int k = 0; k < pair_count_; ++k) {
        if ((pairs_[k].base - pairs_[best].base).norm() > kDistinctBalls * ball_radius_) distinct_second = true;
    }
    describe(pairs_[best], out);
    out.status = distinct_second && out.full_frame ? DetectionStatus::kAmbiguous : DetectionStatus::kOk;
    return out;
}

void BallDetector::detect_all(const StereoFrameView& frame, const Eigen::Vector3d* predicted_base,
                              int predicted_count, BallDetections& out) {
    out.capture_time = frame.capture_time;
    out.frame_sequence = frame.sequence;
    out.count = 0;
    out.overflow = 0;
    if (!fits(frame)) {
        out.status = DetectionStatus::kWrongFrame;
        return;
    }
    const PixelWindow whole{0, 0, cal_.width, cal_.height};
    out.full_frame = predicted_count <= 0;
    PixelWindow left, right;
    for (int w = 0; w < predicted_count && !out.full_frame; ++w) {
        out.full_frame = !window_for(predicted_base[w], left, right);
    }
    bool saw_depth = false, saw_bounds = false, clutter = false;
    const int searches = out.full_frame ? 1 : predicted_count;
    for (int w = 0; w < searches; ++w) {
        if (out.full_frame) {
            left = right = whole;
        } else {
            (void)window_for(predicted_base[w], left, right);
        }
        scan(frame, 0, left);
        scan(frame, 1, right);
        if (eyes_[0].overflow || eyes_[1].overflow) {
            clutter = true;
            continue;
        }
        find_pairs(frame.capture_time, saw_depth, saw_bounds);
        bool left_taken[kMaxCandidates] = {};
        bool right_taken[kMaxCandidates] = {};
        for (;;) {
            int best = -1;
            for (int k = 0; k < pair_count_; ++k) {
                const Pair& p = pairs_[k];
                if (left_taken[p.left] || right_taken[p.right]) continue;
                if (best < 0 || p.score < pairs_[best].score) best = k;
            }
            if (best < 0) break;
            const Pair& p = pairs_[best];
            left_taken[p.left] = right_taken[p.right] = true;
            bool known = false;
            for (int b = 0; b < out.count && !known; ++b) {
                known = (out.balls[b].position_base - p.base).norm() <= kDistinctBalls * ball_radius_;
            }
            if (known) continue;
            if (out.count == BallDetections::kMaxBalls) {
                ++out.overflow;
                continue;
            }
            BallDetection& d = out.balls[out.count++];
            d = BallDetection{};
            d.status = DetectionStatus::kOk;
            d.capture_time = frame.capture_time;
            d.frame_sequence = frame.sequence;
            d.full_frame = out.full_frame;
            d.window_left = left;
            d.window_right = right;
            describe(p, d);
        }
    }
    out.status = out.count > 0   ? DetectionStatus::kOk
                 : clutter       ? DetectionStatus::kClutter
                 : saw_depth     ? DetectionStatus::kOutOfDepth
                 : saw_bounds    ? DetectionStatus::kOutOfBounds
                                 : DetectionStatus::kNoBall;
}

}  // namespace parry::detect
