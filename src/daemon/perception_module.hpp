#pragma once
// The perception module, run by the perception thread: each Run()
// takes the next stereo frame from the camera source [camera] names (waiting up to 20 ms), finds
// the ball (BallDetector: a window around the previous detection while tracking, the full frame
// on acquisition), feeds the observation to the InterceptTracker (drag Gauss-Newton fit, dome
// crossings, commit rule) and, the first time the tracker commits, hands the control thread an
// InterceptCommit through the SPSC ring. It publishes the newest frame's capture time and
// whether a ball is tracked (the perception watchdog's inputs) and times frame processing and
// the fit for `parryctl stats`. A commit whose trajectory starts too late for its ball carries
// the fastest neighbouring trajectory that stops the fitted drag path in time (eq. (1)'s
// fallback, TableQuery::fastest_alternative), as the oracle input's commits do.
//
// Clock: frames carry CLOCK_MONOTONIC capture times (V4L2 timestamps, the simulator's real-time
// shm frames); a paced recording, and a lock-step simulator's frames, are taken as captured now
// at their first frame (its time is mapped to the moment it is read), so T_d = received -
// captured holds for every source.
// Every frame passes camera::FrameScreen first (frame_screen.hpp): dropped frames are counted
// and the track goes on with the frames there are; a frozen frame (the same image again) and a
// frame whose timestamp went backwards never reach the fit; a forward jump, or a clock stepped
// back for good, resets the track (a foreign clock is mapped anew). Counted in SharedStatus
// (`parryctl status` camera-*), a log line per event (per run of frozen/stale frames).
// In continuous mode (perception.mode) the commit rule does not act: at every fit whose path
// crosses the domes the AimSender decides the first motion and the re-aims, each a certified
// motion sent to the control thread through the AimRing (daemon/aim_sender.hpp); the ball
// stays "tracked" until the track ends, which is when the control thread may end the intercept.
// With a FrameRecorder (parryd --record-frames) every frame the source hands out is copied into
// its ring, and each track of the ball is marked there to be written after it (daemon/frame_recorder.hpp).
// No allocation after open(), no file I/O in Run(); log lines go to an SPSC ring.
#include <cstddef>
#include <cstdint>

#include "camera/frame_screen.hpp"
#include "camera/open_camera.hpp"
#include "daemon/aim_sender.hpp"
#include "daemon/frame_recorder.hpp"
#include "daemon/shared.hpp"
#include "detect/ball_detector.hpp"
#include "parry/cell_config.hpp"
#include "parry/stereo_calibration.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_query.hpp"
#include "predict/intercept_tracker.hpp"

namespace parry::daemon {

class PerceptionModule {
public:
    // `certifier` certifies continuous mode's motions (it must outlive the module).
    PerceptionModule(const CellConfig& cell, const TableView& table, CommitRing& commits, AimRing& aims,
                     const execute::MotionCertifier& certifier, SharedStatus& shared);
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
    void Run();

    [[nodiscard]] LogRing& log() { return log_; }

private:
    void lose_track(double now, const char* why);
    // FrameScreen's verdict on `frame`, counted and logged; true: detect it and feed the fit.
    [[nodiscard]] bool screen(const StereoFrameView& frame, double now);
    void hand_over(const predict::InterceptPlan& plan, double capture_time, double received_at, double work_s);
    // Continuous mode: the first motion or a re-aim for this fit, if the ReaimPlanner says so.
    void aim(const predict::InterceptPlan& plan, double capture_time, double received_at);
    // Whether the fitted flight puts the whole ball inside both images at capture time t.
    [[nodiscard]] bool in_view_at(double t) const;

    const CellConfig& cell_;
    const TableView& table_;
    CommitRing& commits_;
    SharedStatus& shared_;
    LogRing log_;
    camera::CameraSources sources_;
    camera::CameraSource* source_ = nullptr;
    StereoCalibration calibration_;
    detect::BallDetector detector_;
    predict::FlashedTunnels tunnels_;
    predict::InterceptTracker tracker_;
    TableQuery query_;  // the fastest feasible alternative to a commit that eq. (1) may reject
    AimSender aims_;
    FrameRecorder* recorder_ = nullptr;
    double clock_offset_ = 0.0;  // added to a frame's capture time (replay: recording -> now)
    bool clock_mapped_ = false;
    camera::FrameScreen screen_;
    camera::FrameVerdict rejecting_ = camera::FrameVerdict::kAccept;  // the run of rejected frames under way
    std::uint64_t rejected_run_ = 0;
    bool tracking_ = false;
    bool handed_over_ = false;
    double last_detection_ = 0.0;
    Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();
    camera::CameraStatus last_status_ = camera::CameraStatus::kOk;
    double next_open_attempt_ = 0.0;
    std::uint32_t serial_ = 0;
};

}  // namespace parry::daemon
