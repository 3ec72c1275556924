// parryd --record-frames' recorder (src/daemon/frame_recorder.hpp): a track's frames come back
// through the replay source exactly as the camera handed them out, from the pre-roll to the
// track's end; frames of tracks not yet written are never overwritten (those beyond are counted
// lost); the write waits for the arm; a failing write (unwritable DIR, a file-size limit as a
// full disk does to write()) is counted and logged and frees the frames; numbers continue after
// the directory's highest; and a seeded random stress of the perception and recorder threads at
// once, with the allocation guard counting, finds no torn or misplaced frame.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "camera/replay_source.hpp"
#include "control/state_machine.hpp"
#include "daemon/alloc_guard.hpp"
#include "daemon/frame_recorder.hpp"

namespace parry::daemon {
namespace {

namespace fs = std::filesystem;

constexpr int kEyeWidth = 8, kHeight = 4;
constexpr int kWidth = 2 * kEyeWidth, kStride = 3 * kWidth;
constexpr std::size_t kBytes = static_cast<std::size_t>(kStride) * kHeight;

// A source whose frames are whole or, on request, torn by a writer while they were copied.
class FakeSource final : public camera::CameraSource {
public:
    camera::CameraStatus next(StereoFrameView&, double) override { return camera::CameraStatus::kTimeout; }
    void done(const StereoFrameView&) override {}
    [[nodiscard]] bool intact(const StereoFrameView&) const override { return intact_; }
    void close() override {}
    bool intact_ = true;
};

// Frame `sequence`'s pixels: a function of its number alone, so any frame can be checked anywhere.
std::vector<std::uint8_t> pixels_of(std::uint64_t sequence) {
    std::mt19937_64 rng(sequence);
    std::vector<std::uint8_t> p(kBytes);
    for (std::uint8_t& b : p) b = static_cast<std::uint8_t>(rng());
    return p;
}

double time_of(std::uint64_t sequence) { return 100.0 + 0.011 * static_cast<double>(sequence); }

struct Recorded {
    std::uint64_t sequence;
    double capture_time;
    std::vector<std::uint8_t> pixels;
};

// Every frame of a recording, read by parryd's own replay source.
std::vector<Recorded> replay(const fs::path& file) {
    camera::ReplaySource source;
    std::vector<Recorded> out;
    EXPECT_EQ(source.open(file.c_str(), false), camera::CameraStatus::kOk) << source.error().c_str();
    StereoFrameView f;
    camera::CameraStatus s;
    while ((s = source.next(f, 0.0)) == camera::CameraStatus::kOk) {
        EXPECT_EQ(f.width, kWidth);
        EXPECT_EQ(f.height, kHeight);
        EXPECT_EQ(f.format, PixelFormat::kBgr24);
        out.push_back({f.sequence, f.capture_time, std::vector<std::uint8_t>(f.data, f.data + kBytes)});
    }
    EXPECT_EQ(s, camera::CameraStatus::kEndOfStream) << source.error().c_str();
    return out;
}

std::vector<std::string> drain(LogRing& ring) {
    std::vector<std::string> lines;
    LogRecord r;
    while (ring.try_pop(r)) lines.emplace_back(r.text);
    return lines;
}

bool any_contains(const std::vector<std::string>& lines, const std::string& part) {
    for (const std::string& l : lines) {
        if (l.find(part) != std::string::npos) return true;
    }
    return false;
}

class Recorder : public ::testing::Test {
protected:
    void SetUp() override {
        dir = fs::temp_directory_path() / ("parry-recorder-" + std::to_string(::getpid()) + "-" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir);
        fs::create_directories(dir);
        camera.width = kEyeWidth;
        camera.height = kHeight;
        camera.fps = 100.0;
        camera.exposure = 0.003;
        shared.state.store(static_cast<std::uint8_t>(control::State::kIdle));
    }
    void TearDown() override { fs::remove_all(dir); }

    FrameRecorder::Setup start(FrameRecorder& recorder, double seconds) {
        char why[300];
        return recorder.init(dir_text().c_str(), seconds, camera, why, sizeof why);
    }
    std::string dir_text() const { return dir.string(); }
    void capture(FrameRecorder& recorder, std::uint64_t sequence) {
        const std::vector<std::uint8_t> p = pixels_of(sequence);
        StereoFrameView f;
        f.data = p.data();
        f.width = kWidth;
        f.height = kHeight;
        f.stride = kStride;
        f.format = PixelFormat::kBgr24;
        f.capture_time = time_of(sequence);
        f.sequence = sequence;
        recorder.capture(f, source);
    }
    // Runs the recorder thread's body until `tracks` tracks are written or failed (at most 2 s).
    void run_until(FrameRecorder& recorder, std::uint64_t tracks) {
        for (int i = 0; i < 200 && recorder.counters().read().tracks + recorder.counters().read().write_failures < tracks; ++i) {
            recorder.Run();
        }
    }

