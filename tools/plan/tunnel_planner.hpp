#pragma once
// One tunnel, planned: the paper's Algorithm 1 for a single centerline. Equidistant shield poses
// along the centerline (only those whose plate provably covers the tunnel, tunnel_coverage.hpp),
// the shield's four equivalent rolls about the centerline, every IK solution of each, and for
// each the minimum-time straight joint-space trajectory from home. The least-time collision-free
// one is kept, unless it is longer than planner.max_duration (then the tunnel is too slow).
// Candidates are checked in order of duration, so the first free one is the answer and the rest
// are never collision-checked.
#include <cstdint>
#include <optional>

#include "cell/cell_setup.hpp"
#include "domes/tunnel_coverage.hpp"
#include "plan/rest_to_rest_profile.hpp"
#include "plan/straight_line_planner.hpp"
#include "table/table_file.hpp"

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
};

class TunnelPlanner {
public:
    explicit TunnelPlanner(const CellSetup& cell);

    [[nodiscard]] TunnelPlan plan(std::int32_t outer_cell, std::int32_t inner_cell) const;

    // The clearance of the robot and shield at q (0 in collision), in metres.
    [[nodiscard]] double clearance(const JointVector& q) const;

private:
    // A tunnel the shield covers without moving gets a trajectory that stays at home.
    [[nodiscard]] bool home_covers(const domes::CoverageQuery& tunnel_query) const;
    [[nodiscard]] TrajectoryData stay_at_home() const;
    [[nodiscard]] bool plate_clear_of_inner_dome(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes) const;

    const CellSetup& cell_;
    RestToRestProfiles profiles_;
    SegmentCheckSettings segment_settings_;
    Eigen::Vector3d home_plate_center_ = Eigen::Vector3d::Zero();  // world, front face
    Eigen::Matrix3d home_plate_axes_ = Eigen::Matrix3d::Identity();  // world: u, v, normal
    bool home_plate_clear_ = false;  // the home plate is a ball's width outside D_i
};

}  // namespace parry::plan
