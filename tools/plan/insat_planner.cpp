#include "plan/insat_planner.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <queue>
#include <utility>

#include "plan/spline_check.hpp"

namespace parry::plan {
namespace {

using LatticeKey = std::array<long, kJointCount>;

struct Node {
    JointVector q;
    int parent = -1;
    double g = 0.0;
    bool closed = false;
    SplineTrajectory trajectory;  // start -> q, at rest at both ends (empty for the start)
};

struct OpenEntry {
    double f;
    int node;
    bool operator>(const OpenEntry& other) const { return f != other.f ? f > other.f : node > other.node; }
};

// The chain start -> ... -> q through the ancestors, without vertices on a straight run (a
// repeated primitive adds nothing for the optimiser to pass).
std::vector<JointVector> corner_chain(const std::vector<Node>& nodes, int node, const JointVector& next) {
    std::vector<JointVector> chain{next};
    for (int i = node; i >= 0; i = nodes[static_cast<std::size_t>(i)].parent)
        chain.push_back(nodes[static_cast<std::size_t>(i)].q);
    std::vector<JointVector> corners;
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        if (corners.size() >= 2) {
            const JointVector a = (corners.back() - corners[corners.size() - 2]).normalized();
            const JointVector b = (*it - corners.back()).normalized();
            if ((a - b).norm() < 1e-9) corners.pop_back();
        }
        corners.push_back(*it);
    }
    return corners;
}

}  // namespace

InsatPlanner::InsatPlanner(const JointLimits& limits, ClearanceFunction clearance, const SegmentCheckSettings& check,
                           const InsatSettings& settings)
    : limits_(limits),
      clearance_(std::move(clearance)),
      check_(check),
      settings_(settings),
      optimizer_(limits, settings.trajopt) {
    for (int j = 0; j < kJointCount; ++j) {
        for (int steps : {1, 2}) {
            if (steps == 2 && j >= 4) continue;
            for (int sign : {-1, 1}) {
                JointVector delta = JointVector::Zero();
                delta[j] = sign * steps * settings_.lattice_step;
                primitives_.push_back(delta);
            }
        }
    }
}

InsatResult InsatPlanner::plan(const JointVector& start, const JointVector& goal, int max_expansions,
                               double time_budget) const {
    InsatResult result;
    const auto started = std::chrono::steady_clock::now();
    auto out_of_time = [&] {
        return std::isfinite(time_budget) &&
               std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() > time_budget;
    };
    const int budget = max_expansions >= 0 ? max_expansions : settings_.max_expansions;
    const double w = settings_.trajopt.path_length_weight;
    auto heuristic = [&](const JointVector& q) {
        return settings_.heuristic_weight * ((goal - q).cwiseQuotient(limits_.velocity).norm() + w * (goal - q).norm());
    };
    auto key_of = [&](const JointVector& q) {
        LatticeKey key;
        for (int j = 0; j < kJointCount; ++j)
            key[static_cast<std::size_t>(j)] = std::lround((q[j] - start[j]) / settings_.lattice_step);
        return key;
    };
    // The first limit-feasible iterate (least cost first) whose whole trajectory is free.
    auto optimise = [&](const std::vector<JointVector>& chain,
                        const SplineTrajectory* warm) -> std::optional<SplineTrajectory> {
        ++result.stats.trajopts;
        TrajectoryOptimizer::Result opt = optimizer_.optimize(chain, warm);
        result.stats.qp_solves += opt.qp_solves;
        for (std::size_t i = 0; i < opt.iterates.size(); ++i) {
            if (!check_spline(opt.iterates[i], clearance_, check_).free) continue;
            if (i > 0) ++result.stats.optimum_collided;
            return std::move(opt.iterates[i]);
        }
        ++result.stats.rejected;
        return std::nullopt;
    };

    std::vector<Node> nodes;
    std::map<LatticeKey, int> index;
    std::priority_queue<OpenEntry, std::vector<OpenEntry>, std::greater<>> open;
    nodes.push_back(Node{start, -1, 0.0, false, {}});
    index[key_of(start)] = 0;
    open.push({heuristic(start), 0});

    while (!open.empty() && result.stats.expansions < budget && !out_of_time()) {
        const OpenEntry top = open.top();
        open.pop();
        Node& current = nodes[static_cast<std::size_t>(top.node)];
        if (current.closed || top.f != current.g + heuristic(current.q)) continue;  // stale entry
        current.closed = true;
        ++result.stats.expansions;
        const int parent = top.node;
        const SplineTrajectory* warm = parent == 0 ? nullptr : &nodes[static_cast<std::size_t>(parent)].trajectory;

        // Snap to the goal.
        if (check_segment(nodes[static_cast<std::size_t>(parent)].q, goal, clearance_, check_).free) {
            if (auto trajectory = optimise(corner_chain(nodes, parent, goal), warm)) {
                result.trajectory = std::move(trajectory);
                return result;
            }
        }
        for (const JointVector& delta : primitives_) {
            const JointVector q = nodes[static_cast<std::size_t>(parent)].q + delta;
            if (!limits_.contains(q)) continue;
            const LatticeKey key = key_of(q);
            const auto found = index.find(key);
            if (found != index.end() && nodes[static_cast<std::size_t>(found->second)].closed) continue;
            if (!check_segment(nodes[static_cast<std::size_t>(parent)].q, q, clearance_, check_).free) continue;
            ++result.stats.generated;
            std::optional<SplineTrajectory> trajectory =
                optimise(corner_chain(nodes, parent, q),
                         parent == 0 ? nullptr : &nodes[static_cast<std::size_t>(parent)].trajectory);
            if (!trajectory) continue;
            const double g = trajectory->cost;
            int child = 0;
            if (found == index.end()) {
                child = static_cast<int>(nodes.size());
                nodes.push_back(Node{q, parent, g, false, std::move(*trajectory)});
                index.emplace(key, child);
            } else {
                child = found->second;
                Node& existing = nodes[static_cast<std::size_t>(child)];
                if (g >= existing.g) continue;
                existing.parent = parent;
                existing.g = g;
                existing.trajectory = std::move(*trajectory);
            }
            open.push({g + heuristic(q), child});
        }
    }
    return result;
}

}  // namespace parry::plan
