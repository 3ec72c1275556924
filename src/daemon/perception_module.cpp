#include "daemon/perception_module.hpp"

#include "predict/fitted_path.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace parry::daemon {

namespace {
constexpr double kFrameWait = 0.02;  // s, one next() at most: Run() returns to check `stop`
static_assert(track::TrackSet::kMaxTracks == ctl::kMaxLiveTracks, "parryctl shows every live track");
unsigned long long ull(std::uint64_t v) { return static_cast<unsigned long long>(v); }
// A recording, and a lock-step simulator's frames (simulated time until parryd follows the sim
// clock), are taken as captured now at their first frame; other sources are on parryd's clock.
bool foreign_clock(const CameraConfig& camera) {
    return camera.source == CameraSourceKind::kReplay || (camera.source == CameraSourceKind::kShm && camera.lockstep);
}
const char* rejection_reason(camera::FrameVerdict v) {
    switch (v) {
        case camera::FrameVerdict::kFrozen: return "same image again";
        case camera::FrameVerdict::kStale: return "time behind its sequence";
        case camera::FrameVerdict::kOffClock: return "capture time off parryd's clock";
        default: return "?";
    }
}
}  // namespace

PerceptionModule::PerceptionModule(const CellConfig& cell, const TableView& table, CommitRing& commits, AimRing& aims,
                                   const execute::MotionCertifier& certifier, Handoffs& handoffs)
    : cell_(cell),
      table_(table),
      commits_(commits),
      handoffs_(handoffs),
      tunnels_(table),
      tracks_(cell.perception, tunnels_, 1.0 / cell.camera.fps),
      query_(table),
      aims_(cell, table, certifier, aims, handoffs, log_) {}

bool PerceptionModule::init(char* why, std::size_t why_capacity) {
    ErrorText error;
    if (load_stereo_calibration(cell_.camera, calibration_, error) != CalibrationStatus::kOk) {
        std::snprintf(why, why_capacity, "camera calibration: %s", error.c_str());
        return false;
    }
    if (!detector_.init(cell_.camera, calibration_, cell_.ball_radius, error)) {
        std::snprintf(why, why_capacity, "ball detector: %s", error.c_str());
        return false;
    }
    screen_.configure(1.0 / cell_.camera.fps, !foreign_clock(cell_.camera));
    return true;
}

bool PerceptionModule::open_source(char* why, std::size_t why_capacity) {
    ErrorText error;
    source_ = camera::open_camera_source(cell_.camera, sources_, error);
    if (source_ == nullptr) {
        std::snprintf(why, why_capacity, "%s", error.c_str());
        return false;
    }
    std::snprintf(why, why_capacity, "%s", source_ == &sources_.v4l2 ? sources_.v4l2.warnings() : "");
    return true;
}

void PerceptionModule::end_track(int slot, track::TrackEnd why, double now, const char* lost_cause) {
    const track::Track& t = tracks_.track(slot);
    const predict::InterceptPlan& plan = t.tracker.plan();
    // The refined prediction at the track's end is the best estimate of the true path.
    const bool misses = t.handed_over && plan.committed && plan.committed_misses;
    if (misses) ++counters_.commits_would_miss;
    // Tentative tracks (clutter, mostly) end unlogged: tracks-started counts them.
    if (t.confirmed()) {
        log_text(log_, LogLevel::kInfo, now, "track lost (%s) #%u after %d frames: %s%s",
                 why == track::TrackEnd::kLost ? lost_cause : track::track_end_name(why), t.id, plan.frames,
                 predict::track_status_name(plan.status), misses ? ", the refined path misses the plate" : "");
    }
    tracks_.end(slot);
}

void PerceptionModule::end_due(double time, double now, const char* lost_cause) {
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        track::TrackEnd why;
        if (tracks_.ending(slot, time, &detector_, why)) end_track(slot, why, now, lost_cause);
    }
}

void PerceptionModule::end_all(double now, const char* why) {
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        if (tracks_.track(slot).live()) end_track(slot, track::TrackEnd::kLost, now, why);
    }
}

