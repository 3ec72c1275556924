#pragma once
// The balls in flight: up to kMaxTracks tracks, each with its own InterceptTracker (fit, dome
// crossings, commit state), fed by the detections of every frame (detect::BallDetections).
//
//   TrackSet tracks(cell.perception, tunnels);                 // start-up: no allocation after this
//   const int n = tracks.window_centres(centres);              // where the detector looks
//   detector.detect_all(frame, centres, full_search ? 0 : n, detections);
//   tracks.on_frame(detections, captured);                     // associate, start, feed, confirm
//   for each slot: if (tracks.ending(slot, captured, &detector, why)) { ...log...; tracks.end(slot); }
//
// Rules:
//   * Association: each frame's detections go to the tracks by the least-cost assignment
//     (track/association.hpp). A track with a converged fit predicts its ball at the frame's time;
//     the cost is the squared Mahalanobis distance of the detection under the fit's position
//     covariance plus the detection's, gated at kGateChiSquare (chi-square, 3 degrees of freedom,
//     99.9 %: a true ball falls outside once in a thousand frames, an outlier a few sigma off
//     is refused). Before a fit a track guesses constant velocity from its last two detections
//     (its last position with one) and gates at kGuessRadius plus, with one detection,
//     kMaxBallSpeed times the time since it; that distance is scaled onto the same chi-square
//     scale, so the one assignment weighs both kinds of track alike.
//   * Start: a detection no track takes starts a tentative track in a free slot; with none free
//     it is counted (start_overflow) and dropped: a live track is never displaced.
//   * Confirm: a tentative track is confirmed at the first converged fit (which needs
//     perception.min_observations detections) whose speed is at least kMinThrowSpeed and whose
//     observations are kMinInlierFraction inliers of the robust fit: a thrown ball. A
//     ball-coloured object of the scene fits at rest (or is dropped by the detector's static
//     rule first), a flickering or jumping blob fits with outliers, or never gathers enough
//     detections inside the gate. Only confirmed tracks may move the arm.
//   * End: kTrackLost of capture time without a detection; a confirmed track whose fitted ball
//     has passed D_i (the frame's time is past the predicted inner crossing), or whose fitted
//     ball is out of the camera's view; a tentative track not confirmed after kConfirmWithin
//     times perception.min_observations detections (its slot is freed for the next ball).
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
    kLost = 0,       // kTrackLost without a detection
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
    bool updated = false;       // took a detection in the newest frame
    // The perception module's per-ball decisions (reset at the start):
    bool handed_over = false;  // commit-once: its commit went to the control thread
    bool aim_too_late = false;  // continuous: the aim search found its newest offered fit too late
    predict::InterceptTracker tracker;

    [[nodiscard]] bool live() const { return state != TrackState::kFree; }
    [[nodiscard]] bool confirmed() const { return state == TrackState::kConfirmed; }
};

class TrackSet {
public:
    static constexpr int kMaxTracks = kMaxAssociationTracks;
    static constexpr double kGateChiSquare = 16.27;  // chi-square, 3 dof, 99.9 %
    static constexpr double kGuessRadius = 0.10;     // m: gravity over a few frames plus detection noise
    static constexpr double kMaxBallSpeed = 25.0;    // m/s: faster than a hand or a launcher throws
    static constexpr double kMinThrowSpeed = 2.0;    // m/s: a thrown ball that reaches the arm in time
    static constexpr double kMinInlierFraction = 0.9;
    static constexpr int kConfirmWithin = 2;         // x min_observations detections to be confirmed
    static constexpr double kTrackLost = 0.1;        // s without a detection and the track ends

    TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels);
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
    TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels, std::index_sequence<kSlots...>)
        : config_(config), tunnels_(tunnels), tracks_{((void)kSlots, Track(config, tunnels))...} {}
    [[nodiscard]] bool predict_fitted(const Track& track, double time, Eigen::Vector3d& position,
                                      Eigen::Matrix3d& covariance) const;
    void start(const detect::BallDetection& d, double time);
    void feed(Track& track, const detect::BallDetection& d, double time);

    PerceptionConfig config_;
    const predict::TunnelTable& tunnels_;
    Track tracks_[kMaxTracks];
    std::uint32_t next_id_ = 1;
};

}  // namespace parry::track
