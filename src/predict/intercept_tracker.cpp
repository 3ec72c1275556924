#include "predict/intercept_tracker.hpp"

#include <cmath>
#include <limits>

#include "parry/table_query.hpp"
#include "predict/cover_check.hpp"

namespace parry::predict {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

FlashedTunnels::FlashedTunnels(const TableView& table)
    : table_(table),
      plate_reach_(parry::plate_reach(table.dome())),
      outer_(table.outer_grid()),
      inner_(table.inner_grid()) {
    const double* m = table.dome().T_world_base;
    Eigen::Matrix3d rotation;
    rotation << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
    T_world_base_.linear() = rotation;
    T_world_base_.translation() = Eigen::Vector3d(m[9], m[10], m[11]);
}

TunnelAnswer FlashedTunnels::lookup(std::int32_t outer_cell, std::int32_t inner_cell) const {
    TunnelAnswer answer;
    const std::uint32_t entry = table_.tunnel_entry(outer_cell, inner_cell);
    const table::TrajectoryRecord* record = table::is_trajectory(entry) ? table_.trajectory(entry) : nullptr;
    if (record == nullptr) {
        answer.reason = table::unreachable_reason(entry);
        return answer;
    }
    answer.has_trajectory = true;
    answer.trajectory_id = entry;
    answer.block_time = record->block_time;
    answer.shield_point =
        Eigen::Vector3d(record->shield_position[0], record->shield_position[1], record->shield_position[2]);
    answer.shield_normal =
        Eigen::Vector3d(record->shield_normal[0], record->shield_normal[1], record->shield_normal[2]);
    return answer;
}

const char* commit_reason_name(CommitReason reason) {
    switch (reason) {
        case CommitReason::kNone: return "none";
        case CommitReason::kConfident: return "confident";
        case CommitReason::kCovers: return "covers";
        case CommitReason::kDeadline: return "deadline";
        case CommitReason::kLastView: return "last-view";
    }
    return "?";
}

const char* track_status_name(TrackStatus status) {
    switch (status) {
        case TrackStatus::kRejectedObservation: return "rejected-observation";
        case TrackStatus::kFitting: return "fitting";
        case TrackStatus::kNoTunnel: return "no-tunnel";
        case TrackStatus::kNoTrajectory: return "no-trajectory";
        case TrackStatus::kTracking: return "tracking";
        case TrackStatus::kTooLate: return "too-late";
        case TrackStatus::kCommitted: return "committed";
    }
    return "?";
}

CommitReason commit_decision(const PerceptionConfig& config, const CommitInputs& inputs) {
    if (inputs.tunnel_probability >= config.commit_probability) return CommitReason::kConfident;
    if (inputs.covered) return CommitReason::kCovers;
    // A NaN arrival (the path never reaches the plane) never forces a commit.
    if (inputs.now + inputs.next_frame_in >= inputs.arrival_time - inputs.block_time - config.deadline_margin) {
        return CommitReason::kDeadline;
    }
    return CommitReason::kNone;
}

InterceptTracker::InterceptTracker(const PerceptionConfig& config, const TunnelTable& tunnels)
    : config_(config),
      tunnels_(tunnels),
      fitter_(config, tunnels.T_world_base().linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81)),
      predictor_(tunnels.outer(), tunnels.inner(), tunnels.T_world_base(), config),
      likely_radius_(likely_radius(config.commit_probability)) {}

void InterceptTracker::reset() {
    fitter_.reset();
    estimate_ = fit::TrajectoryEstimate{};
    plan_ = InterceptPlan{};
    last_observation_time_ = kNaN;
}

