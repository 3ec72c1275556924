#pragma once
// The physical ceiling of a throw: could an ideal controller have blocked it? The ideal controller
// knows the ball's true flight exactly from the first frame in which the camera could see it,
// starts at that moment from rest at home, and must have the shield's plate across the ball's
// path before the ball's centre enters D_i, under the cell's joint velocity, acceleration and jerk
// limits. Two bounds, so that every block rate has its limit beside it:
//
//   ceiling (upper bound): obstacles and self-collision ignored; the best over plate poses that
//     stop the ball anywhere along its path between D_o and D_i (every 2 ms of flight): plate
//     normals within 30 deg of the ball's incoming direction, the ball's centre within the plate's
//     reach (inscribed radius less the ball's radius) of the plate's centre, every IK branch. The
//     plate may arrive moving, so each joint needs only its full-throttle time to cover its
//     distance (any final velocity); J6 is free, since rolling a square plate about its normal
//     never changes what the inscribed disc stops. Sampled, so a tight upper bound, not a proof.
//   table ceiling (lower bound): the best of the table's trajectories, each from home at first
//     sight, its plate in its blocking pose (block_time) before the ball crosses that plate within
//     its reach and before D_i.
#include <cstdint>
#include <vector>

#include "cell/cell_setup.hpp"
#include "parry/table_loader.hpp"
#include "sim/ball_flight.hpp"

namespace parry::bench {

struct IdealIntercept {
    bool seen = false;       // the camera could see the ball before it reached D_i
    bool blockable = false;  // the upper bound: some plate pose in time
    double slack = 0.0;      // s, ball at the pose less (first sight + reach time), best pose
    // s from first sight: the shortest reach time of a pose still in time (when none is, the
    // best-slack pose's); -1: no pose at all.
    double floor = -1.0;
    bool table_blockable = false;  // the lower bound: some table trajectory in time
    double table_slack = 0.0;      // s, the same for the best table trajectory
    double table_floor = -1.0;     // s, that trajectory's block time (-1: no trajectory stops it)
};

class IdealInterceptor {
public:
    // `table` may be null: then only the upper bound is computed.
    IdealInterceptor(const CellSetup& cell, const TableView* table);

    // `flight`: the true flight sampled every `dt` from launch; `first_sight` s after launch (< 0:
    // never seen).
    [[nodiscard]] IdealIntercept evaluate(const std::vector<sim::BallState>& flight, double dt,
                                          double first_sight) const;

private:
    struct TablePlate {
        Eigen::Vector3d center, normal;
        double block_time;
    };
    void upper_bound(const std::vector<sim::BallState>& flight, double dt, int sight, int outer, int inner,
                     IdealIntercept& out) const;
    void table_bound(const std::vector<sim::BallState>& flight, double dt, int sight, int outer, int inner,
                     IdealIntercept& out) const;

    const CellSetup& cell_;
    Eigen::Isometry3d T_base_world_;
    double reach_;  // m, how far from the plate's centre the ball's centre may pass
    std::vector<TablePlate> plates_;
};

}  // namespace parry::bench
