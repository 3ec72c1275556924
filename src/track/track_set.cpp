#include "track/track_set.hpp"

#include <cmath>

namespace parry::track {

const char* track_state_name(TrackState state) {
    switch (state) {
        case TrackState::kFree: return "free";
        case TrackState::kTentative: return "tentative";
        case TrackState::kConfirmed: return "confirmed";
    }
    return "?";
}

const char* track_end_name(TrackEnd end) {
    switch (end) {
        case TrackEnd::kLost: return "lost";
        case TrackEnd::kPassed: return "passed D_i";
        case TrackEnd::kLeftView: return "left the view";
        case TrackEnd::kNotConfirmed: return "not confirmed";
    }
    return "?";
}

TrackSet::TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels, double frame_interval)
    : TrackSet(config, tunnels, frame_interval, std::make_index_sequence<kMaxTracks>{}) {}

void TrackSet::clear() {
    for (Track& t : tracks_) t.state = TrackState::kFree;
}

int TrackSet::window_centres(Eigen::Vector3d centres[kMaxTracks]) const {
    int n = 0;
    for (const Track& t : tracks_) {
        if (t.live()) centres[n++] = t.last_position;
    }
    return n;
}

bool TrackSet::any_confirmed() const {
    for (const Track& t : tracks_) {
        if (t.confirmed()) return true;
    }
    return false;
}

int TrackSet::live_count() const {
    int n = 0;
    for (const Track& t : tracks_) n += t.live() ? 1 : 0;
    return n;
}

bool TrackSet::predict_fitted(const Track& track, double time, Eigen::Vector3d& position,
                              Eigen::Matrix3d& covariance) const {
    const fit::TrajectoryEstimate& e = track.tracker.estimate();
    if (track.tracker.plan().fit != fit::FitStatus::kOk || e.status != fit::FitStatus::kOk) return false;
    const double span = time - e.t_ref;
    // The fit's own integration step, so the prediction linearises as the fit does.
    const double step = config_.prediction_step > 0.0 ? config_.prediction_step : 0.005;
    const int steps = static_cast<int>(std::ceil(std::fabs(span) / step));
    if (!(steps <= 1000)) return false;  // a fit far from this frame's time predicts nothing here
    fit::BallTangent y = fit::BallTangent::at_start(e.start);
    if (steps > 0) e.model().advance(span, steps, y);
    position = y.x.p;
    const fit::PointJacobian J = y.position_jacobian();
    covariance = J * e.covariance * J.transpose();
    return true;
}

namespace {

// The squared Mahalanobis distance of `r` under `S`; the gate itself when S is not positive.
double mahalanobis(const Eigen::Vector3d& r, const Eigen::Matrix3d& S, double gate) {
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return gate;
    const double m2 = r.dot(ldlt.solve(r));
    return std::isfinite(m2) ? m2 : gate;
}

}  // namespace

double TrackSet::cost(const Track& track, const detect::BallDetection& d, double time) const {
    Eigen::Vector3d predicted;
    Eigen::Matrix3d covariance;
    if (predict_fitted(track, time, predicted, covariance)) {
        covariance += kModelSigma * kModelSigma * Eigen::Matrix3d::Identity();
        return mahalanobis(d.position_base - predicted, covariance + d.covariance_base, kGateChiSquare);
    }
    // The guess's own noise from the detections it extrapolates (constant velocity: the last
    // one weighs 1 + a, the one before a, a = since / their spacing), and the radius the ball
    // may move off the guess as a spherical term that puts a noiseless detection at `radius`
    // on the gate.
    const double since = time - track.last_seen;
    double radius = kGuessRadius;
    if (track.detections >= 2 && track.last_seen > track.previous_seen) {
        const double a = since / (track.last_seen - track.previous_seen);
        predicted = track.last_position + a * (track.last_position - track.previous_position);
        covariance = (1.0 + a) * (1.0 + a) * track.last_covariance + a * a * track.previous_covariance;
    } else {
        predicted = track.last_position;
        covariance = track.last_covariance;
        radius += kMaxBallSpeed * since;
    }
    covariance += (radius * radius / kGateChiSquare) * Eigen::Matrix3d::Identity();
    return mahalanobis(d.position_base - predicted, covariance + d.covariance_base, kGateChiSquare);
}