const InterceptPlan& InterceptTracker::on_observation(const fit::Observation& observation) {
    InterceptPlan& plan = plan_;
    plan.add = fitter_.add(observation);
    if (plan.add != fit::AddStatus::kAdded) {
        plan.status = TrackStatus::kRejectedObservation;
        return plan;
    }
    // The next frame is expected as far off as the last one was.
    const double frame_interval = std::isnan(last_observation_time_) ? 0.0 : observation.t - last_observation_time_;
    last_observation_time_ = observation.t;
    ++plan.frames;
    plan.trajectory_id = table::kNoTrajectory;
    plan.ball_at_shield_time = kNaN;
    plan.latest_start = kNaN;
    const TrackStatus settled = plan.committed ? TrackStatus::kCommitted : TrackStatus::kFitting;

    plan.fit = fitter_.fit(estimate_);
    if (plan.fit != fit::FitStatus::kOk) {
        plan.status = settled;
        return plan;
    }
    plan.locate = predictor_.predict(estimate_, plan.crossings);
    const CrossingPrediction& c = plan.crossings;
    if (plan.committed) {
        plan.tunnel_changed = plan.locate != LocateStatus::kFound || c.outer.cell != plan.committed_outer_cell ||
                              c.inner.cell != plan.committed_inner_cell;
        plan.tunnel_ever_changed = plan.tunnel_ever_changed || plan.tunnel_changed;
    }
    if (plan.locate != LocateStatus::kFound) {
        plan.status = plan.committed ? settled : TrackStatus::kNoTunnel;
        return plan;
    }
    const TunnelAnswer own = tunnels_.lookup(c.outer.cell, c.inner.cell);
    if (plan.committed) {
        const TunnelAnswer committed = tunnels_.lookup(plan.committed_outer_cell, plan.committed_inner_cell);
        const double at =
            predictor_.plane_crossing_time(estimate_, committed.shield_point, committed.shield_normal, c.outer.time);
        plan.committed_misses =
            !(std::isfinite(at) && within_plate(predictor_.position(estimate_, at), committed.shield_point,
                                                committed.shield_normal, tunnels_.plate_reach()));
        if (own.has_trajectory) {
            plan.trajectory_id = own.trajectory_id;
            plan.ball_at_shield_time =
                predictor_.plane_crossing_time(estimate_, own.shield_point, own.shield_normal, c.outer.time);
            const double arrival = std::isnan(plan.ball_at_shield_time) ? c.inner.time : plan.ball_at_shield_time;
            plan.latest_start = arrival - own.block_time - config_.deadline_margin;
        } else {
            plan.unreachable = own.reason;
        }
        plan.status = settled;
        return plan;
    }
    // The ball's crossing, with its uncertainty, of a reference plane: the tunnel's own shield
    // plane, or a neighbour's when the table has no trajectory for it.
    const TunnelAnswer reference =
        own.has_trajectory ? own : neighbouring_trajectory(tunnels_, c.outer.cell, c.inner.cell);
    PlaneCrossing at_reference;
    const bool crossed =
        reference.has_trajectory && predictor_.plane_crossing(estimate_, reference.shield_point,
                                                              reference.shield_normal, c.outer.time, at_reference);
    // The aim: of the tunnel's own trajectory and its neighbours', the one whose plate stops the
    // predicted ball with the largest margin, in time with deadline_margin to spare, else in
    // time at all (the deadline has passed: it is committed to at once), else the own one (then
    // eq. (1)'s alternative at the hand-over is the last chance). The plate reaches less than
    // half a cell from the tunnel's centreline, so a ball predicted off it is stopped surely, or
    // at all, by a neighbour's trajectory only.
    CoverChoice aim{own.has_trajectory, c.outer.cell, c.inner.cell, own, 0.0};
    bool aim_stops = false;
    if (crossed) {
        LikelyCrossings mean;
        likely_crossings(at_reference, reference.shield_normal, 0.0, mean);
        for (const double spare : {config_.deadline_margin, 0.0}) {
            const CoverChoice stopping = covering_trajectory(tunnels_, mean, c.outer.cell, c.inner.cell, own,
                                                             observation.t, spare, Prefer::kLargestMargin);
            if (stopping.found) {
                aim = stopping;
                aim_stops = true;
                break;
            }
        }
    }
    if (!aim.found) {
        plan.unreachable = own.reason;
        plan.status = TrackStatus::kNoTrajectory;
        return plan;
    }
    const TunnelAnswer& answer = aim.answer;
    plan.trajectory_id = answer.trajectory_id;
    plan.aim_outer_cell = aim.outer_cell;
    plan.aim_inner_cell = aim.inner_cell;
    plan.ball_at_shield_time =
        answer.trajectory_id == reference.trajectory_id
            ? (crossed ? at_reference.time : kNaN)
            : predictor_.plane_crossing_time(estimate_, answer.shield_point, answer.shield_normal, c.outer.time);
    const double arrival = std::isnan(plan.ball_at_shield_time) ? c.inner.time : plan.ball_at_shield_time;
    plan.latest_start = arrival - answer.block_time - config_.deadline_margin;
    // Nothing nearby stops the predicted ball in time and the own trajectory would start after
    // the ball is past: a commit now could only be skipped, a better prediction may still find one.
    if (!aim_stops && !(observation.t <= plan.latest_start + config_.deadline_margin)) {
        plan.status = TrackStatus::kTooLate;
        return plan;
    }

    CommitInputs inputs{observation.t, c.tunnel_probability, arrival, answer.block_time, false, frame_interval};
    CoverChoice cover;
    if (config_.commit_covers && c.tunnel_probability < config_.commit_probability && crossed) {
        LikelyCrossings likely;
        likely_crossings(at_reference, reference.shield_normal, likely_radius_, likely);
        cover = covering_trajectory(tunnels_, likely, c.outer.cell, c.inner.cell, own, observation.t,
                                    config_.deadline_margin);
        inputs.covered = cover.found;
    }
    const CommitReason reason = commit_decision(config_, inputs);
    if (reason == CommitReason::kNone) {
        plan.status = TrackStatus::kTracking;
        return plan;
    }
    if (reason == CommitReason::kCovers && cover.answer.trajectory_id != answer.trajectory_id) {
        const TunnelAnswer& a = cover.answer;
        const double at =
            a.trajectory_id == reference.trajectory_id
                ? at_reference.time
                : predictor_.plane_crossing_time(estimate_, a.shield_point, a.shield_normal, c.outer.time);
        commit(reason, observation.t, cover.outer_cell, cover.inner_cell, a.trajectory_id, at,
               (std::isnan(at) ? c.inner.time : at) - a.block_time - config_.deadline_margin);
    } else {
        commit(reason, observation.t, aim.outer_cell, aim.inner_cell, answer.trajectory_id, plan.ball_at_shield_time,
               plan.latest_start);
    }
    return plan;
}

