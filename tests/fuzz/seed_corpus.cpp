// Writes the fuzz targets' seed inputs, each made by the project's own producer of that input:
// the firmware's and the simulator's EGM encoders, the CAN encoders, the simulated camera's shm
// writer, parryctl's request, parry-calib's hand-eye file writer and OpenCV's FileStorage for a
// stereoCalibrate-style YAML. tests/fuzz/make-corpus.sh adds what the command-line tools and the
// repository provide (tables, cell configs, the ZED file, libprotobuf-encoded EGM messages).
// Usage: seed-corpus CORPUS_DIR  (writes CORPUS_DIR/<target>/<seed>)
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "calib/hand_eye.hpp"
#include "parry/can_frames.hpp"
#include "parry/ctl_protocol.hpp"
#include "parry/egm_codec.hpp"
#include "parry/stereo_calibration.hpp"
#include "sim/camera_shm_writer.hpp"
#include "sim/egm_robot_codec.hpp"

namespace {

std::string g_root;
int g_written = 0;

void write_seed(const std::string& target, const std::string& name, const void* data, std::size_t size) {
    const std::string dir = g_root + "/" + target;
    ::mkdir(dir.c_str(), 0755);
    std::ofstream out(dir + "/" + name, std::ios::binary);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) {
        std::fprintf(stderr, "seed-corpus: cannot write %s/%s\n", dir.c_str(), name.c_str());
        std::exit(1);
    }
    ++g_written;
}

parry::EgmValues values(std::initializer_list<double> list) {
    parry::EgmValues v;
    for (double x : list) (void)v.push(x);
    return v;
}

void egm_seeds() {
    parry::EgmRobot robot;  // what the simulated controller sends every 4 ms
    robot.has_header = true;
    robot.header = {true, 42, true, 168, true, parry::EgmMessageType::kData};
    robot.has_feedback = true;
    robot.feedback.has_joints = true;
    robot.feedback.joints = values({0.0, 10.5, -20.25, 0.0, 45.0, -90.0});
    robot.feedback.has_time = true;
    robot.feedback.time = {12, 345678};
    robot.has_planned = true;
    robot.planned = robot.feedback;
    robot.has_motor_state = true;
    robot.motor_state = parry::EgmMotorState::kOn;
    robot.has_mci_state = true;
    robot.mci_state = parry::EgmMciState::kRunning;
    robot.has_mci_convergence_met = true;
    robot.mci_convergence_met = true;
    robot.has_rapid_exec_state = true;
    robot.rapid_exec_state = parry::EgmRapidExecState::kRunning;
    robot.has_utilization_rate = true;
    robot.utilization_rate = 12.5;
    std::vector<unsigned char> bytes = parry::sim::encode_egm_robot(robot);
    write_seed("egm_robot", "sim-running", bytes.data(), bytes.size());
    robot.motor_state = parry::EgmMotorState::kOff;
    robot.mci_state = parry::EgmMciState::kStopped;
    robot.feedback.has_external_joints = true;
    robot.feedback.external_joints = values({100.0});
    bytes = parry::sim::encode_egm_robot(robot);
    write_seed("egm_robot", "sim-motors-off", bytes.data(), bytes.size());

    parry::EgmSensor sensor;  // what parryd answers
    sensor.has_header = true;
    sensor.header = {true, 7, true, 28, true, parry::EgmMessageType::kCorrection};
    sensor.has_planned = true;
    sensor.planned.has_joints = true;
    sensor.planned.joints = values({1.0, 2.0, 3.0, 4.0, 5.0, 6.0});
    unsigned char buffer[1024];
    std::size_t size = 0;
    if (parry::encode_egm_sensor(sensor, buffer, sizeof buffer, size) == parry::EgmEncodeStatus::kOk) {
        write_seed("egm_sensor", "parryd-position", buffer, size);
    }
    sensor.has_speed_ref = true;
    sensor.speed_ref.has_joints = true;
    sensor.speed_ref.joints = values({-10.0, 0.0, 10.0, 0.0, 0.0, 360.0});
    sensor.planned.has_external_joints = true;
    sensor.planned.external_joints = values({0.5});
    if (parry::encode_egm_sensor(sensor, buffer, sizeof buffer, size) == parry::EgmEncodeStatus::kOk) {
        write_seed("egm_sensor", "parryd-position-speed", buffer, size);
    }
}

void can_seeds() {
    namespace can = parry::can;
    can_frame frame{};
    can::Command command;
    command.enable = true;
    command.counter = 5;
    if (can::encode(command, frame) == can::EncodeStatus::kOk)
        write_seed("can_frames", "command-enable", &frame, sizeof frame);
    command.estop = true;
    command.fault_reset = true;
    command.counter = 15;
    if (can::encode(command, frame) == can::EncodeStatus::kOk)
        write_seed("can_frames", "command-estop", &frame, sizeof frame);
    can::Status status;
    status.state = can::State::kReady;
    status.counter = 9;
    status.faults = can::fault::kCameraLost | can::fault::kEgmTimeout;
    status.enabled = status.egm_running = status.table_ok = true;
    status.loop_max_latency_us = 812;
    status.throws_seen = 3;
    if (can::encode(status, frame) == can::EncodeStatus::kOk) write_seed("can_frames", "status", &frame, sizeof frame);
    can::ThrowResult result;
    result.throw_id = 200;
    result.outcome = can::Outcome::kUnreachable;
    result.reason = 2;
    result.tunnel_index = 12345;
    result.time_margin_ms = -17;
    if (can::encode(result, frame) == can::EncodeStatus::kOk)
        write_seed("can_frames", "throw-result", &frame, sizeof frame);
}

