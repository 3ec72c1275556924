#pragma once
// Finds the ball in a stereo frame: a hand-written HSV test straight from YUYV or BGR on the
// pixels of a search window only (a window around the predicted position, the full image on
// acquisition), run-length connected components, size and shape checks per eye, then every
// left/right blob pair is checked for epipolar agreement, size agreement and a pixel radius
// that fits its triangulated depth; the pair's rectified centroids are triangulated (sparse:
// one point, no depth map), and depth band and bounds box (base frame) are enforced.
//
//   BallDetector detector;                       // ~20 MB of buffers for 1280x720, at init
//   if (!detector.init(cell.camera, calibration, cell.ball_radius, error)) ...
//   BallDetection d = detector.detect(frame, nullptr);          // acquisition: full frame
//   BallDetection d = detector.detect(frame, &predicted_base);  // tracking: windows only
//   detector.detect_all(frame, predicted, n, all);              // every ball: n windows, or n = 0 the full frame
//
// Every ball (detect_all): the consistent pairs are taken most ball-like first (row error plus
// radius mismatch, px), each blob of either eye in one pair at most, so a blob never pairs with
// the other eye's image of another ball once its own pair is taken; a ball that overlapping
// windows find twice (within kDistinctBalls radii) is reported once.
//
// Static clutter: a consistent pair that stays at the same rectified position (0.3 px, and its
// disparity within 0.2 px) over at least 0.1 s of capture time is a ball-coloured object of the
// scene, not a flying ball, and is ignored from then on (kMaxStatic of them are remembered).
// A ball coming straight at the camera still changes its disparity faster than that.
//
// detect() allocates nothing and does no I/O.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>

#include "detect/ball_detection.hpp"
#include "parry/camera_frame.hpp"
#include "parry/cell_config.hpp"
#include "parry/error_text.hpp"
#include "parry/stereo_calibration.hpp"

namespace parry::detect {

// The HSV band on OpenCV's scales (H 0..180, S and V 0..255), tested without a conversion table.
struct HsvBand {
    float h_lower = 0.0f;
    float h_upper = 180.0f;
    float s_lower = 0.0f;
    float s_upper = 255.0f;
    int v_lower = 0;
    int v_upper = 255;
    int min_delta = 0;  // max - min of R, G, B that any in-band pixel has: S >= s_lower, V >= v_lower

    [[nodiscard]] static HsvBand from_config(const CameraConfig& camera);

    // BT.601 video-range YUYV: the chroma terms a pixel pair shares (fixed point, x256).
    struct Chroma {
        int red;
        int green;
        int blue;
    };
    [[nodiscard]] static Chroma chroma(int u, int v) {
        const int d = u - 128;
        const int e = v - 128;
        return {409 * e + 128, -100 * d - 208 * e + 128, 516 * d + 128};
    }
    // False only if no luma can put a pixel of this chroma in the band: clamping and rounding
    // never widen the spread of R, G, B beyond the chroma's own (+1 for the rounding), so a
    // grey pixel pair is rejected without converting it.
    [[nodiscard]] bool may_match(const Chroma& c) const {
        const int hi = c.red > c.green ? (c.red > c.blue ? c.red : c.blue) : (c.green > c.blue ? c.green : c.blue);
        const int lo = c.red < c.green ? (c.red < c.blue ? c.red : c.blue) : (c.green < c.blue ? c.green : c.blue);
        return ((hi - lo) >> 8) + 1 >= min_delta;
    }
    [[nodiscard]] bool contains(int r, int g, int b) const {
        const int hi = r > g ? (r > b ? r : b) : (g > b ? g : b);
        if (hi < v_lower || hi > v_upper) return false;
        const int lo = r < g ? (r < b ? r : b) : (g < b ? g : b);
        const auto delta = static_cast<float>(hi - lo);
        const auto v = static_cast<float>(hi);
        if (255.0f * delta < s_lower * v || 255.0f * delta > s_upper * v) return false;
        float h = 0.0f;
        if (delta > 0.0f) {
            if (hi == r) {
                h = 30.0f * static_cast<float>(g - b) / delta;
                if (h < 0.0f) h += 180.0f;
            } else if (hi == g) {
                h = 60.0f + 30.0f * static_cast<float>(b - r) / delta;
            } else {
                h = 120.0f + 30.0f * static_cast<float>(r - g) / delta;
            }
        }
        return h_lower <= h_upper ? (h >= h_lower && h <= h_upper) : (h >= h_lower || h <= h_upper);
    }
};

class BallDetector {
public:
    static constexpr int kMaxRuns = 65536;     // per eye and frame
    static constexpr int kMaxCandidates = 32;  // per eye, after the size and shape checks
    static constexpr int kMaxStatic = 16;      // remembered positions of consistent pairs

