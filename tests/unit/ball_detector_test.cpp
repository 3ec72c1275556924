// The ball detector on frames of the simulated camera with known ball positions: accuracy and
// its covariance, motion blur, clutter of the ball's colour, no ball, two balls, wrong frames,
// YUYV, the HSV test against OpenCV, the tracking window, and no allocation per frame.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

#include "daemon/alloc_guard.hpp"
#include "../support/sim_camera_fixture.hpp"

namespace parry {
namespace {

using detect::BallDetection;
using detect::DetectionStatus;
using testing::SimCamera;
}  // namespace
namespace detect {
void PrintTo(DetectionStatus s, std::ostream* os) { *os << detection_status_name(s); }
}  // namespace detect
namespace {

struct Accuracy {
    int frames = 0;
    int found = 0;
    int wrong = 0;            // found, but farther than 5 sigma + 1 cm from the truth
    double worst_sigmas = 0;  // Mahalanobis distance of the error under the reported covariance
    double max_error = 0;     // m
};

// Still balls at random visible spots and depths; full-frame detection.
Accuracy measure(SimCamera& sim, std::uint64_t seed, double depth_lo, double depth_hi, int frames) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Accuracy a;
    sim::StereoImage image;
    for (int i = 0; i < frames; ++i) {
        const double depth = depth_lo + (depth_hi - depth_lo) * u(rng);
        const Eigen::Vector3d truth = sim.camera_to_base(sim.random_visible(rng, depth, 20.0));
        const sim::BallPath ball = sim.still_ball(truth);
        sim.camera->render({&ball, 1}, 0.01 * i, image);
        const BallDetection d = sim.detector->detect(image.view(), nullptr);
        ++a.frames;
        if (d.status != DetectionStatus::kOk) continue;
        ++a.found;
        const Eigen::Vector3d e = d.position_base - truth;
        const double sigmas = std::sqrt(e.dot(d.covariance_base.inverse() * e));
        a.max_error = std::max(a.max_error, e.norm());
        a.worst_sigmas = std::max(a.worst_sigmas, sigmas);
        if (e.norm() > 5.0 * std::sqrt(d.covariance_base.trace()) + 0.01) ++a.wrong;
    }
    return a;
}

TEST(BallDetector, FindsStillBallsAccuratelyAtBothZedResolutions) {
    struct Mode {
        int width, height;
        double depth_hi;
    };
    for (const Mode mode : {Mode{672, 376, 8.0}, Mode{1280, 720, 12.0}}) {
        SCOPED_TRACE(mode.width);
        SimCamera sim;
        ASSERT_TRUE(sim.make(11, mode.width, mode.height)) << sim.error;
        const Accuracy a = measure(sim, 5, 0.8, mode.depth_hi, 60);
        std::printf("%dx%d per eye, depth 0.8-%.0f m: found %d/%d, max error %.4f m, worst %.2f sigma, %d wrong\n",
                    mode.width, mode.height, mode.depth_hi, a.found, a.frames, a.max_error, a.worst_sigmas, a.wrong);
        EXPECT_GE(a.found, a.frames * 9 / 10);  // a distractor may overlap the ball now and then
        EXPECT_EQ(a.wrong, 0);
    }
}

TEST(BallDetector, NearBallIsAccurateToCentimetres) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(3, 1280, 720, 0)) << sim.error;
    const Accuracy a = measure(sim, 9, 1.0, 2.0, 30);
    std::printf("1280x720, 1-2 m, no distractors: found %d/%d, max error %.4f m\n", a.found, a.frames, a.max_error);
    EXPECT_EQ(a.found, a.frames);
    EXPECT_LT(a.max_error, 0.03);  // the depth's 1-sigma at 2 m is 0.027 m with 0.3 px centroid noise
}