void ctl_seeds() {
    for (auto command : {parry::ctl::Command::kStatus, parry::ctl::Command::kStats, parry::ctl::Command::kClearFault}) {
        parry::ctl::Request request;
        request.command = command;
        write_seed("ctl_request", "command-" + std::to_string(static_cast<unsigned>(command)), &request,
                   sizeof request);
    }
}

// A real segment from the simulator's writer, with one published frame, copied out of the mapping.
void camera_seeds() {
    for (auto format : {parry::PixelFormat::kBgr24, parry::PixelFormat::kYuyv}) {
        const std::string name = "/parry-fuzz-seed-" + std::to_string(::getpid());
        std::string error;
        auto writer = parry::sim::CameraShmWriter::create(name, 8, 2, format, 2, error);
        if (writer == nullptr) {
            std::fprintf(stderr, "seed-corpus: %s\n", error.c_str());
            std::exit(1);
        }
        std::vector<std::uint8_t> pixels(static_cast<std::size_t>(writer->stride()) * 2, 0x5a);
        (void)writer->publish(pixels.data(), pixels.size(), 1.25);
        const std::size_t bytes = parry::camera_shm_bytes(parry::kCameraShmDataOffset, 2, pixels.size());
        const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
        std::vector<unsigned char> copy(bytes);
        if (fd < 0 || ::pread(fd, copy.data(), bytes, 0) != static_cast<ssize_t>(bytes)) {
            std::fprintf(stderr, "seed-corpus: cannot read back %s: %s\n", name.c_str(), std::strerror(errno));
            std::exit(1);
        }
        ::close(fd);
        write_seed("camera_shm", std::string("sim-") + parry::pixel_format_name(format), copy.data(), copy.size());
    }
}

void hand_eye_seeds() {
    parry::HandEyeCalibration c;
    c.T_base_camera.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
    c.T_base_camera.translation() = Eigen::Vector3d(1.5, -0.25, 1.1);
    c.samples = 24;
    c.position_rms = 0.0008;
    c.position_max = 0.0019;
    c.angle_rms = 0.0011;
    c.angle_max = 0.0027;
    const std::string text = parry::calib::format_hand_eye(c);
    write_seed("hand_eye", "parry-calib", text.data(), text.size());
}

// OpenCV's own writer: stereoRectify of the nominal ZED-like pair, double and float matrices.
// The stereo_calibration target's first byte 0 picks the YAML loader.
void stereo_seeds() {
    const parry::StereoCalibration nominal = parry::nominal_stereo_calibration(1280, 720);
    cv::Mat K(3, 3, CV_64F), D = (cv::Mat_<double>(1, 5) << -0.17, 0.03, 0.0004, -0.0002, 0.0);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) K.at<double>(r, c) = nominal.left.K(r, c);
    }
    cv::Mat R = cv::Mat::eye(3, 3, CV_64F), T = (cv::Mat_<double>(3, 1) << -0.12, 0.0, 0.0);
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(K, D, K, D, cv::Size(1280, 720), R, T, R1, R2, P1, P2, Q);
    for (int variant = 0; variant < 3; ++variant) {
        const std::string path = g_root + "/stereo-" + std::to_string(variant) + ".yaml";
        {
            cv::FileStorage fs(path, cv::FileStorage::WRITE);
            auto as = [&](const cv::Mat& m) {
                cv::Mat out;
                m.convertTo(out, variant == 2 ? CV_32F : CV_64F);
                return out;
            };
            fs << "image_width" << 1280 << "image_height" << 720;
            fs << "K1" << as(K) << "D1" << as(D) << "K2" << as(K) << "D2" << as(D) << "R" << as(R) << "T" << as(T);
            if (variant != 0)
                fs << "R1" << as(R1) << "R2" << as(R2) << "P1" << as(P1) << "P2" << as(P2) << "Q" << as(Q);
        }
        std::string text(1, '\0');  // the first byte: the YAML loader
        std::FILE* in = std::fopen(path.c_str(), "rb");
        char chunk[4096];
        for (std::size_t got = 0; in != nullptr && (got = std::fread(chunk, 1, sizeof chunk, in)) > 0;)
            text.append(chunk, got);
        if (in != nullptr) std::fclose(in);
        std::remove(path.c_str());
        write_seed("stereo_calibration", "opencv-" + std::to_string(variant), text.data(), text.size());
    }
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: seed-corpus CORPUS_DIR\n");
        return 2;
    }
    g_root = argv[1];
    ::mkdir(g_root.c_str(), 0755);
    egm_seeds();
    can_seeds();
    ctl_seeds();
    camera_seeds();
    hand_eye_seeds();
    stereo_seeds();
    std::printf("seed-corpus: %d seeds in %s\n", g_written, g_root.c_str());
    return 0;
}
