#pragma once
// Per ball, per frame: observation -> fit -> predicted dome crossings -> tunnel -> table entry
// -> commit decision. The perception thread owns one InterceptTracker and hands the
// InterceptPlan it returns to the control thread.
//
//   FlashedTunnels tunnels(table_view);
//   InterceptTracker tracker(cell.perception, tunnels);   // start-up: no allocation after this
//   tracker.reset();                                      // a new ball
//   const InterceptPlan& plan = tracker.on_observation(observation);
//   if (plan.committed) ... start plan.committed_trajectory_id (once; later frames refine it)
//
// Commit rule: commit as soon as the probability that the ball crosses both predicted cells
// (a lower bound from the crossing covariances) reaches perception.commit_probability; or as soon
// as one trajectory, the most likely tunnel's or a neighbour's, stops every likely ball
// (perception.commit_covers; predict/cover_check.hpp: then the committed tunnel is that
// trajectory's); or when waiting for the next frame would make the trajectory late: now +
// the last frame interval >= arrival - block_time - deadline_margin, with arrival the time the
// ball reaches the shield's blocking plane; or when the caller says no later frame will show the ball
// (commit_last_view). The trajectory committed to is the aim (InterceptPlan::trajectory_id): of the predicted tunnel's
// and its neighbours', the one whose plate stops the predicted ball in time with the largest
// margin (the own one when none does). After the commit the fit goes on; the plan reports whether the tunnel it now
// predicts differs from the committed one.
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

#include "fit/trajectory_fit.hpp"
#include "parry/cell_config.hpp"
#include "parry/table_format.hpp"
#include "parry/table_loader.hpp"
#include "predict/crossing_predictor.hpp"

namespace parry::predict {

// What the table says about one tunnel, reduced to what the commit rule needs.
struct TunnelAnswer {
    bool has_trajectory = false;
    std::uint32_t trajectory_id = table::kNoTrajectory;
    table::Unreachable reason = table::Unreachable::kPinched;  // when !has_trajectory
    double block_time = 0.0;                                   // s after the start: shield in place
    Eigen::Vector3d shield_point = Eigen::Vector3d::Zero();    // world, blocking pose
    Eigen::Vector3d shield_normal = Eigen::Vector3d::UnitX();  // world, toward the thrower
};

// The domes and the tunnel -> trajectory map the tracker looks into.
class TunnelTable {
public:
    virtual ~TunnelTable() = default;
    [[nodiscard]] virtual const DomeGrid& outer() const = 0;
    [[nodiscard]] virtual const DomeGrid& inner() const = 0;
    [[nodiscard]] virtual Eigen::Isometry3d T_world_base() const = 0;
    [[nodiscard]] virtual TunnelAnswer lookup(std::int32_t outer_cell, std::int32_t inner_cell) const = 0;
    // m: how far from the plate's centre the ball's centre may cross its plane and be stopped.
    [[nodiscard]] virtual double plate_reach() const = 0;
};

// The flashed table (TableView must outlive it).
class FlashedTunnels final : public TunnelTable {
public:
    explicit FlashedTunnels(const TableView& table);
    [[nodiscard]] const DomeGrid& outer() const override { return outer_; }
    [[nodiscard]] const DomeGrid& inner() const override { return inner_; }
    [[nodiscard]] Eigen::Isometry3d T_world_base() const override { return T_world_base_; }
    [[nodiscard]] TunnelAnswer lookup(std::int32_t outer_cell, std::int32_t inner_cell) const override;
    [[nodiscard]] double plate_reach() const override { return plate_reach_; }

private:
    const TableView& table_;
    double plate_reach_ = 0.0;
    DomeGrid outer_;
    DomeGrid inner_;
    Eigen::Isometry3d T_world_base_ = Eigen::Isometry3d::Identity();
};

enum class CommitReason : std::uint8_t {
    kNone = 0,
    kConfident,  // tunnel probability >= perception.commit_probability
    kCovers,     // one trajectory stops every likely ball (cover_check.hpp)
    kDeadline,   // the latest start time has come
    kLastView,   // the ball leaves the camera's view before the next frame (commit_last_view)
};
[[nodiscard]] const char* commit_reason_name(CommitReason reason);

struct CommitInputs {
    double now = 0.0;                 // s, capture time of the newest observation
    double tunnel_probability = 0.0;  // lower bound, CrossingPrediction::tunnel_probability
    double arrival_time = 0.0;        // s, ball at the shield's blocking plane
    double block_time = 0.0;          // s, trajectory start to shield in place
    bool covered = false;             // a trajectory stops every likely ball
    double next_frame_in = 0.0;       // s, until the next observation is expected
};
// The commit rule alone (InterceptTracker applies it to trajectories that exist).
[[nodiscard]] CommitReason commit_decision(const PerceptionConfig& config, const CommitInputs& inputs);

enum class TrackStatus : std::uint8_t {
    kRejectedObservation = 0,  // `add` says why; the previous plan stands
    kFitting,                  // too few observations yet, or the fit failed (see `fit`)
    kNoTunnel,                 // the predicted path flies through no tunnel (see `locate`)
    kNoTrajectory,             // a tunnel the table has no trajectory for (see `unreachable`)
    kTracking,                 // a trajectory exists, not committed yet
    kTooLate,                  // no trajectory nearby is in time for the predicted ball: no commit
    kCommitted,                // committed (the prediction may have moved on: tunnel_changed)
};
[[nodiscard]] const char* track_status_name(TrackStatus status);

struct InterceptPlan {
    TrackStatus status = TrackStatus::kFitting;
    fit::AddStatus add = fit::AddStatus::kAdded;
    fit::FitStatus fit = fit::FitStatus::kTooFewObservations;
    LocateStatus locate = LocateStatus::kMissesOuter;
    table::Unreachable unreachable = table::Unreachable::kPinched;
    int frames = 0;  // observations of this ball accepted so far

