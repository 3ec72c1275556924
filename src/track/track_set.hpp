#pragma once
// The balls in flight: up to kMaxTracks tracks, each with its own InterceptTracker (fit, dome
// crossings, commit state), fed by the detections of every frame (detect::BallDetections).
//
//   TrackSet tracks(cell.perception, tunnels, 1.0 / cell.camera.fps);  // start-up: no allocation after
//   const int n = tracks.window_centres(centres);                       // where the detector looks
//   detector.detect_all(frame, centres, full_search ? 0 : n, detections);
//   for each slot: if (tracks.ending(slot, captured, &detector, why)) { ...log...; tracks.end(slot); }
//   tracks.on_frame(detections, captured);                              // associate, start, feed, confirm
//
// Rules:
//   * Association: each frame's detections go to the tracks by the least-cost assignment
//     (track/association.hpp). A track with a converged fit predicts its ball at the frame's
//     time; the cost is the squared Mahalanobis distance of the detection under the fit's
//     position covariance plus the detection's (plus kModelSigma, isotropic), gated at
//     kGateChiSquare (chi-square, 3 degrees of freedom, 99.9 %: a true ball falls outside once
//     in a thousand frames, an outlier a few sigma off is refused). Before a fit a track guesses
//     constant velocity from its last two detections (its last position with one) and may miss
//     by kGuessRadius plus, with one detection, kMaxBallSpeed times the time since it; the same
//     chi-square gate then applies with the guess's covariance (from the detections it
//     extrapolates) plus the new detection's plus that radius as a sphere whose edge is on the
//     gate: a stereo pair's depth noise at 10 m is tens of cm, far more than a frame's flight.
//   * Start: a detection no track takes starts a tentative track in a free slot; with none free
//     it is counted (start_overflow) and dropped: a live track is never displaced.
//   * Confirm: a tentative track is confirmed at the first converged fit (which needs
//     perception.min_observations detections) whose speed is at least kMinThrowSpeed and
//     outside the fit's velocity uncertainty at the kGateChiSquare level, and whose
//     observations are kMinInlierFraction inliers of the robust fit: a thrown ball. A
//     ball-coloured object of the scene fits at rest (or the detector's static rule drops it
//     first), a flickering or jumping blob fits with outliers or never gathers enough
//     detections inside the gate. Only confirmed tracks may move the arm.
//   * End: a confirmed track after kTrackLost of capture time without a detection, a tentative
//     one after kTentativeLostFrames frame intervals (a thrown ball is seen in every frame; a
//     blob that comes and goes must not hold a slot a ball entering the view needs). A
//     confirmed track whose fitted ball has passed D_i (the frame's time kTrackLost past the
//     predicted inner crossing: the prediction jitters about the true crossing, and a ball
//     still seen before D_i must not end its track and start a second one, a new ball to the
//     aim), or whose fitted ball is out of the camera's view while the last frame did not see
//     it (the view's edge alone could cut a track short the same way). A tentative track not
//     confirmed after kConfirmWithin times perception.min_observations detections (its slot is
//     freed for the next ball).
// Track ids are 1, 2, ... across the run: a new id is a new ball (AimPrediction::ball).
// Fixed capacity, no allocation, no I/O.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "detect/ball_detection.hpp"
#include "detect/ball_detector.hpp"
#include "parry/cell_config.hpp"
#include "predict/intercept_tracker.hpp"
#include "track/association.hpp"

namespace parry::track {

enum class TrackState : std::uint8_t { kFree = 0, kTentative, kConfirmed };
[[nodiscard]] const char* track_state_name(TrackState state);

enum class TrackEnd : std::uint8_t {
    kLost = 0,       // no detection for too long (kTrackLost, tentative: kTentativeLostFrames)
    kPassed,         // the fitted ball is past D_i
    kLeftView,       // the fitted ball is outside the camera's view
    kNotConfirmed,   // tentative for too many detections
};
[[nodiscard]] const char* track_end_name(TrackEnd end);

struct Track {
    explicit Track(const PerceptionConfig& config, const predict::TunnelTable& tunnels) : tracker(config, tunnels) {}