    fs::path dir;
    CameraConfig camera;
    Handoffs shared;
    FakeSource source;
};

TEST_F(Recorder, ATrackRoundTripsThroughTheReplaySourceFromItsPreRollToItsTrackEnd) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 1.0), FrameRecorder::Setup::kReady);
    EXPECT_EQ(recorder.capacity(), 100u);
    for (std::uint64_t s = 1; s <= 51; ++s) capture(recorder, s);
    recorder.track_started();  // frame 51 is the first detection
    for (std::uint64_t s = 52; s <= 80; ++s) capture(recorder, s);
    recorder.track_ended();
    for (std::uint64_t s = 81; s <= 90; ++s) capture(recorder, s);  // after the track: not the track's
    run_until(recorder, 1);
    ASSERT_TRUE(fs::exists(dir / "track-0001.rec"));
    EXPECT_FALSE(fs::exists(dir / "track-0001.rec.part"));
    // The oracle: the first frame no more than the pre-roll before frame 51.
    std::uint64_t first = 51;
    while (time_of(first - 1) >= time_of(51) - FrameRecorder::kPreRoll) --first;
    const std::vector<Recorded> frames = replay(dir / "track-0001.rec");
    ASSERT_EQ(frames.size(), 80 - first + 1);
    for (std::size_t k = 0; k < frames.size(); ++k) {
        EXPECT_EQ(frames[k].sequence, first + k);
        EXPECT_EQ(frames[k].capture_time, time_of(first + k));
        EXPECT_EQ(frames[k].pixels, pixels_of(first + k)) << "frame " << first + k;
    }
    camera::ReplaySource header;
    ASSERT_EQ(header.open((dir / "track-0001.rec").c_str(), false), camera::CameraStatus::kOk);
    EXPECT_EQ(header.header().fps, 100.0);
    EXPECT_EQ(header.header().exposure, 0.003);
    EXPECT_EQ(recorder.counters().read().tracks, 1u);
    EXPECT_EQ(recorder.counters().read().frames, frames.size());
    EXPECT_EQ(recorder.intake_counters().read().frames_lost, 0u);
    EXPECT_TRUE(any_contains(drain(recorder.log()), "recording track-0001.rec: "));
}

TEST_F(Recorder, ATrackNotYetWrittenKeepsItsFramesAndTheRestAreCountedLost) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 0.2), FrameRecorder::Setup::kReady);
    ASSERT_EQ(recorder.capacity(), 20u);
    capture(recorder, 1);
    recorder.track_started();
    for (std::uint64_t s = 2; s <= 30; ++s) capture(recorder, s);  // no writer yet: 20 fit
    recorder.track_ended();
    EXPECT_EQ(recorder.intake_counters().read().frames_lost, 10u);
    EXPECT_TRUE(any_contains(drain(recorder.log()), "frame 21 not recorded: the ring is full"));
    run_until(recorder, 1);
    const std::vector<Recorded> frames = replay(dir / "track-0001.rec");
    ASSERT_EQ(frames.size(), 20u);
    for (std::size_t k = 0; k < frames.size(); ++k) EXPECT_EQ(frames[k].pixels, pixels_of(1 + k));
    // Written: the ring is free again.
    for (std::uint64_t s = 31; s <= 60; ++s) capture(recorder, s);
    EXPECT_EQ(recorder.intake_counters().read().frames_lost, 10u);
}

TEST_F(Recorder, TornLargeOrMissingFramesAreNotKept) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 1.0), FrameRecorder::Setup::kReady);
    capture(recorder, 1);
    recorder.track_started();
    source.intact_ = false;
    capture(recorder, 2);  // overwritten by the camera's writer while it was copied
    source.intact_ = true;
    std::vector<std::uint8_t> big(kBytes + kStride);
    StereoFrameView tall;
    tall.data = big.data();
    tall.width = kWidth;
    tall.height = kHeight + 1;
    tall.stride = kStride;
    tall.sequence = 3;
    recorder.capture(tall, source);
    capture(recorder, 4);
    recorder.track_ended();
    run_until(recorder, 1);
    const std::vector<Recorded> frames = replay(dir / "track-0001.rec");
    ASSERT_EQ(frames.size(), 2u);
    EXPECT_EQ(frames[0].sequence, 1u);
    EXPECT_EQ(frames[1].sequence, 4u);
    EXPECT_EQ(frames[1].pixels, pixels_of(4));
    EXPECT_EQ(recorder.intake_counters().read().frames_lost, 1u);  // the tall one; a torn frame is the camera's drop
}

