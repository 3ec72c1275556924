// Ball detection per stereo pair on simulated frames (a ball at 4 m, the board's 6 ball-coloured
// distractors per eye, sensor noise): at the ZED 2i's 2x1280x720 and 2x672x376, with the tracking
// window around a prediction and on acquisition (the full frame), from BGR (the simulator) and
// YUYV (V4L2). For comparison: OpenCV's full-frame cvtColor + inRange on one eye.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "../support/sim_camera_fixture.hpp"

namespace {

using parry::testing::SimCamera;

struct Scene {
    SimCamera sim;
    parry::sim::StereoImage image;
    std::vector<std::uint8_t> yuyv;
    Eigen::Vector3d ball_base;
};

Scene& scene(int width) {
    static Scene vga, hd;
    Scene& s = width == 1280 ? hd : vga;
    if (!s.sim.camera) {
        if (!s.sim.make(1, width, width == 1280 ? 720 : 376)) std::abort();
        s.ball_base = s.sim.camera_to_base(Eigen::Vector3d(0.3, -0.2, 4.0));
        const parry::sim::BallPath ball = s.sim.still_ball(s.ball_base);
        s.sim.camera->render({&ball, 1}, 0.0, s.image);
        parry::sim::bgr_to_yuyv(s.image, s.yuyv);
    }
    return s;
}

// range(0): eye width; range(1): 1 = windowed, 0 = full frame; range(2): 1 = YUYV, 0 = BGR.
void BM_DetectStereoPair(benchmark::State& state) {
    Scene& s = scene(static_cast<int>(state.range(0)));
    const bool windowed = state.range(1) != 0;
    const bool yuyv = state.range(2) != 0;
    const parry::StereoFrameView frame = yuyv ? parry::StereoFrameView{s.yuyv.data(),
                                                                       s.image.width,
                                                                       s.image.height,
                                                                       2 * s.image.width,
                                                                       parry::PixelFormat::kYuyv,
                                                                       0.0,
                                                                       1}
                                              : s.image.view();
    const Eigen::Vector3d predicted = s.ball_base + Eigen::Vector3d(0.03, -0.02, 0.02);
    int ok = 0;
    parry::detect::BallDetection d;
    for (auto _ : state) {
        d = s.sim.detector->detect(frame, windowed ? &predicted : nullptr);
        ok += d.status == parry::detect::DetectionStatus::kOk ? 1 : 0;
        benchmark::DoNotOptimize(d);
    }
    if (ok != static_cast<int>(state.iterations())) state.SkipWithError("the ball was not found");
    const int area = (d.window_left.x1 - d.window_left.x0) * (d.window_left.y1 - d.window_left.y0) +
                     (d.window_right.x1 - d.window_right.x0) * (d.window_right.y1 - d.window_right.y0);
    state.counters["pixels_searched"] = area;
    state.counters["error_mm"] = 1000.0 * (d.position_base - s.ball_base).norm();
    state.SetLabel(std::string(yuyv ? "YUYV" : "BGR") + (windowed ? ", window" : ", full frame"));
}
BENCHMARK(BM_DetectStereoPair)
    ->ArgsProduct({{1280, 672}, {1, 0}, {0, 1}})
    ->ArgNames({"eye_width", "window", "yuyv"})
    ->Unit(benchmark::kMicrosecond);

// OpenCV's full-frame HSV threshold of ONE eye (the left half), single-threaded and default.
void BM_OpenCvCvtColorInRangeOneEye(benchmark::State& state) {
    Scene& s = scene(static_cast<int>(state.range(0)));
    if (state.range(1) != 0) cv::setNumThreads(1);
    const int eye = s.image.width / 2;
    const cv::Mat whole(s.image.height, s.image.width, CV_8UC3, s.image.bgr.data());
    const cv::Mat left = whole(cv::Rect(0, 0, eye, s.image.height));
    cv::Mat hsv(s.image.height, eye, CV_8UC3), mask(s.image.height, eye, CV_8UC1);
    for (auto _ : state) {
        cv::cvtColor(left, hsv, cv::COLOR_BGR2HSV);
        cv::inRange(hsv, cv::Scalar(5, 140, 90), cv::Scalar(22, 255, 255), mask);
        benchmark::DoNotOptimize(mask.data);
    }
    cv::setNumThreads(-1);
    state.SetLabel(state.range(1) != 0 ? "1 thread" : "default threads");
}
BENCHMARK(BM_OpenCvCvtColorInRangeOneEye)
    ->ArgsProduct({{1280, 672}, {1, 0}})
    ->ArgNames({"eye_width", "single"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
