// The camera sources: shared memory written by the simulator's writer and read by parryd's
// source (round trip, seqlock, lock-step acknowledgement), recordings written by the simulator
// and replayed (round trip, pacing, damage), V4L2 without a camera, and the [camera] dispatch.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "camera/open_camera.hpp"
#include "sim/camera_recording.hpp"
#include "sim/camera_shm_writer.hpp"

namespace parry {
namespace camera {
void PrintTo(CameraStatus s, std::ostream* os) { *os << camera_status_name(s); }
}  // namespace camera
namespace {

using camera::CameraStatus;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string unique_name(const char* what) {
    return std::string("/parry-test-") + what + "-" + std::to_string(::getpid());
}

std::vector<std::uint8_t> random_frame(std::mt19937_64& rng, std::size_t bytes) {
    std::vector<std::uint8_t> frame(bytes);
    for (std::uint8_t& b : frame) b = static_cast<std::uint8_t>(rng());
    return frame;
}

TEST(ShmCamera, FramesRoundTripWithTheirTimestamps) {
    const std::string name = unique_name("shm");
    std::string error;
    const int width = 2 * 64, height = 24;
    auto writer = sim::CameraShmWriter::create(name, width, height, PixelFormat::kBgr24, 3, error);
    ASSERT_TRUE(writer) << error;
    camera::ShmSource source;
    ASSERT_EQ(source.open(name.c_str()), CameraStatus::kOk) << source.error().c_str();
    StereoFrameView frame;
    EXPECT_EQ(source.next(frame, 0.01), CameraStatus::kTimeout);  // nothing published yet
    std::mt19937_64 rng(1);
    for (int k = 1; k <= 7; ++k) {
        const std::vector<std::uint8_t> pixels = random_frame(rng, static_cast<std::size_t>(3 * width * height));
        ASSERT_EQ(writer->publish(pixels.data(), pixels.size(), 0.01 * k), static_cast<std::uint64_t>(k));
        ASSERT_EQ(source.next(frame, 0.1), CameraStatus::kOk);
        EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(k));
        EXPECT_EQ(frame.capture_time, 0.01 * k);
        EXPECT_EQ(frame.width, width);
        EXPECT_EQ(frame.height, height);
        EXPECT_EQ(frame.stride, 3 * width);
        EXPECT_EQ(frame.format, PixelFormat::kBgr24);
        EXPECT_EQ(std::vector<std::uint8_t>(frame.data, frame.data + pixels.size()), pixels);
        EXPECT_TRUE(source.intact(frame));
        source.done(frame);
        EXPECT_EQ(writer->acknowledged(), static_cast<std::uint64_t>(k));
    }
    EXPECT_EQ(source.next(frame, 0.01), CameraStatus::kTimeout);  // the same frame is not handed out twice
    // A reader that falls behind gets the newest frame, and learns when its pixels were overwritten.
    const std::vector<std::uint8_t> pixels = random_frame(rng, static_cast<std::size_t>(3 * width * height));
    for (int k = 0; k < 4; ++k) writer->publish(pixels.data(), pixels.size(), 1.0 + k);
    ASSERT_EQ(source.next(frame, 0.1), CameraStatus::kOk);
    EXPECT_EQ(frame.sequence, 11u);
    EXPECT_TRUE(source.intact(frame));
    for (int k = 0; k < 3; ++k) writer->publish(pixels.data(), pixels.size(), 5.0 + k);  // wraps onto its slot
    EXPECT_FALSE(source.intact(frame));
    EXPECT_EQ(writer->publish(pixels.data(), pixels.size() - 1, 9.0), 0u);  // wrong size: refused
}

// A simulator killed and started again unlinks the old segment and creates a new one under the
// same name; a reader left on the dead mapping would wait for ever.
TEST(ShmCamera, AReaderFollowsAWriterThatRestartedWithANewSegment) {
    const std::string name = unique_name("restart");
    std::string error;
    const int width = 2 * 32, height = 8;
    const std::vector<std::uint8_t> pixels(static_cast<std::size_t>(3 * width * height), 7);
    auto first = sim::CameraShmWriter::create(name, width, height, PixelFormat::kBgr24, 3, error);
    ASSERT_TRUE(first) << error;
    camera::ShmSource source;
    ASSERT_EQ(source.open(name.c_str()), CameraStatus::kOk) << source.error().c_str();
    StereoFrameView frame;
    for (int k = 1; k <= 3; ++k) first->publish(pixels.data(), pixels.size(), 0.01 * k);
    ASSERT_EQ(source.next(frame, 0.1), CameraStatus::kOk);
    EXPECT_EQ(frame.sequence, 3u);
    first.reset();  // the writer is gone (its segment unlinked): no new segment, nothing to follow
    EXPECT_EQ(source.next(frame, 1.3), CameraStatus::kTimeout);

    auto second = sim::CameraShmWriter::create(name, width, height, PixelFormat::kBgr24, 3, error);
    ASSERT_TRUE(second) << error;
    second->publish(pixels.data(), pixels.size(), 5.0);  // number 1, below the 3 already read
    EXPECT_EQ(source.next(frame, 1.3), CameraStatus::kReplaced);
    EXPECT_TRUE(contains(source.error().c_str(), name + ": its writer made a new segment")) << source.error().c_str();
    ASSERT_EQ(source.next(frame, 0.1), CameraStatus::kOk);
    EXPECT_EQ(frame.sequence, 1u);
    EXPECT_EQ(frame.capture_time, 5.0);
    source.done(frame);
    EXPECT_EQ(second->acknowledged(), 1u);  // acknowledged in the new segment, where a lock-step writer waits
}

TEST(ShmCamera, LockStepWriterWaitsForTheAcknowledgement) {
    const std::string name = unique_name("lockstep");
    std::string error;
    const int width = 2 * 32, height = 16;
    auto writer = sim::CameraShmWriter::create(name, width, height, PixelFormat::kYuyv, 2, error);
    ASSERT_TRUE(writer) << error;
    camera::ShmSource source;
    ASSERT_EQ(source.open(name.c_str()), CameraStatus::kOk) << source.error().c_str();
    constexpr int kFrames = 50;
    std::atomic<int> processed{0};
    std::thread reader([&] {
        StereoFrameView frame;
        std::uint64_t expected = 1;
        while (expected <= kFrames) {
            if (source.next(frame, 2.0) != CameraStatus::kOk) break;
            EXPECT_EQ(frame.sequence, expected);  // lock-step: no frame is ever skipped
            EXPECT_EQ(frame.data[0], static_cast<std::uint8_t>(expected));
            std::this_thread::sleep_for(std::chrono::microseconds(300));  // "processing"
            EXPECT_TRUE(source.intact(frame));                            // the writer waited: nothing overwrote it
            processed.fetch_add(1);
            source.done(frame);
            ++expected;
        }
    });
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(2 * width * height));
    for (int k = 1; k <= kFrames; ++k) {
        pixels[0] = static_cast<std::uint8_t>(k);
        const std::uint64_t n = writer->publish(pixels.data(), pixels.size(), 0.01 * k);
        ASSERT_TRUE(writer->wait_acknowledged(n, 2.0)) << "frame " << n;
        EXPECT_EQ(processed.load(), k);
    }
    reader.join();
    EXPECT_EQ(processed.load(), kFrames);
    // Without a reader, the wait times out.
    writer->publish(pixels.data(), pixels.size(), 1.0);
    EXPECT_FALSE(writer->wait_acknowledged(kFrames + 1, 0.02));
}

