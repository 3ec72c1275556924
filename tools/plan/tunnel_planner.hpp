#pragma once
// One tunnel, planned: the paper's Algorithm 1 for a single centerline. Equidistant shield poses
// along the centerline, each also moved part of the way toward the home plate (sideways across
// the tunnel, normal tilted toward home's): only those whose plate provably covers the tunnel
// (tunnel_coverage.hpp) count. For each, the shield's four equivalent rolls, every IK solution
// of each, and for each the minimum-time straight joint-space trajectory from home. The least-time collision-free
// one is kept, unless it is longer than planner.max_duration (then the tunnel is too slow).
// Candidates are checked in order of duration, so the first free one is the answer and the rest
// are never collision-checked.
//
// When every straight candidate collides (the tunnels behind an obstacle), INSAT
// (insat_planner.hpp) plans detours to the colliding candidates in order of their time-optimal
// lower bound, up to insat_candidates of them within insat_expansion_budget, stopping early once a found trajectory is
// no longer than the next candidate's lower bound (no later one can beat it); the least-time one is kept.
//
// block_time: a straight move's shield reaches its blocking pose before the move ends. The
// record's block_time is the first time from which the plate stays within half the configured
// pose tolerances of its final pose (the other half is left for tracking), certified: between
// pose samples the plate moves at most sum_j reach_j |dq_j| and turns at most sum_j |dq_j|.
// INSAT detours keep block_time = duration.
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "cell/cell_setup.hpp"
#include "domes/tunnel_coverage.hpp"
#include "plan/insat_planner.hpp"
#include "plan/rest_to_rest_profile.hpp"
#include "plan/straight_line_planner.hpp"
#include "plan/trajectory_data.hpp"

namespace parry::plan {

struct TunnelPlan {
    // 0 when `trajectory` is set, else a table::Unreachable value.
    std::uint32_t reason = 0;
    std::optional<TrajectoryData> trajectory;
    // Diagnostics for the build summary.
    bool covered_at_home = false;  // the shield at home already blocks it: the trajectory stays
    int covering_targets = 0;
    int ik_solutions = 0;
    int collision_checked = 0;
    bool insat_recovered = false;  // the trajectory is an INSAT detour
    int insat_plans = 0;           // INSAT searches run (0: not needed or disabled)
    int insat_expansions = 0;
    double insat_time = 0.0;  // s, wall time of those searches (reporting only)
};

// One goal configuration for a tunnel: an IK solution of one target pose.
struct GoalCandidate {
    double duration = 0.0;  // s, the straight-line planner's (or, for INSAT's order, the lower bound)
    JointVector goal;
    int target = 0;  // index of the target pose along the centerline
};

// A shield pose along the centerline that covers the tunnel.
struct GoalTarget {
    double centerline_distance = 0.0;
    Eigen::Vector3d plate_center = Eigen::Vector3d::Zero();    // world, centre of the plate's front face
    Eigen::Matrix3d plate_axes = Eigen::Matrix3d::Identity();  // world: columns u, v, normal (toward the thrower)
};

// Everything a planner needs to serve one tunnel: its covering targets and their IK solutions.
// Online planners get exactly these goals, in the same order as the table builder.
struct TunnelGoals {
    std::uint32_t reason = 0;      // nonzero: pinched, not covered or no IK (table::Unreachable)
    bool covered_at_home = false;  // the shield at home blocks it: nothing to plan
    int covering_targets = 0;
    int ik_solutions = 0;
    std::vector<GoalTarget> targets;
    std::vector<GoalCandidate> candidates;  // by the straight-line planner's duration, shortest first
};

struct TunnelPlannerOptions {
    bool insat = true;
    int insat_candidates = 4;
    int insat_expansion_budget = 80;  // per tunnel, over all its candidates
    InsatSettings insat_settings;
};

class TunnelPlanner {
public:
    explicit TunnelPlanner(const CellSetup& cell, const TunnelPlannerOptions& options = {});

    [[nodiscard]] TunnelPlan plan(std::int32_t outer_cell, std::int32_t inner_cell) const;
    [[nodiscard]] TunnelGoals goals(std::int32_t outer_cell, std::int32_t inner_cell) const;

    // The clearance of the robot and shield at q (0 in collision), in metres.
    [[nodiscard]] double clearance(const JointVector& q) const;
    [[nodiscard]] const SegmentCheckSettings& segment_settings() const { return segment_settings_; }

private:
    // A tunnel the shield covers without moving gets a trajectory that stays at home.
    [[nodiscard]] bool home_covers(const domes::CoverageQuery& tunnel_query) const;
    [[nodiscard]] TrajectoryData stay_at_home() const;
    // When a straight move's shield first holds its final pose within half the pose tolerances
    // (certified by the joints' reach, see the definition), s after the start.
    [[nodiscard]] double straight_block_time(const JointVector& goal, const std::vector<JointVector>& control_points,
                                             double duration) const;
    // INSAT detours to the (colliding) candidates; sorts them by lower bound. Returns the
    // least-time one found and its candidate index.
    [[nodiscard]] std::optional<std::pair<SplineTrajectory, std::size_t>> plan_detour(
        std::vector<GoalCandidate>& candidates, TunnelPlan& result) const;
    [[nodiscard]] bool plate_clear_of_inner_dome(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes) const;

    const CellSetup& cell_;
    TunnelPlannerOptions options_;
    RestToRestProfiles profiles_;
    SegmentCheckSettings segment_settings_;
    std::optional<InsatPlanner> insat_;
    Eigen::Vector3d home_plate_center_ = Eigen::Vector3d::Zero();    // world, front face
    Eigen::Matrix3d home_plate_axes_ = Eigen::Matrix3d::Identity();  // world: u, v, normal
    bool home_plate_clear_ = false;                                  // the home plate is a ball's width outside D_i
};

}  // namespace parry::plan