TEST(BallDetector, MovingBallIsSeenAtMidExposure) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(4, 1280, 720, 0)) << sim.error;
    sim.cell.camera.exposure = 0.004;
    ASSERT_TRUE(sim.make(4, 1280, 720, 0));
    // 15 m/s across the view at 3 m: 6 cm of blur during the exposure.
    const Eigen::Vector3d start = sim.camera_to_base(Eigen::Vector3d(-0.6, 0.1, 3.0));
    const Eigen::Vector3d velocity = sim.cell.camera.T_base_camera().linear() * Eigen::Vector3d(15.0, 0.0, -2.0);
    const Eigen::Vector3d start_world = sim.base_to_world(start);
    const Eigen::Vector3d velocity_world = sim.cell.robot.T_world_base().linear() * velocity;
    const sim::BallPath ball = [&](double t) -> std::optional<Eigen::Vector3d> {
        return start_world + velocity_world * t;
    };
    sim::StereoImage image;
    double worst = 0.0;
    for (int k = 0; k < 5; ++k) {
        const double t = 0.01 + 0.015 * k;
        sim.camera->render({&ball, 1}, t, image);
        const BallDetection d = sim.detector->detect(image.view(), nullptr);
        ASSERT_EQ(d.status, DetectionStatus::kOk) << "frame " << k;
        EXPECT_EQ(d.capture_time, t);
        worst = std::max(worst, (d.position_base - (start + velocity * t)).norm());
    }
    std::printf("15 m/s at 3 m, 4 ms exposure: worst error %.4f m\n", worst);
    EXPECT_LT(worst, 0.02);
}

TEST(BallDetector, IgnoresClutterOfTheBallsColour) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(21, 672, 376, 24)) << sim.error;
    const Accuracy a = measure(sim, 7, 1.0, 6.0, 60);
    std::printf("24 distractors per eye: found %d/%d, %d wrong\n", a.found, a.frames, a.wrong);
    EXPECT_GE(a.found, a.frames * 3 / 4);
    EXPECT_EQ(a.wrong, 0);
    // And with no ball at all, clutter alone is never taken for one.
    sim::StereoImage image;
    for (std::uint64_t seed = 30; seed < 40; ++seed) {
        SimCamera empty;
        ASSERT_TRUE(empty.make(seed, 672, 376, 24)) << empty.error;
        empty.camera->render({}, 0.0, image);
        const BallDetection d = empty.detector->detect(image.view(), nullptr);
        EXPECT_EQ(d.status, DetectionStatus::kNoBall) << "seed " << seed << " found " << d.position_base.transpose();
    }
}

TEST(BallDetector, TwoBallsAreAmbiguousUntilAPredictionPicksOne) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(5, 1280, 720, 0)) << sim.error;
    const Eigen::Vector3d a = sim.camera_to_base(Eigen::Vector3d(-0.5, 0.0, 4.0));
    const Eigen::Vector3d b = sim.camera_to_base(Eigen::Vector3d(0.6, 0.2, 6.0));
    const sim::BallPath balls[] = {sim.still_ball(a), sim.still_ball(b)};
    sim::StereoImage image;
    sim.camera->render(balls, 0.0, image);
    const BallDetection full = sim.detector->detect(image.view(), nullptr);
    EXPECT_EQ(full.status, DetectionStatus::kAmbiguous);
    for (const Eigen::Vector3d& truth : {a, b}) {
        const Eigen::Vector3d guess = truth + Eigen::Vector3d(0.05, -0.05, 0.05);
        const BallDetection d = sim.detector->detect(image.view(), &guess);
        ASSERT_EQ(d.status, DetectionStatus::kOk);
        EXPECT_FALSE(d.full_frame);
        EXPECT_LT((d.position_base - truth).norm(), 0.05);
    }
}

TEST(BallDetector, TrackingWindowGivesTheFullFrameAnswer) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(6, 1280, 720)) << sim.error;
    std::mt19937_64 rng(2);
    sim::StereoImage image;
    int compared = 0;
    for (int i = 0; i < 20; ++i) {
        const Eigen::Vector3d truth = sim.camera_to_base(sim.random_visible(rng, 2.0 + 0.3 * i, 40.0));
        const sim::BallPath ball = sim.still_ball(truth);
        sim.camera->render({&ball, 1}, 0.0, image);
        const BallDetection full = sim.detector->detect(image.view(), nullptr);
        const Eigen::Vector3d predicted = truth + Eigen::Vector3d(0.03, 0.03, -0.03);
        const BallDetection windowed = sim.detector->detect(image.view(), &predicted);
        if (full.status != DetectionStatus::kOk) continue;
        ++compared;
        ASSERT_EQ(windowed.status, DetectionStatus::kOk);
        EXPECT_FALSE(windowed.full_frame);
        EXPECT_LT(windowed.window_left.x1 - windowed.window_left.x0, 400);
        EXPECT_LT((windowed.position_base - full.position_base).norm(), 1e-9);
    }
    EXPECT_GE(compared, 15);
    // A prediction far from the ball finds nothing in its window.
    const Eigen::Vector3d truth = sim.camera_to_base(Eigen::Vector3d(0.0, 0.0, 3.0));
    const sim::BallPath ball = sim.still_ball(truth);
    sim.camera->render({&ball, 1}, 0.0, image);
    const Eigen::Vector3d elsewhere = sim.camera_to_base(Eigen::Vector3d(1.5, 0.5, 3.0));
    EXPECT_EQ(sim.detector->detect(image.view(), &elsewhere).status, DetectionStatus::kNoBall);
}

