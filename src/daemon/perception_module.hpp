#pragma once
// The perception module, run by the perception thread: each Run() takes the next stereo frame
// from the camera source [camera] names (waiting up to 20 ms), finds every ball in it
// (BallDetector::detect_all: the windows around the live tracks' last detections, and the full
// frame every kSearchEvery-th frame while tracks are live, every frame while none is), and hands
// the detections to the TrackSet (track/track_set.hpp: association, tentative and confirmed
// tracks, each with its own InterceptTracker, and the rules that end them). It publishes the
// newest frame's capture time and whether a confirmed ball is tracked (the perception watchdog's
// inputs) and the live tracks (`parryctl status`), and times frame processing and the fits for
// `parryctl stats`. Only confirmed tracks move the arm:
//   * commit-once (perception.mode): the first confirmed track whose tracker commits hands the
//     control thread an InterceptCommit through the SPSC ring, as a single ball did; while that
//     track lives, other tracks' commits are logged, not handed over. A commit whose trajectory
//     starts too late for its ball carries the fastest neighbouring trajectory that stops the
//     fitted drag path in time (eq. (1)'s fallback, TableQuery::fastest_alternative), as the
//     oracle input's commits do.
//   * continuous: track/ball_choice.hpp picks the ball (the first to reach D_i that can still be
//     blocked); each fit of that ball whose path crosses the domes goes to the AimSender with
//     `ball` = its track id, which decides the first motion and the re-aims, each a certified
//     motion sent to the control thread through the AimRing (daemon/aim_sender.hpp). Its decision
//     kTooLate (no aim of that fit meets eq. (1)) is the ball's too-late verdict for the choice.
// The search rate: a full frame scans every pixel of both eyes, a window a few ball diameters,
// so a full search every third frame keeps the average frame's work near a third of a full
// scan plus the windows, while a new ball entering the view is found within two frames (20 ms
// at 100 fps) of its first sight, a small part of a ball's flight to the domes.
//
// Clock: frames carry CLOCK_MONOTONIC capture times (V4L2 timestamps, the simulator's real-time
// shm frames); a paced recording, and a lock-step simulator's frames, are taken as captured now
// at their first frame (its time is mapped to the moment it is read), so T_d = received -
// captured holds for every source.
// Every frame passes camera::FrameScreen first (frame_screen.hpp): dropped frames are counted
// and the tracks go on with the frames there are; a frozen frame (the same image again) and a
// frame whose timestamp went backwards never reach the fits; a forward jump, or a clock stepped
// back for good, ends every track (a foreign clock is mapped anew). Counted in the module's
// ctl::PerceptionCounters (`parryctl status` camera-*), a log line per event (per run of frozen/stale frames).
// With a FrameRecorder (parryd --record-frames) every frame the source hands out is copied into
// its ring; a recorded track runs from the first live track to the moment none is live
// (daemon/frame_recorder.hpp).
// No allocation after open(), no file I/O in Run(); log lines go to an SPSC ring.
#include <cstddef>
#include <cstdint>

#include "camera/frame_screen.hpp"
#include "camera/open_camera.hpp"
#include "daemon/aim_sender.hpp"
#include "daemon/frame_recorder.hpp"
#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "detect/ball_detector.hpp"
#include "parry/cell_config.hpp"
#include "parry/stereo_calibration.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_query.hpp"
#include "predict/intercept_tracker.hpp"
#include "track/ball_choice.hpp"
#include "track/track_set.hpp"

namespace parry::daemon {

class PerceptionModule {
public:
    // `certifier` certifies continuous mode's motions (it must outlive the module).
    PerceptionModule(const CellConfig& cell, const TableView& table, CommitRing& commits, AimRing& aims,
                     const execute::MotionCertifier& certifier, Handoffs& handoffs);
    PerceptionModule(const PerceptionModule&) = delete;
    PerceptionModule& operator=(const PerceptionModule&) = delete;