TEST_F(Recorder, TheWriteWaitsUntilTheArmIsDone) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 1.0), FrameRecorder::Setup::kReady);
    capture(recorder, 1);
    recorder.track_started();
    capture(recorder, 2);
    recorder.track_ended();
    for (const control::State busy :
         {control::State::kTracking, control::State::kExecuting, control::State::kHold, control::State::kReturning}) {
        shared.state.store(static_cast<std::uint8_t>(busy));
        for (int i = 0; i < 3; ++i) recorder.Run();
        EXPECT_FALSE(fs::exists(dir / "track-0001.rec")) << control::state_name(busy);
    }
    shared.state.store(static_cast<std::uint8_t>(control::State::kFault));
    run_until(recorder, 1);
    EXPECT_TRUE(fs::exists(dir / "track-0001.rec"));
}

TEST_F(Recorder, AFailedWriteIsCountedLoggedAndFreesTheFrames) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 0.2), FrameRecorder::Setup::kReady);
    // A file-size limit makes write() fail part way, as a full disk does (EFBIG for ENOSPC).
    rlimit before{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &before), 0);
    const rlimit small{4096, before.rlim_max};
    struct sigaction ignore {
    }, previous{};
    ignore.sa_handler = SIG_IGN;
    ASSERT_EQ(::sigaction(SIGXFSZ, &ignore, &previous), 0);
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    capture(recorder, 1);
    recorder.track_started();
    for (std::uint64_t s = 2; s <= 20; ++s) capture(recorder, s);  // 19 kB: beyond the limit
    recorder.track_ended();
    run_until(recorder, 1);
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &before), 0);
    ASSERT_EQ(::sigaction(SIGXFSZ, &previous, nullptr), 0);
    EXPECT_EQ(recorder.counters().read().write_failures, 1u);
    EXPECT_EQ(recorder.counters().read().tracks, 0u);
    EXPECT_TRUE(fs::is_empty(dir)) << "the part file is removed";
    EXPECT_TRUE(any_contains(drain(recorder.log()), "recording track-0001.rec: cannot write: File too large after"));
    // The frames were freed: the next track fills the ring again and is written, under the same number.
    recorder.track_started();
    for (std::uint64_t s = 21; s <= 40; ++s) capture(recorder, s);
    recorder.track_ended();
    EXPECT_EQ(recorder.intake_counters().read().frames_lost, 0u);
    run_until(recorder, 2);
    EXPECT_EQ(replay(dir / "track-0001.rec").size(), 20u);
}

TEST_F(Recorder, AnUnusableDirectoryIsAWarningThenAFailurePerTrack) {
    FrameRecorder recorder(shared);
    const fs::path missing = dir / "missing";
    char why[300];
    ASSERT_EQ(recorder.init(missing.c_str(), 1.0, camera, why, sizeof why), FrameRecorder::Setup::kDirUnusable);
    EXPECT_NE(std::string(why).find("No such file or directory"), std::string::npos) << why;
    capture(recorder, 1);
    recorder.track_started();
    capture(recorder, 2);
    recorder.track_ended();
    run_until(recorder, 1);
    EXPECT_EQ(recorder.counters().read().write_failures, 1u);
    EXPECT_TRUE(any_contains(drain(recorder.log()), "cannot create: No such file or directory after 0 of 2 frames"));
    FrameRecorder refused(shared);
    EXPECT_EQ(refused.init(dir.c_str(), 0.0, camera, why, sizeof why), FrameRecorder::Setup::kFailed);
    EXPECT_EQ(refused.init(dir.c_str(), FrameRecorder::kMaxSeconds * 2, camera, why, sizeof why),
              FrameRecorder::Setup::kFailed);
}

TEST_F(Recorder, NumbersContinueAfterTheHighestTrackInTheDirectory) {
    std::ofstream(dir / "track-0007.rec") << "an earlier run's";
    std::ofstream(dir / "track-0099.txt") << "not a recording";
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 1.0), FrameRecorder::Setup::kReady);
    capture(recorder, 1);
    recorder.track_started();
    recorder.track_ended();
    run_until(recorder, 1);
    EXPECT_TRUE(fs::exists(dir / "track-0008.rec"));
}

