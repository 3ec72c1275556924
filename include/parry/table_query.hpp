#pragma once
// The constant-time online query: from a predicted ballistic path to the trajectory the table
// holds for the tunnel it flies through, or why there is none. Firmware-grade: no allocation,
// no exceptions, no I/O. Everything the query needs from the mapped table is cached at
// construction, so a query is two cuboid intersections and one array lookup.
#include <Eigen/Geometry>
#include <cstdint>

#include "parry/table_format.hpp"
#include "parry/table_loader.hpp"
#include "parry/tunnel_locate.hpp"

namespace parry {

enum class AnswerStatus : std::uint8_t {
    kTrajectory = 0,   // `trajectory` is the one to execute
    kUnreachable = 1,  // the tunnel is known but the table has no trajectory: see `reason`
    kNoTunnel = 2,     // the path does not fly through a tunnel: see location.status
};

struct TableAnswer {
    AnswerStatus status = AnswerStatus::kNoTunnel;
    TunnelLocation location;  // entry cells, times and points, in world
    table::Unreachable reason = table::Unreachable::kPinched;
    std::uint32_t trajectory_id = table::kNoTrajectory;
    const table::TrajectoryRecord* trajectory = nullptr;
    const table::ControlPoint* control_points = nullptr;
    // When the ball crosses the shield's blocking plane (world path time, s): the deadline the
    // shield must beat. NaN if the path never crosses it after entering D_o.
    double ball_at_shield_time = 0.0;
};

// First t >= t_min at which the path crosses the plane through `point` with normal `normal`.
[[nodiscard]] double plane_crossing_time(const BallisticPath& path, const Eigen::Vector3d& point,
                                         const Eigen::Vector3d& normal, double t_min);

// How far (m) the ball's centre may pass from the shield plate's centre, in the plate's plane, and
// still be stopped: the plate's inscribed radius less the ball's radius (the square's in-plane
// rotation is not needed for that test).
[[nodiscard]] inline double plate_reach(const table::DomeSection& dome) {
    return 0.5 * dome.shield_side - dome.ball_radius;
}

// The ball's centre, where it crosses the plate's plane (through `plate_center`, normal
// `plate_normal`), is within `reach` of the plate's centre.
[[nodiscard]] inline bool within_plate(const Eigen::Vector3d& ball_center, const Eigen::Vector3d& plate_center,
                                       const Eigen::Vector3d& plate_normal, double reach) {
    const Eigen::Vector3d offset = ball_center - plate_center;
    return (offset - offset.dot(plate_normal) * plate_normal).norm() <= reach;
}

// Another tunnel's trajectory that also stops a ball, for when the tunnel's own cannot
// (eq. (1) fails, or the table has none for it).
struct Alternative {
    bool found = false;
    std::uint32_t trajectory_id = table::kNoTrajectory;
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    double ball_at_shield_time = 0.0;  // path time the ball crosses this trajectory's shield plane
    double block_time = 0.0;           // s after start when its shield holds the blocking pose
};

class TableQuery {
public:
    explicit TableQuery(const TableView& table);

    // `path` in the robot base frame, as perception reports it.
    [[nodiscard]] TableAnswer query_base(const BallisticPath& path_in_base) const {
        return query_world(to_world(path_in_base));
    }

    [[nodiscard]] TableAnswer query_world(const BallisticPath& path) const;

    // The fastest trajectory (least block_time) among the tunnels next to `answer`'s (its outer
    // and inner cells and their neighbours on the same faces, 3 x 3 each) whose blocking pose stops
    // the ball in time: the ball crosses that shield plane after entering D_o
    // (answer.location.outer.time), with its centre within plate_reach of the plate's centre
    // (within_plate), and no sooner than `ready_after` (the caller's T_d + T_p + the EGM
    // lag) plus its block_time. At most 81 candidates, each one plane crossing of the path.
    // `path`, in world and on the same clock as `answer`, is a BallisticPath or anything with
    //   double plane_crossing(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, double t_min) const
    //   Eigen::Vector3d position(double t) const
    // (the firmware's fitted drag path: src/predict/fitted_path.hpp).
    template <class Path>
    [[nodiscard]] Alternative fastest_alternative(const TableAnswer& answer, const Path& path,
                                                  double ready_after) const {
        Alternative best;
        if (answer.location.status != LocateStatus::kFound) return best;
        const double reach = plate_reach(table_.dome());
        std::int32_t outer_cells[9];
        std::int32_t inner_cells[9];
        const int outer_count = outer_.neighbourhood(answer.location.outer_cell, outer_cells);
        const int inner_count = inner_.neighbourhood(answer.location.inner_cell, inner_cells);
        for (int o = 0; o < outer_count; ++o) {
            for (int i = 0; i < inner_count; ++i) {
                const std::uint32_t entry = table_.tunnel_entry(outer_cells[o], inner_cells[i]);
                if (!table::is_trajectory(entry) || entry == answer.trajectory_id) continue;
                const table::TrajectoryRecord* record = table_.trajectory(entry);
                if (record == nullptr || (best.found && record->block_time >= best.block_time)) continue;
                const Eigen::Vector3d c(record->shield_position[0], record->shield_position[1],
                                        record->shield_position[2]);
                const Eigen::Vector3d n(record->shield_normal[0], record->shield_normal[1], record->shield_normal[2]);
                const double t = crossing(path, c, n, answer.location.outer.time);
                if (!(t >= ready_after + record->block_time)) continue;
                if (!within_plate(path.position(t), c, n, reach)) continue;
                best = {true, entry, outer_cells[o], inner_cells[i], t, record->block_time};
            }
        }
        return best;
    }

    [[nodiscard]] const DomeGrid& outer() const { return outer_; }
    [[nodiscard]] const DomeGrid& inner() const { return inner_; }

    [[nodiscard]] BallisticPath to_world(const BallisticPath& path_in_base) const;

private:
    [[nodiscard]] static double crossing(const BallisticPath& path, const Eigen::Vector3d& point,
                                         const Eigen::Vector3d& normal, double t_min) {
        return plane_crossing_time(path, point, normal, t_min);
    }
    template <class Path>
    [[nodiscard]] static double crossing(const Path& path, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                                         double t_min) {
        return path.plane_crossing(point, normal, t_min);
    }

    const TableView& table_;
    DomeGrid outer_;
    DomeGrid inner_;
    Eigen::Matrix3d R_world_base_ = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t_world_base_ = Eigen::Vector3d::Zero();
};

}  // namespace parry