    // The newest prediction.
    CrossingPrediction crossings;  // cells, points (world), times, covariances, probabilities
    // Before the commit: the aim, the trajectory a commit now would start (the tunnel's own or
    // a neighbour's: the one whose plate stops the predicted ball best) and its tunnel. After
    // it: the newest prediction's own trajectory.
    std::uint32_t trajectory_id = table::kNoTrajectory;
    std::int32_t aim_outer_cell = -1;
    std::int32_t aim_inner_cell = -1;
    double ball_at_shield_time = 0.0;  // s, ball at the trajectory's blocking plane; NaN: never
    double latest_start = 0.0;         // s, arrival - block_time - margin

    // The commitment (fixed once made). Its cells are its trajectory's tunnel, which may be a
    // neighbour of the predicted one (the aim's, or a covering trajectory's).
    bool committed = false;
    CommitReason reason = CommitReason::kNone;
    double commit_time = 0.0;  // s, capture time of the frame that committed
    int commit_frame = 0;      // `frames` at the commit
    std::int32_t committed_outer_cell = -1;
    std::int32_t committed_inner_cell = -1;
    std::uint32_t committed_trajectory_id = table::kNoTrajectory;
    double committed_ball_at_shield_time = 0.0;  // s, ball at the committed trajectory's plane; NaN: never
    double committed_latest_start = 0.0;
    // The newest prediction's tunnel is not the committed one (now / at any frame since).
    bool tunnel_changed = false;
    bool tunnel_ever_changed = false;
    // The committed trajectory's plate does not stop the newest prediction's path (where it
    // crosses the plate's plane: the place, not the time); false until a prediction says so.
    bool committed_misses = false;
};

class InterceptTracker {
public:
    InterceptTracker(const PerceptionConfig& config, const TunnelTable& tunnels);

    void reset();
    const InterceptPlan& on_observation(const fit::Observation& observation);
    // Commits to the aim now, at `now` (the capture time of the newest observation): no later
    // frame will show the ball. False when there is nothing to commit (already committed, or
    // the newest observation gave no aim).
    bool commit_last_view(double now);

    [[nodiscard]] const InterceptPlan& plan() const { return plan_; }
    [[nodiscard]] const fit::TrajectoryEstimate& estimate() const { return estimate_; }
    [[nodiscard]] const CrossingPredictor& predictor() const { return predictor_; }

private:
    void commit(CommitReason reason, double now, std::int32_t outer_cell, std::int32_t inner_cell,
                std::uint32_t trajectory_id, double ball_at_shield_time, double latest_start);

    PerceptionConfig config_;
    const TunnelTable& tunnels_;
    fit::TrajectoryFitter fitter_;
    CrossingPredictor predictor_;
    fit::TrajectoryEstimate estimate_;
    InterceptPlan plan_;
    double likely_radius_;  // Mahalanobis radius of the likely crossings (commit_probability)
    double last_observation_time_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace parry::predict