// The perception thread captures seeded random tracks into a small ring while the recorder
// thread writes them: every recorded frame must be the frame its sequence number says, in order,
// no frame in two files, and neither thread allocates.
TEST_F(Recorder, SeededStressOfBothThreadsFindsNoTornOrMisplacedFrame) {
    FrameRecorder recorder(shared);
    ASSERT_EQ(start(recorder, 0.16), FrameRecorder::Setup::kReady);
    std::vector<std::vector<std::uint8_t>> all(1501);
    for (std::uint64_t s = 1; s < all.size(); ++s) all[s] = pixels_of(s);
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> tracks{0};
    const std::uint64_t allocations = alloc_guard_count();
    std::thread writer([&] {
        alloc_guard_enter_loop();
        while (!done.load()) recorder.Run();
        // What is still waiting (each Run() without work pauses 10 ms: 4 s at most).
        for (int i = 0; i < 400 && recorder.counters().read().tracks + recorder.intake_counters().read().tracks_missed +
                                           recorder.counters().read().write_failures <
                                       tracks.load();
             ++i) {
            recorder.Run();
        }
    });
    std::thread perception([&] {
        alloc_guard_enter_loop();
        std::mt19937_64 rng(18);
        bool tracking = false;
        for (std::uint64_t s = 1; s < all.size(); ++s) {
            StereoFrameView f;
            f.data = all[s].data();
            f.width = kWidth;
            f.height = kHeight;
            f.stride = kStride;
            f.capture_time = time_of(s);
            f.sequence = s;
            recorder.capture(f, source);
            if (rng() % 9 == 0) {
                if (tracking) {
                    recorder.track_ended();
                } else {
                    recorder.track_started();
                    ++tracks;
                }
                tracking = !tracking;
            }
            shared.state.store(
                static_cast<std::uint8_t>(rng() % 3 == 0 ? control::State::kExecuting : control::State::kIdle));
            // About a camera's pace: the writer works while frames come.
            std::this_thread::sleep_for(std::chrono::microseconds(rng() % 1500));
        }
        if (tracking) recorder.track_ended();
        shared.state.store(static_cast<std::uint8_t>(control::State::kIdle));
        done.store(true);
    });
    perception.join();
    writer.join();
    ASSERT_TRUE(alloc_guard_active()) << "the Makefile links the allocation guard into this test";
    EXPECT_EQ(alloc_guard_count(), allocations) << "allocations on the loop threads";
    std::uint64_t files = 0, frames = 0, last = 0;
    const auto track_file = [&](std::uint64_t n) {
        char name[32];
        std::snprintf(name, sizeof name, "track-%04llu.rec", static_cast<unsigned long long>(n));
        return dir / name;
    };
    for (std::uint64_t n = 1; fs::exists(track_file(n)); ++n) {
        const fs::path file = track_file(n);
        ++files;
        for (const Recorded& r : replay(file)) {
            ASSERT_GT(r.sequence, last) << file << ": out of order or in two files";
            last = r.sequence;
            ASSERT_EQ(r.pixels, all[r.sequence]) << file << ": frame " << r.sequence << " torn or misplaced";
            ASSERT_EQ(r.capture_time, time_of(r.sequence));
            ++frames;
        }
    }
    std::printf("%llu tracks: %llu files, %llu missed, %llu failed; %llu frames written, %llu lost\n",
                static_cast<unsigned long long>(tracks.load()), static_cast<unsigned long long>(files),
                static_cast<unsigned long long>(recorder.intake_counters().read().tracks_missed),
                static_cast<unsigned long long>(recorder.counters().read().write_failures), static_cast<unsigned long long>(frames),
                static_cast<unsigned long long>(recorder.intake_counters().read().frames_lost));
    EXPECT_GT(tracks.load(), 50u);
    EXPECT_GT(files, 0u);
    EXPECT_EQ(files, recorder.counters().read().tracks);
    EXPECT_EQ(files + recorder.intake_counters().read().tracks_missed + recorder.counters().read().write_failures, tracks.load());
    EXPECT_EQ(frames, recorder.counters().read().frames);
    EXPECT_GT(recorder.intake_counters().read().frames_lost, 0u) << "the stress must fill the ring";
}

}  // namespace
}  // namespace parry::daemon