void PerceptionModule::publish_tracks() {
    LiveTrack live[LiveTracks::kCapacity];
    int n = 0;
    bool tracked = false;
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        const track::Track& t = tracks_.track(slot);
        if (!t.live()) continue;
        const predict::InterceptPlan& plan = t.tracker.plan();
        const bool crosses = plan.fit == fit::FitStatus::kOk && plan.locate == LocateStatus::kFound;
        const bool continuous = cell_.perception.mode == InterceptMode::kContinuous;
        live[n].id = t.id;
        live[n].confirmed = t.confirmed();
        live[n].aimed = continuous ? t.id == choice_.current() : t.handed_over;
        live[n].frames = t.detections;
        live[n].reaches_inner = crosses ? plan.crossings.inner.time : std::numeric_limits<double>::quiet_NaN();
        ++n;
        // Commit-once: the commit carries its track on (a withheld one has no intercept to wait for).
        tracked = tracked || (t.confirmed() && (continuous || !(t.handed_over || t.commit_withheld)));
    }
    handoffs_.live_tracks.publish(live, n);
    handoffs_.ball_tracked.store(tracked, std::memory_order_release);
    if (recorder_ != nullptr && recording_track_ != (n > 0)) {
        recording_track_ = n > 0;
        if (recording_track_) {
            recorder_->track_started();
        } else {
            recorder_->track_ended();
        }
    }
}

bool PerceptionModule::screen(const StereoFrameView& frame, double now) {
    const camera::FrameCheck c =
        screen_.check(frame.sequence, frame.capture_time, now, camera::frame_fingerprint(frame));
    ++counters_.camera_frames;
    if (c.dropped > 0) {
        counters_.camera_frames_dropped += c.dropped;
        log_text(log_, LogLevel::kWarning, now, "camera: %llu frames dropped before frame %llu", ull(c.dropped),
                 ull(frame.sequence));
    }
    if (!c.fed()) {
        ++(c.verdict == camera::FrameVerdict::kFrozen  ? counters_.camera_frames_frozen
           : c.verdict == camera::FrameVerdict::kStale ? counters_.camera_frames_stale
                                                       : counters_.camera_frames_off_clock);
        if (c.verdict != rejecting_) {
            rejecting_ = c.verdict;
            rejected_run_ = 0;
            log_text(log_, LogLevel::kWarning, now, "camera: frame %llu %s (%s, %+.3f s): kept from the fit",
                     ull(frame.sequence), camera::frame_verdict_name(c.verdict), rejection_reason(c.verdict),
                     c.time_error);
        }
        ++rejected_run_;
        return false;
    }
    if (rejecting_ != camera::FrameVerdict::kAccept) {
        log_text(log_, LogLevel::kNotice, now, "camera: %llu %s frames until frame %llu", ull(rejected_run_),
                 camera::frame_verdict_name(rejecting_), ull(frame.sequence));
        rejecting_ = camera::FrameVerdict::kAccept;
    }
    if (c.resets_track()) {
        ++(c.verdict == camera::FrameVerdict::kJump ? counters_.camera_time_jumps : counters_.camera_clock_steps);
        log_text(log_, LogLevel::kWarning, now, "camera: frame %llu %s: %+.3f s off its sequence number, track reset",
                 ull(frame.sequence), camera::frame_verdict_name(c.verdict), c.time_error);
        end_all(now, camera::frame_verdict_name(c.verdict));
        publish_tracks();
        clock_mapped_ = false;  // a foreign clock is mapped to now again
    }
    return true;
}