// Every ball of a frame: balls at random spots and depths, the board's distractors on.
TEST(BallDetector, DetectAllFindsEveryBallOnceInTheFullFrameAndInTheirWindows) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(8, 1280, 720)) << sim.error;
    std::mt19937_64 rng(31);
    sim::StereoImage image;
    detect::BallDetections all;
    int frames = 0, exact = 0;
    for (int i = 0; i < 20; ++i) {
        const int n = 1 + i % 3;
        std::vector<Eigen::Vector3d> truth;
        std::vector<sim::BallPath> balls;
        while (static_cast<int>(truth.size()) < n) {
            const Eigen::Vector3d p = sim.camera_to_base(sim.random_visible(rng, 2.0 + 4.0 * (i % 7) / 7.0, 40.0));
            bool apart = true;  // balls that overlap in an image are one blob
            for (const Eigen::Vector3d& q : truth) apart = apart && (p - q).norm() > 0.5;
            if (!apart) continue;
            truth.push_back(p);
            balls.push_back(sim.still_ball(p));
        }
        sim.camera->render(balls, 0.01 * i, image);
        for (const bool windowed : {false, true}) {
            sim.detector->detect_all(image.view(), truth.data(), windowed ? n : 0, all);
            ++frames;
            ASSERT_EQ(all.full_frame, !windowed);
            // Each truth matched by one detection within 5 cm; nothing else reported.
            int matched = 0;
            for (const Eigen::Vector3d& p : truth) {
                int near = 0;
                for (int k = 0; k < all.count; ++k) near += (all.balls[k].position_base - p).norm() < 0.05 ? 1 : 0;
                EXPECT_LE(near, 1) << "a ball reported twice";
                matched += near;
            }
            exact += matched == n && all.count == n ? 1 : 0;
            EXPECT_EQ(all.overflow, 0);
            for (int k = 0; k < all.count; ++k) EXPECT_EQ(all.balls[k].status, DetectionStatus::kOk);
        }
    }
    EXPECT_GE(exact, frames * 9 / 10) << exact << " of " << frames << " frames gave exactly their balls";
}

TEST(BallDetector, DetectAllCountsTheBallsBeyondItsCapacity) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(9, 1280, 720, 0)) << sim.error;
    std::vector<sim::BallPath> balls;
    const int n = detect::BallDetections::kMaxBalls + 3;
    for (int k = 0; k < n; ++k) {  // a row of balls 3 m off, 25 cm apart
        balls.push_back(sim.still_ball(sim.camera_to_base(Eigen::Vector3d(-1.25 + 0.25 * k, 0.0, 3.0))));
    }
    sim::StereoImage image;
    sim.camera->render(balls, 0.0, image);
    detect::BallDetections all;
    sim.detector->detect_all(image.view(), nullptr, 0, all);
    EXPECT_EQ(all.status, DetectionStatus::kOk);
    EXPECT_EQ(all.count, detect::BallDetections::kMaxBalls);
    EXPECT_EQ(all.overflow, n - detect::BallDetections::kMaxBalls);
}