    std::uint32_t id = 0;  // 1, 2, ... across the run; 0 while free
    TrackState state = TrackState::kFree;
    int detections = 0;  // associated so far (each one fed to the tracker)
    double first_seen = 0.0;  // s, capture time of its first detection
    double last_seen = 0.0;
    double previous_seen = 0.0;
    Eigen::Vector3d last_position = Eigen::Vector3d::Zero();  // base frame
    Eigen::Vector3d previous_position = Eigen::Vector3d::Zero();
    Eigen::Matrix3d last_covariance = Eigen::Matrix3d::Zero();  // m^2, the detections'
    Eigen::Matrix3d previous_covariance = Eigen::Matrix3d::Zero();
    bool updated = false;       // took a detection in the newest frame
    // The perception module's per-ball decisions (reset at the start):
    bool handed_over = false;  // commit-once: its commit went to the control thread
    bool commit_withheld = false;  // commit-once: it committed while another track's intercept ran
    bool aim_too_late = false;  // continuous: the aim search found its newest offered fit too late
    predict::InterceptTracker tracker;

    [[nodiscard]] bool live() const { return state != TrackState::kFree; }
    [[nodiscard]] bool confirmed() const { return state == TrackState::kConfirmed; }
};

class TrackSet {
public:
    static constexpr int kMaxTracks = kMaxAssociationTracks;
    static constexpr double kGateChiSquare = 16.27;  // chi-square, 3 dof, 99.9 %
    // m: the drag model's own error (spin, the drag coefficient's spread) and a young fit's
    // linearisation move the ball this far off its predicted point within a frame or two.
    static constexpr double kModelSigma = 0.02;
    static constexpr double kGuessRadius = 0.10;     // m: gravity over a few frames plus detection noise
    static constexpr double kMaxBallSpeed = 25.0;    // m/s: faster than a hand or a launcher throws
    static constexpr double kMinThrowSpeed = 3.0;    // m/s: a ball from 3 m off reaches the arm within 1 s
    // A ball's fit has an odd outlier frame (blur, a partial occlusion); an erratic blob's many.
    static constexpr double kMinInlierFraction = 0.75;
    static constexpr int kConfirmWithin = 2;         // x min_observations detections to be confirmed
    static constexpr double kTrackLost = 0.1;        // s without a detection and a confirmed track ends
    static constexpr int kTentativeLostFrames = 3;   // frame intervals without one and a tentative track ends

    // `frame_interval`: s between the camera's frames.
    TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels, double frame_interval);
    TrackSet(const TrackSet&) = delete;
    TrackSet& operator=(const TrackSet&) = delete;

    // Every track ends (no log: the caller reports what it ends first).
    void clear();
    // The last detections of the live tracks (base frame), where the detector's windows go;
    // returns how many.
    int window_centres(Eigen::Vector3d centres[kMaxTracks]) const;
    // One frame: `time` is its capture time on parryd's clock (each detection's own is ignored).
    void on_frame(const detect::BallDetections& detections, double time);
    // Whether the track in `slot` ends at `time` by the rules above, and why. `view`: the
    // detector whose view the fitted ball must stay in (nullptr: no view check).
    [[nodiscard]] bool ending(int slot, double time, const detect::BallDetector* view, TrackEnd& why) const;
    void end(int slot) { tracks_[slot].state = TrackState::kFree; }

    [[nodiscard]] const Track& track(int slot) const { return tracks_[slot]; }
    [[nodiscard]] Track& track(int slot) { return tracks_[slot]; }
    [[nodiscard]] bool any_confirmed() const;
    [[nodiscard]] int live_count() const;

    // Counts since construction.
    std::uint64_t started = 0;
    std::uint64_t confirmed = 0;
    std::uint64_t start_overflow = 0;  // detections that found no free slot

    // The cost of detection `d` for track `t` at `time` on the chi-square scale (not below
    // kGateChiSquare: outside the gate).
    [[nodiscard]] double cost(const Track& track, const detect::BallDetection& d, double time) const;

private:
    template <std::size_t... kSlots>
    TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels, double frame_interval,
             std::index_sequence<kSlots...>)
        : config_(config),
          tunnels_(tunnels),
          frame_interval_(frame_interval),
          tracks_{((void)kSlots, Track(config, tunnels))...} {}
    [[nodiscard]] bool predict_fitted(const Track& track, double time, Eigen::Vector3d& position,
                                      Eigen::Matrix3d& covariance) const;
    void start(const detect::BallDetection& d, double time);
    void feed(Track& track, const detect::BallDetection& d, double time);

    PerceptionConfig config_;
    const predict::TunnelTable& tunnels_;
    double frame_interval_;
    Track tracks_[kMaxTracks];
    std::uint32_t next_id_ = 1;
};

}  // namespace parry::track
