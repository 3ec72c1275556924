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

TrackSet::TrackSet(const PerceptionConfig& config, const predict::TunnelTable& tunnels)
    : TrackSet(config, tunnels, std::make_index_sequence<kMaxTracks>{}) {}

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

double TrackSet::cost(const Track& track, const detect::BallDetection& d, double time) const {
    Eigen::Vector3d predicted;
    Eigen::Matrix3d covariance;
    if (predict_fitted(track, time, predicted, covariance)) {
        const Eigen::Matrix3d S = covariance + d.covariance_base;
        const Eigen::LDLT<Eigen::Matrix3d> ldlt(S);
        if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return kGateChiSquare;
        const Eigen::Vector3d r = d.position_base - predicted;
        const double m2 = r.dot(ldlt.solve(r));
        return std::isfinite(m2) ? m2 : kGateChiSquare;
    }
    const double since = time - track.last_seen;
    double radius = kGuessRadius;
    if (track.detections >= 2 && track.last_seen > track.previous_seen) {
        const Eigen::Vector3d velocity =
            (track.last_position - track.previous_position) / (track.last_seen - track.previous_seen);
        predicted = track.last_position + velocity * since;
    } else {
        predicted = track.last_position;
        radius += kMaxBallSpeed * since;
    }
    const double ratio = (d.position_base - predicted).norm() / radius;
    return kGateChiSquare * ratio * ratio;
}

void TrackSet::feed(Track& track, const detect::BallDetection& d, double time) {
    track.previous_position = track.last_position;
    track.previous_seen = track.last_seen;
    track.last_position = d.position_base;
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
    if (e.start.v.norm() >= kMinThrowSpeed && e.inliers >= kMinInlierFraction * e.observations) {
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
    if (time - t.last_seen > kTrackLost) {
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
    if (plan.locate == LocateStatus::kFound && time > plan.crossings.inner.time) {
        why = TrackEnd::kPassed;
        return true;
    }
    Eigen::Vector3d position;
    Eigen::Matrix3d covariance;
    if (view != nullptr && predict_fitted(t, time, position, covariance) && !view->sees(position)) {
        why = TrackEnd::kLeftView;
        return true;
    }
    return false;
}

}  // namespace parry::track
