#include "bench/ideal_intercept.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "parry/kinematics.hpp"
#include "parry/online_trajectory.hpp"
#include "parry/table_query.hpp"

namespace parry::bench {
namespace {

constexpr int kSampleStride = 2;  // flight samples (kFlightStep each) between two plate positions
constexpr double kConeHalfAngle = 30.0 * std::numbers::pi / 180.0;
// (angle from the incoming direction, azimuths) rings of the normal cone; (fraction of the reach,
// azimuths) rings of the plate centre's offset from the ball.
constexpr struct {
    double fraction;
    int azimuths;
} kNormalRings[] = {{0.0, 1}, {0.5, 6}, {1.0, 8}}, kOffsetRings[] = {{0.0, 1}, {0.5, 8}, {1.0, 8}};
constexpr int kFreeJoint = 5;  // J6: the plate's roll about its own normal

template <class Visit>
void for_each_ring_direction(const Eigen::Vector3d& axis, double radius, const auto& rings, Visit&& visit) {
    Eigen::Vector3d e1, e2;
    complete_frame(axis, e1, e2);
    for (const auto& ring : rings) {
        for (int k = 0; k < ring.azimuths; ++k) {
            const double phi = 2.0 * std::numbers::pi * k / ring.azimuths;
            visit(ring.fraction * radius, std::cos(phi) * e1 + std::sin(phi) * e2);
        }
    }
}

// s: the slowest joint's full-throttle time from rest at `from` to `to` (any final velocity), J6 free.
double full_throttle_time(const JointVector& from, const JointVector& to, const JointLimits& limits) {
    double time = 0.0;
    for (int j = 0; j < kJointCount; ++j) {
        if (j == kFreeJoint) continue;
        time = std::max(time, otg::fastest_reach_time(to[j] - from[j], 0.0, 0.0, otg::axis_limits(limits, j)));
    }
    return time;
}

}  // namespace

IdealInterceptor::IdealInterceptor(const CellSetup& cell, const TableView* table)
    : cell_(cell),
      T_base_world_(cell.T_world_base.inverse()),
      reach_(0.5 * cell.config.shield.side - cell.config.ball_radius) {
    if (table == nullptr) return;
    for (std::uint32_t id = 0; id < table->trajectory_count(); ++id) {
        const table::TrajectoryRecord* r = table->trajectory(id);
        if (r == nullptr) continue;
        plates_.push_back({Eigen::Vector3d(r->shield_position[0], r->shield_position[1], r->shield_position[2]),
                           Eigen::Vector3d(r->shield_normal[0], r->shield_normal[1], r->shield_normal[2]),
                           r->block_time});
    }
}

IdealIntercept IdealInterceptor::evaluate(const std::vector<sim::BallState>& flight, double dt,
                                          double first_sight) const {
    return evaluate_from(flight, dt, first_sight, cell_.config.robot.home, first_sight);
}

std::vector<IdealIntercept> IdealInterceptor::evaluate_volley(const std::vector<VolleyBall>& balls, double dt) const {
    // When each ball's centre would enter D_i, s after the volley's first launch.
    std::vector<std::pair<double, std::size_t>> arrival;
    for (std::size_t i = 0; i < balls.size(); ++i) {
        double at = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < balls[i].flight.size(); ++k) {
            if (cell_.inner.contains(balls[i].flight[k].position)) {
                at = balls[i].launched + static_cast<double>(k) * dt;
                break;
            }
        }
        arrival.emplace_back(at, i);
    }
    std::stable_sort(arrival.begin(), arrival.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<IdealIntercept> out(balls.size());
    JointVector arm = cell_.config.robot.home;
    double free_at = -std::numeric_limits<double>::infinity();  // s after the volley's first launch
    const JointVector& home = cell_.config.robot.home;
    for (const auto& [at, i] : arrival) {
        const VolleyBall& b = balls[i];
        // Back home while no ball is known, if there is the time for it.
        if (b.launched + b.first_sight >= free_at + full_throttle_time(arm, home, cell_.limits())) arm = home;
        const double ready = std::max(b.first_sight, free_at - b.launched);
        out[i] = evaluate_from(b.flight, dt, b.first_sight, arm, ready);
        if (!out[i].blockable) continue;
        arm = out[i].block_pose;
        free_at = b.launched + out[i].block_at;
    }
    return out;
}

IdealIntercept IdealInterceptor::evaluate_from(const std::vector<sim::BallState>& flight, double dt, double first_sight,
                                               const JointVector& start, double ready) const {
    IdealIntercept out;
    int outer = -1, inner = -1;
    for (int k = 0; k < static_cast<int>(flight.size()) && inner < 0; ++k) {
        if (outer < 0 && cell_.outer.contains(flight[static_cast<std::size_t>(k)].position)) outer = k;
        if (cell_.inner.contains(flight[static_cast<std::size_t>(k)].position)) inner = k;
    }
    if (first_sight < 0.0 || outer < 0 || inner < 0) return out;
    const int sight = static_cast<int>(std::ceil(first_sight / dt - 1e-9));
    out.seen = sight < inner;
    if (!out.seen) return out;
    out.slack = -std::numeric_limits<double>::infinity();
    out.table_slack = -std::numeric_limits<double>::infinity();
    upper_bound(flight, dt, std::max(sight, static_cast<int>(std::ceil(ready / dt - 1e-9))), outer, inner, start, out);
    table_bound(flight, dt, sight, outer, inner, out);
    out.blockable = out.slack >= 0.0;
    out.table_blockable = out.table_slack >= 0.0;
    return out;
}

void IdealInterceptor::upper_bound(const std::vector<sim::BallState>& flight, double dt, int ready, int outer,
                                   int inner, const JointVector& start, IdealIntercept& out) const {
    const JointLimits& limits = cell_.limits();
    IkSolutions solutions;
    int block_sample = -1;
    double block_reach = 0.0;
    for (int k = std::max(outer, ready); k < inner; k += kSampleStride) {
        const sim::BallState& ball = flight[static_cast<std::size_t>(k)];
        const double available = (k - ready) * dt;
        const Eigen::Vector3d incoming = -ball.velocity.normalized();  // the plate faces the thrower
        for_each_ring_direction(
            incoming, std::tan(kConeHalfAngle), kNormalRings, [&](double tilt, const Eigen::Vector3d& sideways) {
                const Eigen::Vector3d normal = (incoming + tilt * sideways).normalized();
                for_each_ring_direction(
                    normal, reach_, kOffsetRings, [&](double offset, const Eigen::Vector3d& direction) {
                        const Eigen::Vector3d plate_center = ball.position + offset * direction;
                        Eigen::Vector3d x_axis, y_axis;
                        complete_frame(normal, x_axis, y_axis);
                        Eigen::Isometry3d T_world_tool0 = Eigen::Isometry3d::Identity();
                        T_world_tool0.linear() << x_axis, y_axis, normal;
                        T_world_tool0.translation() = plate_center - cell_.config.shield.offset * normal;
                        const int count =
                            inverse_tool0(cell_.geometry(), limits, T_base_world_ * T_world_tool0, solutions, start[3]);
                        for (int s = 0; s < count; ++s) {
                            const double reach_time = full_throttle_time(start, solutions.q[s], limits);
                            if (available >= reach_time &&
                                (block_sample < 0 || (k == block_sample && reach_time < block_reach))) {
                                block_sample = k;
                                block_reach = reach_time;
                                out.block_pose = solutions.q[s];
                                out.block_pose[kFreeJoint] = start[kFreeJoint];
                                out.block_at = k * dt;
                            }
                            // The floor: the quickest pose still in time; until one is, the best-slack pose's.
                            const bool in_time = available >= reach_time;
                            if (in_time && (out.slack < 0.0 || reach_time < out.floor)) out.floor = reach_time;
                            if (available - reach_time > out.slack) {
                                if (!in_time) out.floor = reach_time;
                                out.slack = available - reach_time;
                            }
                        }
                    });
            });
    }
}

void IdealInterceptor::table_bound(const std::vector<sim::BallState>& flight, double dt, int sight, int outer,
                                   int inner, IdealIntercept& out) const {
    const Eigen::Vector3d chord_start = flight[static_cast<std::size_t>(outer)].position;
    const Eigen::Vector3d chord = (flight[static_cast<std::size_t>(inner)].position - chord_start).normalized();
    // The drag flight sags below its chord by a few centimetres between the domes at most.
    const double near_chord = reach_ + 0.15;
    for (const TablePlate& plate : plates_) {
        const Eigen::Vector3d rel = plate.center - chord_start;
        if ((rel - rel.dot(chord) * chord).norm() > near_chord) continue;
        double before = plate.normal.dot(flight[static_cast<std::size_t>(outer)].position - plate.center);
        for (int k = outer + 1; k <= inner; ++k) {
            const double after = plate.normal.dot(flight[static_cast<std::size_t>(k)].position - plate.center);
            if (before > 0.0 && after <= 0.0) {
                const double f = before / (before - after);
                const Eigen::Vector3d at = (1.0 - f) * flight[static_cast<std::size_t>(k - 1)].position +
                                           f * flight[static_cast<std::size_t>(k)].position;
                const double slack = (k - 1 + f - sight) * dt - plate.block_time;
                if (within_plate(at, plate.center, plate.normal, reach_) && slack > out.table_slack) {
                    out.table_slack = slack;
                    out.table_floor = plate.block_time;
                }
                break;
            }
            before = after;
        }
    }
}

}  // namespace parry::bench