TEST(BallDetector, RejectsDepthsAndPlacesOutsideTheConfiguredBands) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(8, 1280, 720, 0)) << sim.error;
    sim.cell.camera.depth_max = 3.0;
    sim.cell.camera.bounds_max.z() = 0.8;  // base frame; the camera sits at z = 0.3
    ErrorText e;
    ASSERT_TRUE(sim.detector->init(sim.cell.camera, sim.camera->calibration(), sim.cell.ball_radius, e));
    sim::StereoImage image;
    const sim::BallPath far = sim.still_ball(sim.camera_to_base(Eigen::Vector3d(0.0, 0.0, 4.0)));
    sim.camera->render({&far, 1}, 0.0, image);
    EXPECT_EQ(sim.detector->detect(image.view(), nullptr).status, DetectionStatus::kOutOfDepth);
    const sim::BallPath high = sim.still_ball(sim.camera_to_base(Eigen::Vector3d(0.0, -0.8, 2.0)));  // 1.1 m up
    sim.camera->render({&high, 1}, 0.0, image);
    EXPECT_EQ(sim.detector->detect(image.view(), nullptr).status, DetectionStatus::kOutOfBounds);
    const sim::BallPath fine = sim.still_ball(sim.camera_to_base(Eigen::Vector3d(0.0, 0.0, 2.0)));
    sim.camera->render({&fine, 1}, 0.0, image);
    EXPECT_EQ(sim.detector->detect(image.view(), nullptr).status, DetectionStatus::kOk);
}

TEST(BallDetector, WrongFramesAreRefused) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(9, 672, 376, 0)) << sim.error;
    sim::StereoImage image;
    const sim::BallPath ball = sim.still_ball(sim.camera_to_base(Eigen::Vector3d(0.0, 0.0, 2.0)));
    sim.camera->render({&ball, 1}, 0.0, image);
    ASSERT_EQ(sim.detector->detect(image.view(), nullptr).status, DetectionStatus::kOk);
    StereoFrameView v = image.view();
    v.width -= 2;
    EXPECT_EQ(sim.detector->detect(v, nullptr).status, DetectionStatus::kWrongFrame);
    v = image.view();
    v.height = 720;
    EXPECT_EQ(sim.detector->detect(v, nullptr).status, DetectionStatus::kWrongFrame);
    v = image.view();
    v.stride = v.width;  // too short for BGR
    EXPECT_EQ(sim.detector->detect(v, nullptr).status, DetectionStatus::kWrongFrame);
    v = image.view();
    v.data = nullptr;
    EXPECT_EQ(sim.detector->detect(v, nullptr).status, DetectionStatus::kWrongFrame);
    v = image.view();
    v.format = static_cast<PixelFormat>(7);
    EXPECT_EQ(sim.detector->detect(v, nullptr).status, DetectionStatus::kWrongFrame);
}

TEST(BallDetector, YuyvFramesGiveTheSameBall) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(10, 1280, 720)) << sim.error;
    const Eigen::Vector3d truth = sim.camera_to_base(Eigen::Vector3d(0.3, -0.1, 3.5));
    const sim::BallPath ball = sim.still_ball(truth);
    sim::StereoImage image;
    sim.camera->render({&ball, 1}, 0.0, image);
    std::vector<std::uint8_t> yuyv;
    sim::bgr_to_yuyv(image, yuyv);
    // OpenCV decodes our YUYV back to (nearly) the BGR we encoded: the encoding is standard.
    const cv::Mat packed(image.height, image.width, CV_8UC2, yuyv.data());
    cv::Mat decoded;
    cv::cvtColor(packed, decoded, cv::COLOR_YUV2BGR_YUYV);
    const cv::Mat original(image.height, image.width, CV_8UC3, image.bgr.data());
    cv::Mat difference;
    cv::absdiff(decoded, original, difference);
    EXPECT_LT(cv::mean(difference)[1], 3.0);  // green is least hurt by chroma subsampling
    const StereoFrameView view{yuyv.data(), image.width, image.height, 2 * image.width, PixelFormat::kYuyv, 0.0, 1};
    const BallDetection from_yuyv = sim.detector->detect(view, nullptr);
    const BallDetection from_bgr = sim.detector->detect(image.view(), nullptr);
    ASSERT_EQ(from_yuyv.status, DetectionStatus::kOk);
    ASSERT_EQ(from_bgr.status, DetectionStatus::kOk);
    EXPECT_LT((from_yuyv.position_base - truth).norm(), 0.05);
    EXPECT_LT((from_yuyv.position_base - from_bgr.position_base).norm(), 0.05);
}