TEST(ShmCamera, MissingOrForeignSegmentsFailClearly) {
    camera::ShmSource source;
    EXPECT_EQ(source.open("/parry-test-no-such-segment"), CameraStatus::kDeviceError);
    EXPECT_TRUE(contains(source.error().c_str(), "/parry-test-no-such-segment")) << source.error().c_str();
    StereoFrameView frame;
    EXPECT_EQ(source.next(frame, 0.0), CameraStatus::kNotOpen);
    // A segment of the right size that is not ours.
    const std::string name = unique_name("foreign");
    std::string error;
    {
        auto writer = sim::CameraShmWriter::create(name, 64, 8, PixelFormat::kBgr24, 1, error);
        ASSERT_TRUE(writer) << error;
        camera::ShmSource probe;
        ASSERT_EQ(probe.open(name.c_str()), CameraStatus::kOk);
        const std::string path = "/dev/shm" + name;
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.write("XXXX", 4);
        f.close();
        EXPECT_EQ(source.open(name.c_str()), CameraStatus::kCorrupt);
        EXPECT_TRUE(contains(source.error().c_str(), "not a parry camera segment")) << source.error().c_str();
    }
}

// The writer is another process and may go wrong after open(): parryd's reader keeps the layout
// it checked, refuses a damaged frame, and a slot left half-written ends in a timeout.
TEST(ShmCamera, AWriterDamagingTheSegmentAfterOpenIsRefusedNotFollowed) {
    const std::string name = unique_name("hostile");
    std::string error;
    const int width = 16, height = 4;
    auto writer = sim::CameraShmWriter::create(name, width, height, PixelFormat::kBgr24, 2, error);
    ASSERT_TRUE(writer) << error;
    camera::ShmSource source;
    ASSERT_EQ(source.open(name.c_str()), CameraStatus::kOk) << source.error().c_str();
    const std::size_t bytes = camera_shm_bytes(kCameraShmDataOffset, 2, static_cast<std::uint64_t>(3 * width * height));
    const int fd = ::shm_open(name.c_str(), O_RDWR, 0);
    ASSERT_GE(fd, 0);
    void* map = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    ASSERT_NE(map, MAP_FAILED);
    auto* header = static_cast<CameraShmHeader*>(map);
    const std::vector<std::uint8_t> pixels(static_cast<std::size_t>(3 * width * height), 7);
    StereoFrameView frame;

    ASSERT_EQ(writer->publish(pixels.data(), pixels.size(), 0.5), 1u);
    header->slot_count = 0;  // would divide by zero; a huge capacity or offset would read outside
    header->slot_capacity = ~0ull;
    header->data_offset = ~0ull;
    ASSERT_EQ(source.next(frame, 0.1), CameraStatus::kOk);  // in the layout of open(): slot 0's pixels
    EXPECT_EQ(std::vector<std::uint8_t>(frame.data, frame.data + pixels.size()), pixels);

    // A slot whose rows do not fit its stride (or a non-finite time) is damage, not a frame.
    header->slot_count = 2;
    header->slot_capacity = pixels.size();
    header->data_offset = kCameraShmDataOffset;
    ASSERT_EQ(writer->publish(pixels.data(), pixels.size(), 0.6), 2u);
    header->slots[1].stride = 3;
    EXPECT_EQ(source.next(frame, 0.1), CameraStatus::kCorrupt);
    EXPECT_TRUE(contains(source.error().c_str(), "damaged")) << source.error().c_str();
    ASSERT_EQ(writer->publish(pixels.data(), pixels.size(), std::numeric_limits<double>::quiet_NaN()), 3u);
    EXPECT_EQ(source.next(frame, 0.1), CameraStatus::kCorrupt);

    // A slot left odd (being written) forever: the reader gives up at its timeout.
    ASSERT_EQ(writer->publish(pixels.data(), pixels.size(), 0.8), 4u);
    header->slots[1].sequence.store(7);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(source.next(frame, 0.05), CameraStatus::kTimeout);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
    ::munmap(map, bytes);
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

TEST(ReplayCamera, RecordingsRoundTripAtTheirTimestamps) {
    TempPath file("-replay.rec");
    std::string error;
    const int width = 2 * 40, height = 10;
    std::mt19937_64 rng(2);
    std::vector<std::vector<std::uint8_t>> frames;
    const double times[] = {10.000, 10.010, 10.020, 10.045, 10.050};
    {
        auto rec =
            sim::CameraRecordingWriter::create(file.path, width, height, PixelFormat::kYuyv, 100.0, 0.002, error);
        ASSERT_TRUE(rec) << error;
        for (std::size_t k = 0; k < std::size(times); ++k) {
            frames.push_back(random_frame(rng, static_cast<std::size_t>(2 * width * height)));
            ASSERT_TRUE(rec->write(frames.back().data(), frames.back().size(), 100 + k, times[k], error)) << error;
        }
        EXPECT_FALSE(rec->write(frames[0].data(), 3, 0, 0.0, error));
        EXPECT_TRUE(contains(error, "a frame of 3 bytes"));
        ASSERT_TRUE(rec->finish(error)) << error;
    }
    for (const bool paced : {false, true}) {
        camera::ReplaySource source;
        ASSERT_EQ(source.open(file.path.c_str(), paced), CameraStatus::kOk) << source.error().c_str();
        EXPECT_EQ(source.header().fps, 100.0);
        StereoFrameView frame;
        const auto start = std::chrono::steady_clock::now();
        for (std::size_t k = 0; k < std::size(times); ++k) {
            ASSERT_EQ(source.next(frame, 1.0), CameraStatus::kOk) << source.error().c_str();
            EXPECT_EQ(frame.capture_time, times[k]);
            EXPECT_EQ(frame.sequence, 100 + k);
            EXPECT_EQ(frame.format, PixelFormat::kYuyv);
            EXPECT_EQ(frame.width, width);
            EXPECT_EQ(std::vector<std::uint8_t>(frame.data, frame.data + frames[k].size()), frames[k]);
            if (paced) {  // handed out no earlier than its recorded offset from the first frame
                const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                EXPECT_GE(elapsed + 1e-4, times[k] - times[0]);
            }
        }
        EXPECT_EQ(source.next(frame, 1.0), CameraStatus::kEndOfStream);
    }
    // A file cut in the middle of a frame, and a file that is not a recording.
    std::filesystem::resize_file(file.path, std::filesystem::file_size(file.path) - 7);
    camera::ReplaySource source;
    ASSERT_EQ(source.open(file.path.c_str(), false), CameraStatus::kOk);
    StereoFrameView frame;
    for (int k = 0; k < 4; ++k) ASSERT_EQ(source.next(frame, 1.0), CameraStatus::kOk);
    EXPECT_EQ(source.next(frame, 1.0), CameraStatus::kCorrupt);
    EXPECT_TRUE(contains(source.error().c_str(), "frame 4 is cut short")) << source.error().c_str();
    std::ofstream(file.path) << "hello, not a recording, but longer than a header: 0123456789012345678901234567890";
    EXPECT_EQ(source.open(file.path.c_str(), false), CameraStatus::kCorrupt);
    EXPECT_TRUE(contains(source.error().c_str(), "PARRYREC")) << source.error().c_str();
    EXPECT_EQ(source.open("/nonexistent/throw.rec", false), CameraStatus::kFileError);
    EXPECT_TRUE(contains(source.error().c_str(), "/nonexistent/throw.rec: cannot open")) << source.error().c_str();
}

TEST(V4l2Camera, NoDeviceIsAClearError) {
    CameraConfig config;
    std::snprintf(config.device, sizeof config.device, "%s", "/dev/video-parry-test-none");
    camera::V4l2Source source;
    EXPECT_EQ(source.open(config), CameraStatus::kDeviceError);
    EXPECT_TRUE(contains(source.error().c_str(), "/dev/video-parry-test-none")) << source.error().c_str();
    EXPECT_TRUE(contains(source.error().c_str(), "cannot open")) << source.error().c_str();
    StereoFrameView frame;
    EXPECT_EQ(source.next(frame, 0.0), CameraStatus::kNotOpen);
    // A file that exists but is no V4L2 device.
    std::snprintf(config.device, sizeof config.device, "%s", "/dev/null");
    EXPECT_EQ(source.open(config), CameraStatus::kDeviceError);
    EXPECT_TRUE(contains(source.error().c_str(), "VIDIOC_QUERYCAP")) << source.error().c_str();
}

TEST(OpenCameraSource, PicksTheConfiguredSource) {
    camera::CameraSources sources;
    ErrorText error;
    CameraConfig config;
    config.source = CameraSourceKind::kV4l2;
    std::snprintf(config.device, sizeof config.device, "%s", "/dev/video-parry-test-none");
    EXPECT_EQ(camera::open_camera_source(config, sources, error), nullptr);
    EXPECT_TRUE(contains(error.c_str(), "/dev/video-parry-test-none")) << error.c_str();
    config.source = CameraSourceKind::kReplay;
    std::snprintf(config.replay_path, sizeof config.replay_path, "%s", "/nonexistent/r.rec");
    EXPECT_EQ(camera::open_camera_source(config, sources, error), nullptr);
    EXPECT_TRUE(contains(error.c_str(), "/nonexistent/r.rec")) << error.c_str();
    const std::string name = unique_name("dispatch");
    std::string why;
    auto writer = sim::CameraShmWriter::create(name, 16, 4, PixelFormat::kBgr24, 1, why);
    ASSERT_TRUE(writer) << why;
    config.source = CameraSourceKind::kShm;
    std::snprintf(config.shm_name, sizeof config.shm_name, "%s", name.c_str());
    EXPECT_EQ(camera::open_camera_source(config, sources, error), &sources.shm) << error.c_str();
}

}  // namespace
}  // namespace parry