bool InterceptTracker::commit_last_view(double now) {
    InterceptPlan& plan = plan_;
    if (plan.committed || plan.status != TrackStatus::kTracking) return false;
    commit(CommitReason::kLastView, now, plan.aim_outer_cell, plan.aim_inner_cell, plan.trajectory_id,
           plan.ball_at_shield_time, plan.latest_start);
    return true;
}

void InterceptTracker::commit(CommitReason reason, double now, std::int32_t outer_cell, std::int32_t inner_cell,
                              std::uint32_t trajectory_id, double ball_at_shield_time, double latest_start) {
    InterceptPlan& plan = plan_;
    plan.committed = true;
    plan.reason = reason;
    plan.commit_time = now;
    plan.commit_frame = plan.frames;
    plan.committed_outer_cell = outer_cell;
    plan.committed_inner_cell = inner_cell;
    plan.committed_trajectory_id = trajectory_id;
    plan.committed_ball_at_shield_time = ball_at_shield_time;
    plan.committed_latest_start = latest_start;
    plan.status = TrackStatus::kCommitted;
    // A neighbour's trajectory: the prediction is not its tunnel.
    plan.tunnel_changed = outer_cell != plan.crossings.outer.cell || inner_cell != plan.crossings.inner.cell;
    plan.tunnel_ever_changed = plan.tunnel_changed;
    plan.committed_misses = false;
}

}  // namespace parry::predict
