#include "plan/tunnel_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

#include "domes/tunnel_coverage.hpp"
#include "domes/tunnels.hpp"
#include "parry/collision_distance.hpp"
#include "parry/kinematics.hpp"
#include "parry/table_format.hpp"

namespace parry::plan {
namespace {

constexpr int kEquivalentRolls = 4;  // the square plate looks the same every quarter turn

// Bound on how far any point carried by joint j (links, primitives, margin, shield) can be from
// that joint's origin, hence from its axis: the links' lengths beyond the joint plus a generous
// allowance for primitive offsets, radii and the plate. Only used to size certified steps.
JointVector distal_reach(const ArmGeometry& g, const CellConfig& cell) {
    const double plate = cell.shield.offset + cell.shield.thickness + std::sqrt(0.5) * cell.shield.side;
    const double allowance = plate + 0.40 + cell.collision.margin;
    JointVector reach;
    reach[5] = allowance;
    reach[4] = g.c4 + reach[5];
    reach[3] = g.c3 + reach[4];
    reach[2] = reach[3];
    reach[1] = g.c2 + reach[2];
    reach[0] = g.a1 + reach[1];
    return reach;
}

}  // namespace

// A hold at home lasts one EGM cycle: the table format wants a positive duration.
constexpr double kStayDuration = 0.004;  // s
// Tunnels more oblique than this to the home plate are not worth the coverage check.
constexpr double kMaxHomeTilt = 1.0;  // rad
// The block time certifies the shield within this share of the pose tolerances; the rest is left
// for the controller's tracking error.
constexpr double kBlockToleranceShare = 0.5;
constexpr double kBlockSamplesPerStep = 8.0;  // pose samples per tolerance's worth of motion bound
// Shield poses per centerline target: the target itself, then these fractions of the way toward
// the home plate (finer near the centerline, where the coverage margin runs out first).
constexpr double kTowardsHome[] = {0.0, 0.125, 0.25, 0.5, 0.75};

TunnelPlanner::TunnelPlanner(const CellSetup& cell, const TunnelPlannerOptions& options)
    : cell_(cell), options_(options) {
    segment_settings_.reach = distal_reach(cell.geometry(), cell.config);
    segment_settings_.max_joint_step = cell.config.collision.max_joint_step;
    if (options_.insat) {
        insat_.emplace(
            cell.config.robot.limits, [this](const JointVector& q) { return clearance(q); }, segment_settings_,
            options_.insat_settings);
    }
    const Eigen::Isometry3d T_world_tool0 = cell.T_world_base * forward_tool0(cell.geometry(), cell.config.robot.home);
    home_plate_axes_ = T_world_tool0.linear();
    home_plate_center_ = T_world_tool0.translation() + cell.config.shield.offset * home_plate_axes_.col(2);
    home_plate_clear_ = plate_clear_of_inner_dome(home_plate_center_, home_plate_axes_);
}

bool TunnelPlanner::home_covers(const domes::CoverageQuery& tunnel_query) const {
    // The coverage analysis holds for any plate plane that every tunnel line crosses, not only
    // planes orthogonal to the centerline: give it the home plate itself as the nominal plate
    // (its normal as the axis, its edges as the roll) with the configured pose tolerances.
    domes::CoverageQuery query = tunnel_query;
    query.plate_center = home_plate_center_;
    query.axis = -home_plate_axes_.col(2);  // the way the ball must cross it
    if (query.axis.dot(tunnel_query.axis.normalized()) < std::cos(kMaxHomeTilt)) return false;
    const Eigen::Vector3d reference = domes::tunnel_coverage_at_roll(query, 0.0).reference_u;
    const Eigen::Vector3d u = home_plate_axes_.col(0);
    const double quarter = 0.5 * std::numbers::pi;
    double roll = std::atan2(query.axis.cross(reference).dot(u), reference.dot(u));
    roll -= quarter * std::floor(roll / quarter);  // the square repeats every quarter turn
    return domes::tunnel_coverage_at_roll(query, roll).covered;
}

bool TunnelPlanner::plate_clear_of_inner_dome(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes) const {
    // The ball must meet the plate before it touches D_i: plate and D_i a ball apart.
    const double half_side = 0.5 * cell_.config.shield.side;
    const geom::Shape plate = geom::rectangle(center, axes, half_side, half_side);
    const geom::Shape inner_dome = geom::box(cell_.inner.center, Eigen::Matrix3d::Identity(), cell_.inner.half);
    return geom::distance(plate, inner_dome) >= cell_.config.ball_radius;
}

TrajectoryData TunnelPlanner::stay_at_home() const {
    TrajectoryData data;
    data.degree = kProfileDegree;
    data.control_points.assign(kProfileDegree + 1, cell_.config.robot.home);
    data.duration = kStayDuration;
    data.block_time = 0.0;
    data.centerline_distance = 0.0;
    data.shield_position = home_plate_center_;
    data.shield_normal = home_plate_axes_.col(2);
    data.goal = cell_.config.robot.home;
    return data;
}

double TunnelPlanner::straight_block_time(const JointVector& goal, const std::vector<JointVector>& control_points,
                                          double duration) const {
    const JointVector& home = cell_.config.robot.home;
    const JointVector delta = goal - home;
    const double delta_square = delta.squaredNorm();
    if (!(delta_square > 0.0)) return duration;
    // q = goal - sigma * delta. Joint moves bound the plate's: its centre moves at most
    // sum_j reach_j |dq_j| and its orientation turns by at most sum_j |dq_j|.
    const double position_rate = delta.cwiseAbs().dot(segment_settings_.reach);
    const double angle_rate = delta.cwiseAbs().sum();
    const double position_tolerance = kBlockToleranceShare * cell_.config.planner.pose_tolerance_position;
    const double angle_tolerance = kBlockToleranceShare * cell_.config.planner.pose_tolerance_angle;
    const double step =
        std::min(position_tolerance / position_rate, angle_tolerance / angle_rate) / kBlockSamplesPerStep;
    auto plate = [&](const JointVector& q) { return cell_.T_world_base * forward_tool0(cell_.geometry(), q); };
    const Eigen::Isometry3d final_pose = plate(goal);
    const double offset = cell_.config.shield.offset;
    const Eigen::Vector3d final_center = final_pose.translation() + offset * final_pose.linear().col(2);
    // The largest sigma such that every pose between it and the goal is within the tolerances:
    // each sample's error plus the most the plate can move before the next sample.
    double sigma_ok = 0.0;
    for (double sigma = 0.0; sigma < 1.0; sigma += step) {
        const Eigen::Isometry3d pose = plate(goal - sigma * delta);
        const Eigen::Vector3d center = pose.translation() + offset * pose.linear().col(2);
        const double angle = Eigen::AngleAxisd(final_pose.linear().transpose() * pose.linear()).angle();
        if ((center - final_center).norm() + step * position_rate > position_tolerance ||
            angle + step * angle_rate > angle_tolerance)
            break;
        sigma_ok = std::min(1.0, sigma + step);
    }
    // Every profile of the family is monotone in its fraction of the segment, so the shield
    // stays within the tolerances from the first time the fraction reaches 1 - sigma_ok.
    SplineTrajectory trajectory;
    trajectory.control_points = control_points;
    trajectory.duration = duration;
    const double fraction_needed = 1.0 - sigma_ok;
    double before = 0.0, after = duration;
    for (int i = 0; i < 50; ++i) {
        const double t = 0.5 * (before + after);
        ((trajectory.at(t) - home).dot(delta) / delta_square >= fraction_needed ? after : before) = t;
    }
    return after;
}

double TunnelPlanner::clearance(const JointVector& q) const { return cell_.collision->clearance(q); }

TunnelGoals TunnelPlanner::goals(std::int32_t outer_cell, std::int32_t inner_cell) const {
    TunnelGoals goals;
    TunnelGoals& result = goals;
    const CellConfig& config = cell_.config;
    if (domes::tunnel_openness(cell_.outer, cell_.inner, outer_cell, inner_cell).pinched()) {
        result.reason = static_cast<std::uint32_t>(table::Unreachable::kPinched);
        return result;
    }
    const domes::Tunnel tunnel = domes::make_tunnel(cell_.outer, cell_.inner, outer_cell, inner_cell);

    domes::CoverageQuery coverage{};
    cell_.outer.cell_corners(outer_cell, coverage.outer_corners);
    cell_.inner.cell_corners(inner_cell, coverage.inner_corners);
    coverage.axis = tunnel.axis;
    coverage.shield_side = config.shield.side;
    coverage.ball_radius = config.ball_radius;
    coverage.position_tolerance = config.planner.pose_tolerance_position;
    coverage.angle_tolerance = config.planner.pose_tolerance_angle;
    if (home_plate_clear_ && home_covers(coverage)) {
        result.covered_at_home = true;
        return result;
    }

    const int target_count = config.domes.targets_per_tunnel;
    std::vector<GoalTarget>& targets = goals.targets;
    const Eigen::Vector3d tunnel_axis = tunnel.axis.normalized();
    for (int k = 0; k < target_count; ++k) {
        const double distance = tunnel.length * (k + 1) / (target_count + 1);
        const Eigen::Vector3d on_centerline = tunnel.outer_center + distance * tunnel.axis;
        // The plate need not sit on the centerline square to it: any pose the coverage analysis
        // proves to block the tunnel will do. Poses part of the way toward the home plate
        // (sideways across the tunnel and tilted toward its normal) are shorter moves; each one
        // is proven by tunnel_coverage like the centerline pose itself.
        const Eigen::Vector3d to_home = home_plate_center_ - on_centerline;
        const Eigen::Vector3d sideways = to_home - to_home.dot(tunnel_axis) * tunnel_axis;
        for (const double towards_home : kTowardsHome) {
            coverage.plate_center = on_centerline + towards_home * sideways;
            const Eigen::Vector3d crossing =
                (1.0 - towards_home) * tunnel_axis - towards_home * home_plate_axes_.col(2);
            if (!(crossing.norm() > 1e-9) || crossing.normalized().dot(tunnel_axis) < std::cos(kMaxHomeTilt)) break;
            coverage.axis = crossing.normalized();
            const domes::CoverageResult covered = domes::tunnel_coverage(coverage);
            if (!covered.covered) break;  // farther toward home rarely covers again: not worth the IK
            GoalTarget target;
            target.centerline_distance = (coverage.plate_center - tunnel.outer_center).dot(tunnel_axis);
            target.plate_center = coverage.plate_center;
            target.plate_axes.col(0) = covered.plate_u;
            target.plate_axes.col(1) = covered.plate_v;
            target.plate_axes.col(2) = -coverage.axis;
            if (target.plate_axes.determinant() < 0.0) target.plate_axes.col(1) = -covered.plate_v;
            if (!plate_clear_of_inner_dome(target.plate_center, target.plate_axes)) continue;
            targets.push_back(target);
        }
    }
    result.covering_targets = static_cast<int>(targets.size());
    if (targets.empty()) {
        result.reason = static_cast<std::uint32_t>(table::Unreachable::kNotCovered);
        return result;
    }

    const JointVector& home = config.robot.home;
    const Eigen::Isometry3d T_base_world = cell_.T_world_base.inverse();
    std::vector<GoalCandidate>& candidates = goals.candidates;
    IkSolutions solutions;
    for (std::size_t t = 0; t < targets.size(); ++t) {
        const GoalTarget& target = goals.targets[t];
        for (int roll = 0; roll < kEquivalentRolls; ++roll) {
            // tool0 z is the plate normal; the plate's front face is `offset` out along it.
            const Eigen::Matrix3d R_world_tool0 =
                target.plate_axes *
                Eigen::AngleAxisd(roll * 0.5 * std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            Eigen::Isometry3d T_world_tool0 = Eigen::Isometry3d::Identity();
            T_world_tool0.linear() = R_world_tool0;
            T_world_tool0.translation() = target.plate_center - config.shield.offset * R_world_tool0.col(2);
            const int count =
                inverse_tool0(cell_.geometry(), config.robot.limits, T_base_world * T_world_tool0, solutions);
            result.ik_solutions += count;
            for (int s = 0; s < count; ++s) {
                GoalCandidate candidate;
                candidate.goal = solutions.q[s];
                candidate.duration = profiles_.fastest(candidate.goal - home, config.robot.limits).duration;
                candidate.target = static_cast<int>(t);
                candidates.push_back(candidate);
            }
        }
    }
    if (candidates.empty()) {
        result.reason = static_cast<std::uint32_t>(table::Unreachable::kNoIk);
        return result;
    }
    // Ties broken by target then joint values, so the result never depends on sort internals.
    std::sort(candidates.begin(), candidates.end(), [](const GoalCandidate& a, const GoalCandidate& b) {
        if (a.duration != b.duration) return a.duration < b.duration;
        if (a.target != b.target) return a.target < b.target;
        return std::lexicographical_compare(a.goal.data(), a.goal.data() + kJointCount, b.goal.data(),
                                            b.goal.data() + kJointCount);
    });
    return goals;
}

TunnelPlan TunnelPlanner::plan(std::int32_t outer_cell, std::int32_t inner_cell) const {
    TunnelPlan result;
    TunnelGoals goals = this->goals(outer_cell, inner_cell);
    result.covered_at_home = goals.covered_at_home;
    result.covering_targets = goals.covering_targets;
    result.ik_solutions = goals.ik_solutions;
    if (goals.covered_at_home) {
        result.trajectory = stay_at_home();
        return result;
    }
    if (goals.reason != 0) {
        result.reason = goals.reason;
        return result;
    }
    const CellConfig& config = cell_.config;
    const JointVector& home = config.robot.home;
    std::vector<GoalCandidate>& candidates = goals.candidates;
    auto record = [&](const GoalCandidate& candidate, std::vector<JointVector> control_points, double duration,
                      bool straight) {
        const GoalTarget& target = goals.targets[static_cast<std::size_t>(candidate.target)];
        TrajectoryData data;
        data.degree = kProfileDegree;
        data.control_points = std::move(control_points);
        data.duration = duration;
        data.block_time = straight ? straight_block_time(candidate.goal, data.control_points, duration) : duration;
        data.centerline_distance = target.centerline_distance;
        data.shield_position = target.plate_center;
        data.shield_normal = target.plate_axes.col(2);
        data.goal = candidate.goal;
        result.trajectory = std::move(data);
    };
    const ClearanceFunction clearance_at = [this](const JointVector& q) { return clearance(q); };
    for (const GoalCandidate& candidate : candidates) {
        ++result.collision_checked;
        if (!check_segment(home, candidate.goal, clearance_at, segment_settings_).free) continue;
        if (candidate.duration > config.planner.max_duration) {
            // The fastest free candidate is already too slow: so is every later one.
            result.reason = static_cast<std::uint32_t>(table::Unreachable::kTooSlow);
            return result;
        }
        record(candidate, straight_trajectory(home, candidate.goal, profiles_, config.robot.limits).control_points,
               candidate.duration, true);
        return result;
    }
    if (insat_) {
        if (auto detour = plan_detour(candidates, result))
            record(candidates[detour->second], std::move(detour->first.control_points), detour->first.duration, false);
    }
    if (!result.trajectory && result.reason == 0)
        result.reason = static_cast<std::uint32_t>(table::Unreachable::kAllColliding);
    return result;
}

std::optional<std::pair<SplineTrajectory, std::size_t>> TunnelPlanner::plan_detour(
    std::vector<GoalCandidate>& candidates, TunnelPlan& result) const {
    const auto started = std::chrono::steady_clock::now();
    const JointVector& home = cell_.config.robot.home;
    const JointLimits& limits = cell_.config.robot.limits;
    // A goal that itself collides cannot be reached by any detour.
    std::erase_if(candidates, [&](const GoalCandidate& candidate) {
        return !(clearance(candidate.goal) >= segment_settings_.min_clearance);
    });
    for (GoalCandidate& candidate : candidates)
        candidate.duration = lower_bound_duration(candidate.goal - home, limits);
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const GoalCandidate& a, const GoalCandidate& b) { return a.duration < b.duration; });
    std::optional<SplineTrajectory> best;
    std::size_t best_candidate = 0;
    std::vector<JointVector> tried;
    for (std::size_t c = 0; c < candidates.size() && result.insat_plans < options_.insat_candidates; ++c) {
        if (best && candidates[c].duration >= best->duration) break;
        // The plate is square: rolls by quarter turns (J6 alone) sweep the same arm, so a goal
        // differing from a tried one only in J6 teaches the search nothing new.
        const auto same_arm = [&](const JointVector& q) {
            return (q.head<5>() - candidates[c].goal.head<5>()).norm() < 1e-6;
        };
        if (std::any_of(tried.begin(), tried.end(), same_arm)) continue;
        tried.push_back(candidates[c].goal);
        const int expansions =
            std::min(insat_->settings().max_expansions, options_.insat_expansion_budget - result.insat_expansions);
        if (expansions <= 0) break;
        const InsatResult found = insat_->plan(home, candidates[c].goal, expansions);
        ++result.insat_plans;
        result.insat_expansions += found.stats.expansions;
        if (found.trajectory && (!best || found.trajectory->duration < best->duration)) {
            best = found.trajectory;
            best_candidate = c;
        }
    }
    result.insat_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (!best) return std::nullopt;
    if (best->duration > cell_.config.planner.max_duration) {
        result.reason = static_cast<std::uint32_t>(table::Unreachable::kTooSlow);
        return std::nullopt;
    }
    result.insat_recovered = true;
    return std::make_pair(std::move(*best), best_candidate);
}

}  // namespace parry::plan