TEST(HsvBand, AgreesWithOpenCvAwayFromTheThresholds) {
    CameraConfig camera;
    camera.hsv_lower[0] = 10.0;
    camera.hsv_upper[0] = 30.0;
    camera.hsv_lower[1] = 100.0;
    camera.hsv_upper[1] = 240.0;
    camera.hsv_lower[2] = 60.0;
    camera.hsv_upper[2] = 250.0;
    const detect::HsvBand band = detect::HsvBand::from_config(camera);
    std::mt19937_64 rng(1);
    cv::Mat bgr(1, 200000, CV_8UC3);
    cv::randu(bgr, 0, 256);
    cv::Mat hsv, mask;
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
    cv::inRange(hsv, cv::Scalar(10, 100, 60), cv::Scalar(30, 240, 250), mask);
    int inside = 0, disagreements = 0;
    for (int i = 0; i < bgr.cols; ++i) {
        const cv::Vec3b p = bgr.at<cv::Vec3b>(0, i);
        const bool ours = band.contains(p[2], p[1], p[0]);
        const bool theirs = mask.at<std::uint8_t>(0, i) != 0;
        inside += theirs ? 1 : 0;
        if (ours == theirs) continue;
        // OpenCV rounds H and S to integers; only pixels within that rounding of a threshold differ.
        const cv::Vec3b q = hsv.at<cv::Vec3b>(0, i);
        const bool near = std::abs(q[0] - 10) <= 1 || std::abs(q[0] - 30) <= 1 || std::abs(q[1] - 100) <= 1 ||
                          std::abs(q[1] - 240) <= 1;
        if (!near) ++disagreements;
    }
    EXPECT_GT(inside, 1000);
    EXPECT_EQ(disagreements, 0);
}

TEST(HsvBand, TheYuyvChromaShortcutNeverDropsAnInBandPixel) {
    // Brute force over every chroma pair and luma: whenever a pixel converts into the band,
    // may_match() must have let its chroma through; and the shortcut does reject the greys.
    const CameraConfig camera;
    const detect::HsvBand band = detect::HsvBand::from_config(camera);
    int rejected = 0, checked = 0;
    for (int u = 0; u < 256; ++u) {
        for (int v = 0; v < 256; ++v) {
            const detect::HsvBand::Chroma c = detect::HsvBand::chroma(u, v);
            const bool may = band.may_match(c);
            rejected += may ? 0 : 1;
            if (may) continue;
            for (int y = 0; y < 256; ++y) {
                const int l = 298 * (y - 16);
                const auto to8 = [](int x) { return std::clamp(x >> 8, 0, 255); };
                ++checked;
                ASSERT_FALSE(band.contains(to8(l + c.red), to8(l + c.green), to8(l + c.blue)))
                    << "y " << y << " u " << u << " v " << v;
            }
        }
    }
    EXPECT_EQ(checked, rejected * 256);
    // Near-grey chroma (what most of a scene is) never reaches the conversion.
    for (int u = 120; u <= 136; ++u) {
        for (int v = 120; v <= 136; ++v) EXPECT_FALSE(band.may_match(detect::HsvBand::chroma(u, v))) << u << " " << v;
    }
}

TEST(BallDetector, DetectAllocatesNothing) {
    SimCamera sim;
    ASSERT_TRUE(sim.make(12, 1280, 720)) << sim.error;
    sim::StereoImage image;
    const Eigen::Vector3d truth = sim.camera_to_base(Eigen::Vector3d(0.2, 0.1, 2.5));
    const sim::BallPath ball = sim.still_ball(truth);
    sim.camera->render({&ball, 1}, 0.0, image);
    int found = 0;
    detect::BallDetections all;
    std::thread loop([&] {
        daemon::alloc_guard_enter_loop();
        for (int i = 0; i < 5; ++i) {
            found += sim.detector->detect(image.view(), nullptr).status == DetectionStatus::kOk ? 1 : 0;
            found += sim.detector->detect(image.view(), &truth).status == DetectionStatus::kOk ? 1 : 0;
            sim.detector->detect_all(image.view(), &truth, 1, all);
            found += all.count;
            sim.detector->detect_all(image.view(), nullptr, 0, all);
            found += all.count;
        }
    });
    loop.join();
    EXPECT_EQ(found, 20);
    EXPECT_EQ(daemon::alloc_guard_count(), 0u);
    // The guard does count: one allocation on a loop thread shows. Through malloc itself: under
    // AddressSanitizer operator new is the sanitizer's and bypasses the interposed malloc.
    std::thread leak([] {
        daemon::alloc_guard_enter_loop();
        void* (*volatile allocate)(std::size_t) = std::malloc;
        std::free(allocate(16));
    });
    leak.join();
    EXPECT_GE(daemon::alloc_guard_count(), 1u);
}

}  // namespace
}  // namespace parry