    // Calibration and detector buffers (init time). False with `why` naming the file or key.
    [[nodiscard]] bool init(char* why, std::size_t why_capacity);
    // The camera source. False with `why` naming the device, file or shared memory; Run() then
    // retries every 0.5 s (a camera plugged in, a simulator started, later). True with `why`
    // holding the V4L2 camera's control warnings, or empty.
    [[nodiscard]] bool open_source(char* why, std::size_t why_capacity);
    // Init time; nullptr: no recording.
    void set_recorder(FrameRecorder* recorder) { recorder_ = recorder; }
    // One frame (or a wait for one), then its counters published.
    void Run() {
        cycle();
        board_.publish(counters_);
    }

    [[nodiscard]] LogRing& log() { return log_; }
    [[nodiscard]] const CounterBoard<ctl::PerceptionCounters>& counters() const { return board_; }
    [[nodiscard]] const AimSender& aim_sender() const { return aims_; }
    [[nodiscard]] const TimingStat& frame_processing() const { return frame_processing_; }
    [[nodiscard]] const TimingStat& fit() const { return fit_; }

private:
    static constexpr int kSearchEvery = 3;  // frames: a full-frame search while tracks are live

    void cycle();

    // The track in `slot` ends (logged, counted); `now`: for the log; `lost_cause`: what the log
    // line calls a kLost end (no frames, the detector's verdict on the frame).
    void end_track(int slot, track::TrackEnd why, double now, const char* lost_cause);
    // Every track whose end has come at `time` (capture time) ends.
    void end_due(double time, double now, const char* lost_cause);
    void end_all(double now, const char* why);
    // FrameScreen's verdict on `frame`, counted and logged; true: detect it and feed the fits.
    [[nodiscard]] bool screen(const StereoFrameView& frame, double now);
    // Commit-once: the commit rule's last-view commit and the hand-over of the first commit.
    void commit_once(track::Track& track, double captured, double received_at, double work_s);
    void hand_over(track::Track& track, double capture_time, double received_at, double work_s);
    // Continuous mode: the chosen ball's newest fit to the AimSender.
    void aim(track::Track& track, double capture_time, double received_at);
    void choose_and_aim(double captured, double received_at);
    // Whether the track's fitted flight puts the whole ball inside both images at capture time t.
    [[nodiscard]] bool in_view_at(const track::Track& track, double t) const;
    void publish_tracks();

    const CellConfig& cell_;
    const TableView& table_;
    CommitRing& commits_;
    Handoffs& handoffs_;
    ctl::PerceptionCounters counters_;  // published to board_ at the end of every Run()
    CounterBoard<ctl::PerceptionCounters> board_;
    TimingStat frame_processing_{"frame-processing"};  // a stereo frame's detection
    TimingStat fit_{"fit"};                            // the fits, crossings and commit rule of a frame
    LogRing log_;
    camera::CameraSources sources_;
    camera::CameraSource* source_ = nullptr;
    StereoCalibration calibration_;
    detect::BallDetector detector_;
    detect::BallDetections detections_;
    predict::FlashedTunnels tunnels_;
    track::TrackSet tracks_;
    track::BallChoice choice_;
    TableQuery query_;  // the fastest feasible alternative to a commit that eq. (1) may reject
    AimSender aims_;
    FrameRecorder* recorder_ = nullptr;
    double clock_offset_ = 0.0;  // added to a frame's capture time (replay: recording -> now)
    bool clock_mapped_ = false;
    camera::FrameScreen screen_;
    camera::FrameVerdict rejecting_ = camera::FrameVerdict::kAccept;  // the run of rejected frames under way
    std::uint64_t rejected_run_ = 0;
    int frames_since_search_ = 0;
    bool recording_track_ = false;  // the recorder was told a track started
    std::uint64_t overflow_logged_ = 0;  // tracks_.start_overflow at the last log line about it
    double overflow_log_time_ = -1e9;
    camera::CameraStatus last_status_ = camera::CameraStatus::kOk;
    double next_open_attempt_ = 0.0;
    std::uint32_t serial_ = 0;
};

}  // namespace parry::daemon
