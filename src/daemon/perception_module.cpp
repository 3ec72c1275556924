#include "daemon/perception_module.hpp"

#include "predict/fitted_path.hpp"

#include <cmath>
#include <cstdio>

namespace parry::daemon {

namespace {
constexpr double kFrameWait = 0.02;  // s, one next() at most: Run() returns to check `stop`
constexpr double kTrackLost = 0.1;   // s without a detection and the track is dropped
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
                                   const execute::MotionCertifier& certifier, SharedStatus& shared)
    : cell_(cell),
      table_(table),
      commits_(commits),
      shared_(shared),
      tunnels_(table),
      tracker_(cell.perception, tunnels_),
      query_(table),
      aims_(cell, table, certifier, aims, shared, log_) {}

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

void PerceptionModule::lose_track(double now, const char* why) {
    if (!tracking_) return;
    tracking_ = false;
    shared_.ball_tracked.store(false, std::memory_order_release);
    if (recorder_ != nullptr) recorder_->track_ended();
    const predict::InterceptPlan& plan = tracker_.plan();
    // The refined prediction at the track's end is the best estimate of the true path.
    const bool misses = plan.committed && plan.committed_misses;
    if (misses) shared_.commits_would_miss.fetch_add(1, std::memory_order_relaxed);
    log_text(log_, LogLevel::kInfo, now, "track lost (%s) after %d frames: %s%s", why, plan.frames,
             predict::track_status_name(plan.status), misses ? ", the refined path misses the plate" : "");
}

bool PerceptionModule::screen(const StereoFrameView& frame, double now) {
    const camera::FrameCheck c =
        screen_.check(frame.sequence, frame.capture_time, now, camera::frame_fingerprint(frame));
    constexpr auto r = std::memory_order_relaxed;
    shared_.camera_frames.fetch_add(1, r);
    if (c.dropped > 0) {
        shared_.camera_dropped.fetch_add(c.dropped, r);
        log_text(log_, LogLevel::kWarning, now, "camera: %llu frames dropped before frame %llu", ull(c.dropped),
                 ull(frame.sequence));
    }
    if (!c.fed()) {
        (c.verdict == camera::FrameVerdict::kFrozen  ? shared_.camera_frozen
         : c.verdict == camera::FrameVerdict::kStale ? shared_.camera_stale
                                                     : shared_.camera_off_clock)
            .fetch_add(1, r);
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
        (c.verdict == camera::FrameVerdict::kJump ? shared_.camera_jumps : shared_.camera_clock_steps).fetch_add(1, r);
        log_text(log_, LogLevel::kWarning, now, "camera: frame %llu %s: %+.3f s off its sequence number, track reset",
                 ull(frame.sequence), camera::frame_verdict_name(c.verdict), c.time_error);
        lose_track(now, camera::frame_verdict_name(c.verdict));
        clock_mapped_ = false;  // a foreign clock is mapped to now again
    }
    return true;
}

void PerceptionModule::Run() {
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
        if (tracking_ && now - last_detection_ > kTrackLost) lose_track(now, "no frames");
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
        if (tracking_ && now - last_detection_ > kTrackLost) lose_track(now, "no usable frames");
        return;
    }
    if (foreign_clock(cell_.camera) && !clock_mapped_) {
        clock_offset_ = now - frame.capture_time;
        clock_mapped_ = true;
    }
    const double captured = frame.capture_time + clock_offset_;
    shared_.perception_frame_time.store(captured, std::memory_order_release);

