#include "sim/camera_command.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "parry/cell_config_toml.hpp"
#include "sim/ball_boxes.hpp"
#include "sim/camera_faults.hpp"
#include "sim/camera_recording.hpp"
#include "sim/camera_shm_writer.hpp"
#include "sim/stereo_camera.hpp"

namespace parry::sim {
namespace {

constexpr const char* kUsage =
    "usage: parry-sim camera [--cell FILE] [--record FILE] [--shm] [--lockstep] [--seed S] [--frames N]\n"
    "                        [--truth FILE] [--roi FILE] [--faults LIST] [--delay S]\n"
    "  Renders one simulated throw toward the protected object with the cell's [camera] (from the\n"
    "  launch, at [camera] fps) and writes it\n"
    "    --record FILE  as a recording (include/parry/camera_frame.hpp) the replay source plays;\n"
    "    --shm          into the shared memory [camera] shm_name, paced at the frame rate, or with\n"
    "    --lockstep     waiting for parryd to acknowledge each frame (up to 5 s each).\n"
    "  --cell FILE   default board/sim/cell.toml; --seed S (default 1) picks the throw, clutter and noise;\n"
    "  --frames N    default: until the ball reaches the protected object, at most 300;\n"
    "  --delay S     wait S s after creating the shared memory before the first frame (a reader\n"
    "                started meanwhile sees the throw from its launch);\n"
    "  --truth FILE  CSV of every frame: sequence, capture_time, ball centre in the base frame (m);\n"
    "  --roi FILE    the ball's box in each eye per recorded frame with the whole ball in view, as a\n"
    "                user marks it by hand for `parry-calib hsv --roi` (SEQUENCE,X,Y,W,H,X,Y,W,H: the\n"
    "                blurred ball's bounding box, left eye then right; SEQUENCE alone: no ball);\n"
    "  --faults LIST camera faults by seeded schedule (frames from 1; a dropped frame leaves a gap in\n"
    "                the sequence numbers): drop:P, burst:K:N (frames K..K+N-1 lost), freeze:K:N (frames\n"
    "                K+1..K+N repeat frame K's image, new timestamps), freeze-time:K:N (and its\n"
    "                timestamp), back:K:S[:N] / fwd:K:S[:N] (frames K.. stamped S s earlier / later,\n"
    "                N frames or, without N, for good); prints what it injected.\n"
    "  parry-sim camera --board SPEC ... renders hand-eye calibration images instead (--board SPEC --help).\n";

struct Throw {
    Eigen::Vector3d start;     // world, m
    Eigen::Vector3d velocity;  // world, m/s
    double flight = 0.0;       // s, until it reaches the protected object
    [[nodiscard]] Eigen::Vector3d at(double t) const {
        return start + velocity * t + 0.5 * t * t * Eigen::Vector3d(0.0, 0.0, -9.81);
    }
};

// A throw from 6-12 m in front of the robot, aimed at the protected object.
Throw random_throw(const CellConfig& cell, std::uint64_t seed) {
    std::mt19937_64 rng(seed ^ 0x5eedu);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Throw th;
    const Eigen::Vector3d target =
        cell.protected_object.center + Eigen::Vector3d(0.0, (unit(rng) - 0.5) * cell.protected_object.half.y(),
                                                       (unit(rng) - 0.5) * cell.protected_object.half.z());
    th.start = Eigen::Vector3d(6.0 + 6.0 * unit(rng), (unit(rng) - 0.5) * 3.0, 1.0 + 0.8 * unit(rng));
    th.flight = 0.35 + 0.03 * (th.start.x() - 6.0) + 0.2 * unit(rng);
    th.velocity = (target - th.start - 0.5 * th.flight * th.flight * Eigen::Vector3d(0.0, 0.0, -9.81)) / th.flight;
    return th;
}

}  // namespace

int camera_command(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--board") == 0) return board_images_command(argc, argv);
    }
    std::string cell_path = "board/sim/cell.toml", record, truth, roi, faults_spec;
    bool shm = false, lockstep = false;
    std::uint64_t seed = 1;
    long frames = -1;
    double delay = 0.0;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const bool has_value = i + 1 < argc;
        if (arg == "--cell" && has_value)
            cell_path = argv[++i];
        else if (arg == "--record" && has_value)
            record = argv[++i];
        else if (arg == "--truth" && has_value)
            truth = argv[++i];
        else if (arg == "--roi" && has_value)
            roi = argv[++i];
        else if (arg == "--faults" && has_value)
            faults_spec = argv[++i];
        else if (arg == "--delay" && has_value)
            delay = std::strtod(argv[++i], nullptr);
        else if (arg == "--seed" && has_value)
            seed = std::strtoull(argv[++i], nullptr, 10);
        else if (arg == "--frames" && has_value)
            frames = std::strtol(argv[++i], nullptr, 10);
        else if (arg == "--shm")
            shm = true;
        else if (arg == "--lockstep")
            shm = lockstep = true;
        else if (arg == "--help" || arg == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        } else {
            std::fprintf(stderr, "parry-sim camera: unknown or incomplete option %s\n%s", arg.c_str(), kUsage);
            return 2;
        }
    }
    if (record.empty() && !shm) {
        std::fprintf(stderr, "parry-sim camera: give --record FILE and/or --shm\n%s", kUsage);
        return 2;
    }
    if (!(delay >= 0.0 && delay <= 60.0)) {
        std::fprintf(stderr, "parry-sim camera: --delay must be 0..60 s\n");
        return 2;
    }
    if (frames == 0 || frames < -1 || frames > 100000) {
        std::fprintf(stderr, "parry-sim camera: --frames must be 1..100000\n");
        return 2;
    }
    CameraFaultSchedule faults;
    std::string fault_error;
    if (!faults_spec.empty() && !faults.parse(faults_spec, seed, fault_error)) {
        std::fprintf(stderr, "parry-sim camera: %s\n", fault_error.c_str());
        return 2;
    }
    CellConfig cell;
    ErrorText error;
    if (load_cell_config(cell_path.c_str(), cell, error) != ConfigStatus::kOk) {
        std::fprintf(stderr, "parry-sim camera: %s\n", error.c_str());
        return 1;
    }
    std::string why;
    const std::unique_ptr<StereoCamera> camera = StereoCamera::create(cell, seed, why);
    if (!camera) {
        std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
        return 1;
    }
    const Throw th = random_throw(cell, seed);
    const BallPath ball = [&](double t) -> std::optional<Eigen::Vector3d> {
        if (t < 0.0 || t > th.flight) return std::nullopt;
        return th.at(t);
    };
    const double period = camera->frame_period();
    if (frames < 0) frames = std::min(300L, static_cast<long>(th.flight / period) + 1);

    const int width = 2 * cell.camera.width, height = cell.camera.height;
    std::unique_ptr<CameraRecordingWriter> recording;
    if (!record.empty()) {
        recording = CameraRecordingWriter::create(record, width, height, PixelFormat::kBgr24, cell.camera.fps,
                                                  cell.camera.exposure, why);
        if (!recording) {
            std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
            return 1;
        }
    }
    std::unique_ptr<CameraShmWriter> writer;
    if (shm) {
        writer = CameraShmWriter::create(cell.camera.shm_name, width, height, PixelFormat::kBgr24, 3, why);
        if (!writer) {
            std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
            return 1;
        }
    }
    // A text output with its first line; nullptr when not asked for, or (said) when it cannot be made.
    bool output_failed = false;
    const auto open_text = [&](const std::string& path, const char* first_line) -> std::FILE* {
        if (path.empty()) return nullptr;
        std::FILE* f = std::fopen(path.c_str(), "w");
        if (f == nullptr) {
            std::fprintf(stderr, "parry-sim camera: cannot create %s: %s\n", path.c_str(), std::strerror(errno));
            output_failed = true;
            return nullptr;
        }
        std::fputs(first_line, f);
        return f;
    };
    std::FILE* truth_file = open_text(truth, "sequence,capture_time,x_base,y_base,z_base\n");
    std::FILE* roi_file =
        open_text(roi, "# sequence, the ball's box in the left eye x,y,w,h, then in the right eye (px)\n");
    if (output_failed) {
        if (truth_file != nullptr) std::fclose(truth_file);
        return 1;
    }
    const Eigen::Isometry3d base_world = cell.robot.T_world_base().inverse();
    StereoImage image;
    std::vector<std::uint8_t> held;  // a frozen camera's image, and its timestamp
    double held_time = 0.0;
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const auto start = std::chrono::steady_clock::now();
    const double start_s = std::chrono::duration<double>(start.time_since_epoch()).count();
    int status = 0;
    for (long k = 0; k < frames && status == 0; ++k) {
        const double t = static_cast<double>(k) * period;
        camera->render({&ball, 1}, t, image);  // every frame, dropped or not: the noise stays the same
        const auto sequence = static_cast<std::uint64_t>(k + 1);
        const FrameFate fate = faults.fate(sequence);
        if (fate.hold_image) {
            held = image.bgr;
            held_time = t;
        }
        const bool frozen = fate.frozen && !held.empty();
        const std::vector<std::uint8_t>& pixels = frozen ? held : image.bgr;
        const double stamp = (frozen && fate.held_time ? held_time : t) + fate.time_shift;
        if (fate.dropped) {
            // lost: nothing published; the truth still has the frame
        } else if (recording && !recording->write(pixels.data(), pixels.size(), sequence, stamp, why)) {
            std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
            status = 1;
        }
        if (writer && !fate.dropped) {
            if (!lockstep) {
                std::this_thread::sleep_until(start + std::chrono::duration<double>(t + cell.camera.capture_latency));
            }
            // Real time: the capture time on CLOCK_MONOTONIC (steady_clock), as a V4L2 timestamp
            // is, so parryd's T_d is real; lock-step: simulated time from the launch.
            const double capture = lockstep ? stamp : start_s + stamp;
            const std::uint64_t n = writer->publish(pixels.data(), pixels.size(), capture, sequence);
            if (lockstep && !writer->wait_acknowledged(n, 5.0)) {
                std::fprintf(stderr, "parry-sim camera: frame %llu not acknowledged within 5 s\n",
                             static_cast<unsigned long long>(n));
                status = 1;
            }
        }
        if (roi_file != nullptr && !fate.dropped) {
            const std::optional<std::array<EyeBox, 2>> boxes = ball_boxes(*camera, ball, t, cell.ball_radius);
            if (boxes) {
                const EyeBox &l = (*boxes)[0], &r = (*boxes)[1];
                std::fprintf(roi_file, "%llu,%d,%d,%d,%d,%d,%d,%d,%d\n", static_cast<unsigned long long>(sequence), l.x,
                             l.y, l.w, l.h, r.x, r.y, r.w, r.h);
            } else if (!ball(t)) {
                std::fprintf(roi_file, "%llu\n", static_cast<unsigned long long>(sequence));
            }
        }
        if (truth_file != nullptr) {
            const std::optional<Eigen::Vector3d> p = ball(t);
            const Eigen::Vector3d b = p ? Eigen::Vector3d(base_world * *p) : Eigen::Vector3d::Constant(NAN);
            std::fprintf(truth_file, "%llu,%.9f,%.6f,%.6f,%.6f\n", static_cast<unsigned long long>(sequence), t, b.x(),
                         b.y(), b.z());
        }
    }
    if (truth_file != nullptr) std::fclose(truth_file);
    if (roi_file != nullptr) std::fclose(roi_file);
    if (recording && status == 0 && !recording->finish(why)) {
        std::fprintf(stderr, "parry-sim camera: %s\n", why.c_str());
        status = 1;
    }
    if (status == 0 && !faults.empty()) std::printf("parry-sim camera: %s\n", faults.summary().c_str());
    if (status == 0) {
        std::printf(
            "parry-sim camera: %ld frames of %dx%d at %g fps (seed %llu, throw from %.2f %.2f %.2f m, %.3f s)%s%s\n",
            frames, width, height, cell.camera.fps, static_cast<unsigned long long>(seed), th.start.x(), th.start.y(),
            th.start.z(), th.flight, record.empty() ? "" : " -> ", record.c_str());
    }
    return status;
}

}  // namespace parry::sim