void TrackSet::feed(Track& track, const detect::BallDetection& d, double time) {
    track.previous_position = track.last_position;
    track.previous_covariance = track.last_covariance;
    track.previous_seen = track.last_seen;
    track.last_position = d.position_base;
    track.last_covariance = d.covariance_base;
    track.last_seen = time;
    track.updated = true;
    ++track.detections;
    fit::Observation observation;
    observation.t = time;
    observation.p = d.position_base;
    observation.covariance = d.covariance_base;
    const predict::InterceptPlan& plan = track.tracker.on_observation(observation);
    if (track.state != TrackState::kTentative || plan.fit != fit::FitStatus::kOk) return;
    const fit::TrajectoryEstimate& e = track.tracker.estimate();
    // Moving: fast enough, and that speed the fit's own uncertainty cannot explain away (a blob at
    // rest fits a velocity of noise, which at 10 m is metres per second).
    const Eigen::Matrix3d velocity_covariance = e.covariance.block<3, 3>(3, 3);
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(velocity_covariance);
    const bool significant = ldlt.info() == Eigen::Success && ldlt.isPositive() &&
                             e.start.v.dot(ldlt.solve(e.start.v)) >= kGateChiSquare;
    if (e.start.v.norm() >= kMinThrowSpeed && significant && e.inliers >= kMinInlierFraction * e.observations) {
        track.state = TrackState::kConfirmed;
        ++confirmed;
    }
}

void TrackSet::start(const detect::BallDetection& d, double time) {
    for (Track& t : tracks_) {
        if (t.live()) continue;
        t.id = next_id_++;
        t.state = TrackState::kTentative;
        t.detections = 0;
        t.first_seen = time;
        t.last_seen = time;
        t.previous_seen = time;
        t.last_position = d.position_base;
        t.handed_over = false;
        t.commit_withheld = false;
        t.aim_too_late = false;
        t.tracker.reset();
        ++started;
        feed(t, d, time);
        return;
    }
    ++start_overflow;
}

void TrackSet::on_frame(const detect::BallDetections& detections, double time) {
    int slot_of[kMaxTracks];
    AssociationCosts costs;
    costs.detections = detections.count < kMaxAssociationDetections ? detections.count : kMaxAssociationDetections;
    for (int s = 0; s < kMaxTracks; ++s) {
        tracks_[s].updated = false;
        if (!tracks_[s].live()) continue;
        slot_of[costs.tracks] = s;
        for (int d = 0; d < costs.detections; ++d) costs.cost[costs.tracks][d] = cost(tracks_[s], detections.balls[d], time);
        ++costs.tracks;
    }
    int assigned[kMaxAssociationTracks];
    (void)associate(costs, kGateChiSquare, assigned);
    bool taken[kMaxAssociationDetections] = {};
    for (int t = 0; t < costs.tracks; ++t) {
        if (assigned[t] < 0) continue;
        taken[assigned[t]] = true;
        feed(tracks_[slot_of[t]], detections.balls[assigned[t]], time);
    }
    for (int d = 0; d < costs.detections; ++d) {
        if (!taken[d]) start(detections.balls[d], time);
    }
}

bool TrackSet::ending(int slot, double time, const detect::BallDetector* view, TrackEnd& why) const {
    const Track& t = tracks_[slot];
    if (!t.live()) return false;
    const double lost_after = t.confirmed() ? kTrackLost : kTentativeLostFrames * frame_interval_;
    // Half a frame of slack: capture times jitter about their nominal spacing.
    if (time - t.last_seen > lost_after + (t.confirmed() ? 0.0 : 0.5 * frame_interval_)) {
        why = TrackEnd::kLost;
        return true;
    }
    if (t.state == TrackState::kTentative) {
        if (t.detections >= kConfirmWithin * config_.min_observations) {
            why = TrackEnd::kNotConfirmed;
            return true;
        }
        return false;
    }
    const predict::InterceptPlan& plan = t.tracker.plan();
    if (plan.fit != fit::FitStatus::kOk) return false;
    if (plan.locate == LocateStatus::kFound && time > plan.crossings.inner.time + kTrackLost) {
        why = TrackEnd::kPassed;
        return true;
    }
    Eigen::Vector3d position;
    Eigen::Matrix3d covariance;
    if (view != nullptr && !t.updated && predict_fitted(t, time, position, covariance) && !view->sees(position)) {
        why = TrackEnd::kLeftView;
        return true;
    }
    return false;
}

}  // namespace parry::track