void PerceptionModule::cycle() {
    if (source_ == nullptr) {
        const double now = monotonic_now();
        char why[200];
        if (now >= next_open_attempt_) {
            next_open_attempt_ = now + 0.5;
            if (open_source(why, sizeof why)) log_text(log_, LogLevel::kNotice, now, "camera: opened");
        }
        if (source_ == nullptr) {
            const timespec pause{0, 20000000};
            ::nanosleep(&pause, nullptr);
            return;
        }
    }
    StereoFrameView frame;
    const camera::CameraStatus status = source_->next(frame, kFrameWait);
    const double now = monotonic_now();
    if (status != camera::CameraStatus::kOk) {
        if (status != camera::CameraStatus::kTimeout && status != last_status_) {
            log_text(log_, status == camera::CameraStatus::kReplaced ? LogLevel::kNotice : LogLevel::kError, now,
                     "camera: %s: %s", camera::camera_status_name(status), source_->error().c_str());
        }
        last_status_ = status;
        end_due(now, now, "no frames");
        publish_tracks();
        if (status != camera::CameraStatus::kTimeout) {
            const timespec pause{0, 10000000};  // a failed source: do not spin
            ::nanosleep(&pause, nullptr);
        }
        return;
    }
    if (last_status_ != camera::CameraStatus::kOk) log_text(log_, LogLevel::kNotice, now, "camera: frames again");
    last_status_ = status;
    if (recorder_ != nullptr) recorder_->capture(frame, *source_);
    if (!screen(frame, now)) {
        source_->done(frame);
        end_due(now, now, "no usable frames");
        publish_tracks();
        return;
    }
    if (foreign_clock(cell_.camera) && !clock_mapped_) {
        clock_offset_ = now - frame.capture_time;
        clock_mapped_ = true;
    }
    const double captured = frame.capture_time + clock_offset_;
    handoffs_.perception_frame_time.store(captured, std::memory_order_release);

    Eigen::Vector3d centres[track::TrackSet::kMaxTracks];
    const int live = tracks_.window_centres(centres);
    const bool search = live == 0 || ++frames_since_search_ >= kSearchEvery;
    if (search) frames_since_search_ = 0;
    detector_.detect_all(frame, centres, search ? 0 : live, detections_);
    const bool intact = source_->intact(frame);
    source_->done(frame);
    const double detected = monotonic_now();
    frame_processing_.record(to_ns(detected - now));
    if (!intact) detections_.count = 0;
    if (detections_.overflow > 0) counters_.detections_overflow += static_cast<std::uint64_t>(detections_.overflow);
    // Tracks whose end has come by this frame's time end first, so a detection after a gap the
    // fit may not bridge (a burst of drops on a source that does not time out) starts a new track.
    end_due(captured, detected,
            detections_.count > 0 ? "frame gap" : detect::detection_status_name(detections_.status));
    tracks_.on_frame(detections_, captured);
    counters_.tracks_started = tracks_.started;
    counters_.tracks_confirmed = tracks_.confirmed;
    counters_.tracks_overflow = tracks_.start_overflow;
    // One line a second at most: a scene full of ball-coloured blobs would flood the log.
    if (tracks_.start_overflow != overflow_logged_ && detected - overflow_log_time_ >= 1.0) {
        overflow_log_time_ = detected;
        log_text(log_, LogLevel::kWarning, detected, "perception: %llu detections found no free track (capacity %d)",
                 ull(tracks_.start_overflow - overflow_logged_), track::TrackSet::kMaxTracks);
        overflow_logged_ = tracks_.start_overflow;
    }
    const double fitted = monotonic_now();
    bool fed = false;  // the fit timing counts frames that fed a track, as it counts observations
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) fed = fed || tracks_.track(slot).updated;
    if (cell_.perception.mode == InterceptMode::kContinuous) {
        publish_tracks();
        if (fed) fit_.record(to_ns(fitted - detected));
        choose_and_aim(captured, now);
        publish_tracks();
        return;
    }
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        track::Track& t = tracks_.track(slot);
        if (t.confirmed() && t.updated) commit_once(t, captured, now, monotonic_now() - now);
    }
    if (fed) fit_.record(to_ns(monotonic_now() - detected));
    publish_tracks();
}

void PerceptionModule::commit_once(track::Track& track, double captured, double received_at, double work_s) {
    const predict::InterceptPlan& plan = track.tracker.plan();
    // Waiting for the deadline is waiting for frames: when the ball will be out of view at the
    // next one, this frame is the last word.
    if (!plan.committed && plan.status == predict::TrackStatus::kTracking &&
        !in_view_at(track, captured + 1.0 / cell_.camera.fps)) {
        (void)track.tracker.commit_last_view(captured);
    }
    if (!plan.committed || track.handed_over || track.commit_withheld) return;
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        const track::Track& other = tracks_.track(slot);
        if (other.live() && other.handed_over) {
            track.commit_withheld = true;  // once: the log line below is its only word
            log_text(log_, LogLevel::kNotice, received_at,
                     "track %u committed while track %u's intercept runs: not handed over", track.id, other.id);
            return;
        }
    }
    hand_over(track, captured, received_at, work_s);
}

bool PerceptionModule::in_view_at(const track::Track& track, double t) const {
    const Eigen::Vector3d world =
        predict::FittedPath(track.tracker.predictor(), track.tracker.estimate()).position(t);
    return detector_.sees(tunnels_.T_world_base().inverse() * world);
}

void PerceptionModule::choose_and_aim(double captured, double received_at) {
    track::BallCandidate candidates[track::TrackSet::kMaxTracks];
    int n = 0;
    for (int slot = 0; slot < track::TrackSet::kMaxTracks; ++slot) {
        const track::Track& t = tracks_.track(slot);
        const predict::InterceptPlan& plan = t.tracker.plan();
        if (!t.confirmed() || plan.fit != fit::FitStatus::kOk || plan.locate != LocateStatus::kFound ||
            !(plan.crossings.inner.time > captured)) {
            continue;
        }
        candidates[n++] = {t.id, plan.crossings.inner.time, t.aim_too_late};
    }
    const std::uint32_t chosen = choice_.choose(candidates, n);
    for (int slot = 0; slot < track::TrackSet::kMaxTracks && chosen != 0; ++slot) {
        track::Track& t = tracks_.track(slot);
        if (t.id == chosen && t.live() && t.updated) aim(t, captured, received_at);
    }
}