    BallDetector() = default;
    BallDetector(const BallDetector&) = delete;
    BallDetector& operator=(const BallDetector&) = delete;

    // Takes the thresholds and geometry, allocates the buffers. False with `error` set when the
    // calibration does not fit the configured image.
    [[nodiscard]] bool init(const CameraConfig& camera, const StereoCalibration& calibration, double ball_radius,
                            ErrorText& error);

    // `predicted_base`: where the ball is expected at the frame's capture time (base frame), or
    // nullptr to search the whole image.
    [[nodiscard]] BallDetection detect(const StereoFrameView& frame, const Eigen::Vector3d* predicted_base);
    // Every ball: in the windows around the `predicted_count` positions (base frame, at the
    // frame's capture time), or in the full image when there are none or one has no window.
    void detect_all(const StereoFrameView& frame, const Eigen::Vector3d* predicted_base, int predicted_count,
                    BallDetections& out);

    // Whether the whole ball at `base` (base frame) would be in both images and the depth range.
    [[nodiscard]] bool sees(const Eigen::Vector3d& base) const {
        return ball_in_view(cal_, camera_, ball_radius_, T_base_camera_.inverse() * base);
    }
    [[nodiscard]] const Rectification& rectification() const { return rect_; }
    [[nodiscard]] const StereoCalibration& calibration() const { return cal_; }

    struct Blob {
        double count = 0.0;
        double sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
        int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive bounding box
    };
    struct Candidate {
        Eigen::Vector2d centroid;  // raw pixel, eye-local
        Eigen::Vector2d rectified;
        double radius = 0.0;  // px, sqrt(count / pi)
        int count = 0;
    };

private:
    struct Run {
        int y = 0;
        int x0 = 0;
        int x1 = 0;  // inclusive
        int parent = 0;
    };
    // A left/right candidate pair that passed every check of a ball.
    struct Pair {
        int left = 0;
        int right = 0;
        double score = 0.0;  // px: row error plus radius mismatch, the smaller the more ball-like
        Eigen::Vector3d camera = Eigen::Vector3d::Zero();
        Eigen::Vector3d base = Eigen::Vector3d::Zero();
    };
    static constexpr int kMaxPairs = kMaxCandidates * kMaxCandidates;
    struct Eye {
        std::unique_ptr<Run[]> runs;
        std::unique_ptr<Blob[]> blobs;  // indexed by a component's root run
        int run_count = 0;
        bool overflow = false;
        Candidate candidates[kMaxCandidates];
        int candidate_count = 0;
    };

    [[nodiscard]] bool window_for(const Eigen::Vector3d& predicted_base, PixelWindow& left, PixelWindow& right) const;
    void scan(const StereoFrameView& frame, int eye_index, const PixelWindow& window);
    template <PixelFormat kFormat>
    void scan_rows(const StereoFrameView& frame, int column_offset, const PixelWindow& window, Eye& eye);
    void add_run(Eye& eye, int y, int x0, int x1, int& previous_begin, int previous_end);
    void collect(Eye& eye, int eye_index, const PixelWindow& window);
    [[nodiscard]] bool fits(const StereoFrameView& frame) const;
    // Both eyes' candidates of the last scan, paired into pairs_ (pair_count_ of them); `saw_*`:
    // some pair failed only the depth band / the bounds box.
    void find_pairs(double capture_time, bool& saw_depth, bool& saw_bounds);
    void describe(const Pair& pair, BallDetection& out) const;
    [[nodiscard]] Eigen::Matrix3d covariance_camera(const Candidate& left, const Candidate& right) const;
    // Records a consistent pair; true if it has sat still long enough to be scene clutter.
    [[nodiscard]] bool is_static(const Eigen::Vector2d& rectified_left, double disparity, double capture_time);

    struct Sighting {
        Eigen::Vector2d rectified_left = Eigen::Vector2d::Zero();
        double disparity = 0.0;
        double first_seen = 0.0;
        double last_seen = 0.0;
        bool used = false;
    };
    Sighting sightings_[kMaxStatic];

    CameraConfig camera_;
    StereoCalibration cal_;
    Rectification rect_;
    HsvBand band_;
    Eigen::Isometry3d T_base_camera_ = Eigen::Isometry3d::Identity();
    double ball_radius_ = 0.0;
    Eye eyes_[2];
    std::unique_ptr<Pair[]> pairs_;
    int pair_count_ = 0;
    bool ready_ = false;
};

}  // namespace parry::detect