    const detect::BallDetection d = detector_.detect(frame, tracking_ ? &last_position_ : nullptr);
    const bool intact = source_->intact(frame);
    source_->done(frame);
    const double detected = monotonic_now();
    shared_.frame_processing.record(to_ns(detected - now));
    if (d.status != detect::DetectionStatus::kOk || !intact) {
        if (tracking_ && captured - last_detection_ > kTrackLost)
            lose_track(detected, detect::detection_status_name(d.status));
        return;
    }
    // Frames with a ball but further apart than the fit may bridge (a burst of drops on a
    // source that does not time out meanwhile): the track ends, this detection starts the next.
    if (tracking_ && captured - last_detection_ > kTrackLost) lose_track(detected, "frame gap");
    if (!tracking_) {
        tracker_.reset();
        aims_.reset();
        tracking_ = true;
        handed_over_ = false;
        shared_.ball_tracked.store(true, std::memory_order_release);
        if (recorder_ != nullptr) recorder_->track_started();
    }
    last_detection_ = captured;
    last_position_ = d.position_base;
    fit::Observation observation;
    observation.t = captured;
    observation.p = d.position_base;
    observation.covariance = d.covariance_base;
    const predict::InterceptPlan& plan = tracker_.on_observation(observation);
    if (cell_.perception.mode == InterceptMode::kContinuous) {
        shared_.fit.record(to_ns(monotonic_now() - detected));
        aim(plan, captured, now);
        return;
    }
    // Waiting for the deadline is waiting for frames: when the ball will be out of view at the
    // next one, this frame is the last word.
    if (!plan.committed && plan.status == predict::TrackStatus::kTracking &&
        !in_view_at(captured + 1.0 / cell_.camera.fps)) {
        (void)tracker_.commit_last_view(captured);
    }
    const double fitted = monotonic_now();
    shared_.fit.record(to_ns(fitted - detected));
    if (plan.committed && !handed_over_) hand_over(plan, captured, now, fitted - now);
}

bool PerceptionModule::in_view_at(double t) const {
    const Eigen::Vector3d world = predict::FittedPath(tracker_.predictor(), tracker_.estimate()).position(t);
    return detector_.sees(tunnels_.T_world_base().inverse() * world);
}

void PerceptionModule::aim(const predict::InterceptPlan& plan, double capture_time, double received_at) {
    if (plan.status == predict::TrackStatus::kRejectedObservation || plan.fit != fit::FitStatus::kOk ||
        plan.locate != LocateStatus::kFound) {
        return;
    }
    AimPrediction p;
    p.estimate = &tracker_.estimate();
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
    if (table::is_trajectory(plan.trajectory_id) && std::isfinite(plan.ball_at_shield_time)) {
        p.table.record = table_.trajectory(plan.trajectory_id);
        p.table.points = p.table.record != nullptr ? table_.control_points(*p.table.record) : nullptr;
        p.table.ball_time = plan.ball_at_shield_time;
    }
    aims_.on_prediction(p);
}

void PerceptionModule::hand_over(const predict::InterceptPlan& plan, double capture_time, double received_at,
                                 double work_s) {
    handed_over_ = true;
    switch (plan.reason) {
        case predict::CommitReason::kConfident:
            shared_.commits_confident.fetch_add(1, std::memory_order_relaxed);
            break;
        case predict::CommitReason::kCovers: shared_.commits_covers.fetch_add(1, std::memory_order_relaxed); break;
        case predict::CommitReason::kDeadline: shared_.commits_deadline.fetch_add(1, std::memory_order_relaxed); break;
        case predict::CommitReason::kLastView: shared_.commits_last_view.fetch_add(1, std::memory_order_relaxed); break;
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
            committed, predict::FittedPath(tracker_.predictor(), tracker_.estimate()), ready_at);
        c.alternative.ball_at_shield_time -= capture_time;  // as ball_at_shield: path time after the observation
    }
    shared_.ball_tracked.store(false, std::memory_order_release);  // the commit carries the track on
    LogRecord r;
    r.kind = LogKind::kPrediction;
    r.level = LogLevel::kInfo;
    r.time = received_at;
    r.payload.prediction = {c.serial, c.status, c.ball_at_shield, work_s};
    std::snprintf(r.text, sizeof r.text, "camera fit: %d frames, %s commit, cells %d/%d trajectory %u", plan.frames,
                  predict::commit_reason_name(plan.reason), c.outer_cell, c.inner_cell, c.trajectory_id);
    (void)log_.try_push(r);
    if (!commits_.try_push(c))
        log_text(log_, LogLevel::kWarning, received_at, "perception: commit ring full, intercept dropped");
}

}  // namespace parry::daemon