void PerceptionModule::aim(track::Track& track, double capture_time, double received_at) {
    const predict::InterceptPlan& plan = track.tracker.plan();
    if (plan.status == predict::TrackStatus::kRejectedObservation) return;
    AimPrediction p;
    p.estimate = &track.tracker.estimate();
    p.from = plan.crossings.outer.time;
    p.until = plan.crossings.inner.time;
    p.crossing = plan.crossings.inner.point;
    // The larger of the two crossings' uncertainties (each covariance is rank 2, in its face:
    // half its trace is the mean variance across the path).
    p.lateral_sigma = std::sqrt(
        0.5 * std::max(plan.crossings.outer.point_covariance.trace(), plan.crossings.inner.point_covariance.trace()));
    p.observed_at = capture_time;
    p.received_at = received_at;
    p.frames = plan.frames;
    p.ball = track.id;
    if (table::is_trajectory(plan.trajectory_id) && std::isfinite(plan.ball_at_shield_time)) {
        p.table.record = table_.trajectory(plan.trajectory_id);
        p.table.points = p.table.record != nullptr ? table_.control_points(*p.table.record) : nullptr;
        p.table.ball_time = plan.ball_at_shield_time;
    }
    track.aim_too_late = aims_.on_prediction(p) == predict::AimDecision::kTooLate;
}

void PerceptionModule::hand_over(track::Track& track, double capture_time, double received_at,
                                 double work_s) {
    const predict::InterceptPlan& plan = track.tracker.plan();
    track.handed_over = true;
    switch (plan.reason) {
        case predict::CommitReason::kConfident: ++counters_.commits_confident; break;
        case predict::CommitReason::kCovers: ++counters_.commits_covers; break;
        case predict::CommitReason::kDeadline: ++counters_.commits_deadline; break;
        case predict::CommitReason::kLastView: ++counters_.commits_last_view; break;
        case predict::CommitReason::kNone: break;
    }
    InterceptCommit c;
    c.serial = ++serial_;
    c.status = AnswerStatus::kTrajectory;
    c.trajectory_id = plan.committed_trajectory_id;
    c.outer_cell = plan.committed_outer_cell;
    c.inner_cell = plan.committed_inner_cell;
    c.observed_at = capture_time;
    c.received_at = received_at;
    // Path time from the observation, as the control thread's eq. (1) reads it.
    c.ball_at_shield = plan.committed_ball_at_shield_time - capture_time;
    c.T_d = received_at - capture_time;
    c.query_s = work_s;
    // The alternatives are searched only when the own trajectory starts too late: the search
    // marches the drag path once per candidate (up to 80).
    const double ready_at = monotonic_now() + cell_.egm.lookahead;
    if (!(ready_at <= plan.committed_latest_start)) {
        TableAnswer committed;
        committed.status = AnswerStatus::kTrajectory;
        committed.trajectory_id = c.trajectory_id;
        committed.location.status = LocateStatus::kFound;
        committed.location.outer_cell = c.outer_cell;
        committed.location.inner_cell = c.inner_cell;
        committed.location.outer.time = plan.crossings.outer.time;
        c.alternative = query_.fastest_alternative(
            committed, predict::FittedPath(track.tracker.predictor(), track.tracker.estimate()), ready_at);
        c.alternative.ball_at_shield_time -= capture_time;  // as ball_at_shield: path time after the observation
    }
    LogRecord r;
    r.kind = LogKind::kPrediction;
    r.level = LogLevel::kInfo;
    r.time = received_at;
    r.payload.prediction = {c.serial, c.status, c.ball_at_shield, work_s};
    std::snprintf(r.text, sizeof r.text, "camera fit: %d frames, %s commit, cells %d/%d trajectory %u, track %u", plan.frames,
                  predict::commit_reason_name(plan.reason), c.outer_cell, c.inner_cell, c.trajectory_id, track.id);
    (void)log_.try_push(r);
    if (!commits_.try_push(c))
        log_text(log_, LogLevel::kWarning, received_at, "perception: commit ring full, intercept dropped");
}

}  // namespace parry::daemon
