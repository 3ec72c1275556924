// End to end on the simulated cell: `parry-sim camera --record` renders a throw, the replay
// source plays it, the detector tracks the ball (full frame until the first detection, then a
// window around a constant-velocity prediction) and every detection is compared with the
// simulator's ground truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <thread>

#include "camera/replay_source.hpp"
#include "camera/shm_source.hpp"
#include "detect/ball_detector.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/stereo_calibration.hpp"
#include "../repo_file.hpp"
#include "sim/camera_command.hpp"
#include "sim/camera_shm_writer.hpp"
#include "sim/stereo_camera.hpp"

namespace parry {
namespace {

int run_camera_command(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    return sim::camera_command(static_cast<int>(argv.size()), argv.data());
}

struct TempPath {
    std::string path;
    explicit TempPath(const char* name)
        : path((std::filesystem::temp_directory_path() / (std::string("parry-") + std::to_string(::getpid()) + name))
                   .string()) {}
    ~TempPath() {
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
    }
};

TEST(SimCameraReplay, RecordedThrowsAreTrackedWithinTheirCovariance) {
    const std::string cell_path = testing::repo_file("board/sim/cell.toml");
    CellConfig cell;
    ErrorText error;
    ASSERT_EQ(load_cell_config(cell_path.c_str(), cell, error), ConfigStatus::kOk) << error.c_str();
    StereoCalibration calibration;
    ASSERT_EQ(load_stereo_calibration(cell.camera, calibration, error), CalibrationStatus::kOk) << error.c_str();
    detect::BallDetector detector;
    ASSERT_TRUE(detector.init(cell.camera, calibration, cell.ball_radius, error)) << error.c_str();

    int frames = 0, in_view = 0, found = 0, windowed = 0, wrong = 0;
    double worst_sigmas = 0.0, sum_error = 0.0, worst_error = 0.0;
    for (const char* seed : {"3", "4", "5"}) {
        TempPath recording("-throw.rec"), truth_file("-throw.csv");
        ASSERT_EQ(run_camera_command({"camera", "--cell", cell_path, "--record", recording.path, "--truth",
                                      truth_file.path, "--seed", seed}),
                  0);
        std::map<std::uint64_t, Eigen::Vector3d> truth;
        std::ifstream csv(truth_file.path);
        std::string line;
        std::getline(csv, line);
        while (std::getline(csv, line)) {
            std::stringstream s(line);
            std::string field[5];
            for (std::string& f : field) std::getline(s, f, ',');
            truth[std::stoull(field[0])] =
                Eigen::Vector3d(std::stod(field[2]), std::stod(field[3]), std::stod(field[4]));
        }
        camera::ReplaySource source;
        ASSERT_EQ(source.open(recording.path.c_str(), false), camera::CameraStatus::kOk) << source.error().c_str();
        StereoFrameView frame;
        bool tracking = false;
        Eigen::Vector3d last = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
        double last_time = 0.0;
        while (source.next(frame, 1.0) == camera::CameraStatus::kOk) {
            ++frames;
            const Eigen::Vector3d predicted = last + velocity * (frame.capture_time - last_time);
            const detect::BallDetection d = detector.detect(frame, tracking ? &predicted : nullptr);
            const Eigen::Vector3d t = truth.at(frame.sequence);
            const Eigen::Vector3d in_camera = cell.camera.T_base_camera().inverse() * t;
            const bool visible = in_camera.z() > cell.camera.depth_min && in_camera.z() < cell.camera.depth_max;
            in_view += visible ? 1 : 0;
            if (d.status != detect::DetectionStatus::kOk) continue;
            ++found;
            windowed += d.full_frame ? 0 : 1;
            const Eigen::Vector3d e = d.position_base - t;
            const double sigmas = std::sqrt(e.dot(d.covariance_base.inverse() * e));
            worst_sigmas = std::max(worst_sigmas, sigmas);
            worst_error = std::max(worst_error, e.norm());
            sum_error += e.norm();
            if (sigmas > 6.0) {
                ++wrong;
                std::printf(
                    "seed %s frame %llu: error %.3f m (%.1f sigma) at depth %.2f m, radius %.1f px, centroid "
                    "%.1f %.1f, counts %d %d\n",
                    seed, static_cast<unsigned long long>(frame.sequence), e.norm(), sigmas, in_camera.z(),
                    d.pixel_radius, d.centroid_left.x(), d.centroid_left.y(), d.pixel_count_left, d.pixel_count_right);
            }
            if (tracking) velocity = (d.position_base - last) / (frame.capture_time - last_time);
            tracking = true;
            last = d.position_base;
            last_time = frame.capture_time;
        }
    }
    std::printf(
        "3 throws, %d frames, %d with the ball in the depth band: %d detected (%d in a window), mean error "
        "%.3f m, worst %.3f m, worst %.2f sigma\n",
        frames, in_view, found, windowed, sum_error / found, worst_error, worst_sigmas);
    EXPECT_GE(found, in_view * 8 / 10);
    EXPECT_GE(windowed, found / 2);
    EXPECT_EQ(wrong, 0);
}

TEST(SimCameraShm, LockStepSimulatorAndDetectorSeeEveryFrame) {
    // What parry-sim and parryd do together: the simulator renders into the shared memory and
    // waits for the acknowledgement; the reader detects and acknowledges.
    CellConfig cell;
    ErrorText error;
    ASSERT_EQ(load_cell_config(testing::repo_file("board/sim/cell.toml").c_str(), cell, error), ConfigStatus::kOk);
    std::snprintf(cell.camera.shm_name, sizeof cell.camera.shm_name, "/parry-test-e2e-%d",
                  static_cast<int>(::getpid()));
    std::string why;
    auto camera = sim::StereoCamera::create(cell, 5, why);
    ASSERT_TRUE(camera) << why;
    auto writer = sim::CameraShmWriter::create(cell.camera.shm_name, 2 * cell.camera.width, cell.camera.height,
                                               PixelFormat::kBgr24, 3, why);
    ASSERT_TRUE(writer) << why;
    camera::ShmSource source;
    ASSERT_EQ(source.open(cell.camera.shm_name), camera::CameraStatus::kOk) << source.error().c_str();
    detect::BallDetector detector;
    ASSERT_TRUE(detector.init(cell.camera, camera->calibration(), cell.ball_radius, error)) << error.c_str();
    // A ball crossing the view 3 m in front of the camera at 5 m/s.
    const Eigen::Isometry3d T_world_camera = camera->T_world_camera();
    const sim::BallPath ball = [&](double t) -> std::optional<Eigen::Vector3d> {
        return T_world_camera * Eigen::Vector3d(-0.5 + 5.0 * t, 0.1, 3.0);
    };
    constexpr int kFrames = 20;
    std::vector<detect::BallDetection> seen;
    std::thread reader([&] {
        StereoFrameView frame;
        while (static_cast<int>(seen.size()) < kFrames && source.next(frame, 5.0) == camera::CameraStatus::kOk) {
            seen.push_back(detector.detect(frame, nullptr));
            EXPECT_TRUE(source.intact(frame));
            source.done(frame);
        }
    });
    for (int k = 0; k < kFrames; ++k) {
        const std::uint64_t n = camera->render_to(*writer, {&ball, 1}, 0.01 * k);
        ASSERT_EQ(n, static_cast<std::uint64_t>(k + 1));
        ASSERT_TRUE(writer->wait_acknowledged(n, 5.0));
    }
    reader.join();
    ASSERT_EQ(static_cast<int>(seen.size()), kFrames);
    int found = 0;
    for (int k = 0; k < kFrames; ++k) {
        EXPECT_EQ(seen[static_cast<std::size_t>(k)].frame_sequence, static_cast<std::uint64_t>(k + 1));
        EXPECT_EQ(seen[static_cast<std::size_t>(k)].capture_time, 0.01 * k);
        if (seen[static_cast<std::size_t>(k)].status != detect::DetectionStatus::kOk) continue;
        ++found;
        const Eigen::Vector3d truth = cell.robot.T_world_base().inverse() * *ball(0.01 * k);
        EXPECT_LT((seen[static_cast<std::size_t>(k)].position_base - truth).norm(), 0.15) << "frame " << k;
    }
    EXPECT_GE(found, kFrames - 2);
}

TEST(SimCameraCommand, BadArgumentsAreRefused) {
    EXPECT_EQ(run_camera_command({"camera"}), 2);              // neither --record nor --shm
    EXPECT_EQ(run_camera_command({"camera", "--record"}), 2);  // no value
    EXPECT_EQ(run_camera_command({"camera", "--frames", "0", "--shm"}), 2);
    EXPECT_EQ(run_camera_command({"camera", "--cell", "/nonexistent/cell.toml", "--record", "/tmp/x.rec"}), 1);
    EXPECT_EQ(run_camera_command({"camera", "--cell", testing::repo_file("board/sim/cell.toml"), "--record",
                                  "/nonexistent/dir/x.rec"}),
              1);
}

}  // namespace
}  // namespace parry
