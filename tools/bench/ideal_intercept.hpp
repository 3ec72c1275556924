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
//
// Volleys (evaluate_volley): the ideal controller knows every ball at its first sight and blocks
// them greedily in the order they would reach D_i, each from the state the previous block left
// the arm in. The rule: a ball is blocked if the upper bound above finds a pose in time, starting
// from the later of its first sight and the moment the arm is free, from the pose of the previous
// block instead of home; the pose taken is the one that stops the ball soonest on its path (the
// earliest flight sample with a pose in time; among that sample's poses, the quickest to reach),
// and the arm counts as at rest there, free for the next ball, from the moment the ball reaches it
// (the braking from its arrival speed is ignored, as the any-final-velocity bound allows). Until
// the next ball is seen the arm goes back home: the next ball starts from home if its first sight
// leaves the full-throttle time for that return, else from the block's pose. A ball with no pose
// in time is skipped (the arm stays where it is); a blockable ball is never skipped to save a
// later one. The table ceiling stays per ball, from home at its first sight.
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
    // When blockable: the pose that stops the ball soonest (the volley's rule above; J6 as at the
    // start) and when the ball reaches it, s after launch.
    JointVector block_pose = JointVector::Zero();
    double block_at = -1.0;
};

// One ball of a volley for evaluate_volley.
struct VolleyBall {
    std::vector<sim::BallState> flight;  // the true flight sampled every dt from its launch
    double first_sight = -1.0;           // s after its launch (< 0: never seen)
    double launched = 0.0;               // s after the volley's first launch
};

class IdealInterceptor {
public:
    // `table` may be null: then only the upper bound is computed.
    IdealInterceptor(const CellSetup& cell, const TableView* table);

    // `flight`: the true flight sampled every `dt` from launch; `first_sight` s after launch (< 0:
    // never seen).
    [[nodiscard]] IdealIntercept evaluate(const std::vector<sim::BallState>& flight, double dt,
                                          double first_sight) const;
    // The balls of one volley, by the greedy rule of the file comment; in the order given.
    [[nodiscard]] std::vector<IdealIntercept> evaluate_volley(const std::vector<VolleyBall>& balls, double dt) const;

private:
    // evaluate() with the arm starting at `start` (rest), free from `ready` s after launch.
    [[nodiscard]] IdealIntercept evaluate_from(const std::vector<sim::BallState>& flight, double dt, double first_sight,
                                               const JointVector& start, double ready) const;
    struct TablePlate {
        Eigen::Vector3d center, normal;
        double block_time;
    };
    void upper_bound(const std::vector<sim::BallState>& flight, double dt, int ready, int outer, int inner,
                     const JointVector& start, IdealIntercept& out) const;
    void table_bound(const std::vector<sim::BallState>& flight, double dt, int sight, int outer, int inner,
                     IdealIntercept& out) const;

    const CellSetup& cell_;
    Eigen::Isometry3d T_base_world_;
    double reach_;  // m, how far from the plate's centre the ball's centre may pass
    std::vector<TablePlate> plates_;
};

}  // namespace parry::bench
