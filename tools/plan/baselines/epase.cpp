#include "plan/baselines/epase.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <queue>

namespace parry::plan {

EpasePlanner::EpasePlanner(const JointLimits& limits, ClearanceFunction clearance, const SegmentCheckSettings& check,
                           const InsatSettings& lattice, int threads)
    : limits_(limits),
      clearance_(std::move(clearance)),
      check_(check),
      lattice_(lattice),
      threads_(std::max(1, threads)) {
    const InsatPlanner insat(limits, clearance_, check, lattice);
    for (int i = 0; i < insat.primitive_count(); ++i) primitives_.push_back(insat.primitive(i));
}

SearchPlan EpasePlanner::plan(const JointVector& start, const JointVector& goal, double time_budget) const {
    SearchPlan result;
    const auto started = std::chrono::steady_clock::now();
    auto cost = [&](const JointVector& a, const JointVector& b) {
        return (b - a).cwiseQuotient(limits_.velocity).norm();
    };
    auto heuristic = [&](const JointVector& q) { return lattice_.heuristic_weight * cost(q, goal); };
    using Key = std::array<long, kJointCount>;
    auto key_of = [&](const JointVector& q) {
        Key key;
        for (int j = 0; j < kJointCount; ++j)
            key[static_cast<std::size_t>(j)] = std::lround((q[j] - start[j]) / lattice_.lattice_step);
        return key;
    };
    struct Node {
        JointVector q;
        int parent;
        double g;
        bool closed;
    };
    std::vector<Node> nodes{{start, -1, 0.0, false}};
    std::map<Key, int> index{{key_of(start), 0}};
    using Entry = std::pair<double, int>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
    open.push({heuristic(start), 0});
    auto finish = [&](int node) {
        result.path.push_back(goal);
        for (int i = node; i >= 0; i = nodes[static_cast<std::size_t>(i)].parent)
            result.path.push_back(nodes[static_cast<std::size_t>(i)].q);
        std::reverse(result.path.begin(), result.path.end());
        result.solved = true;
    };
    while (!open.empty() &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() < time_budget) {
        const auto [f, id] = open.top();
        open.pop();
        if (nodes[static_cast<std::size_t>(id)].closed ||
            f != nodes[static_cast<std::size_t>(id)].g + heuristic(nodes[static_cast<std::size_t>(id)].q))
            continue;
        nodes[static_cast<std::size_t>(id)].closed = true;
        ++result.expansions;
        const JointVector q = nodes[static_cast<std::size_t>(id)].q;
        // The batch: snap-to-goal first, then every primitive within the limits.
        std::vector<JointVector> targets{goal};
        for (const JointVector& delta : primitives_) {
            const JointVector next = q + delta;
            if (!limits_.contains(next)) continue;
            const auto found = index.find(key_of(next));
            if (found != index.end() && nodes[static_cast<std::size_t>(found->second)].closed) continue;
            targets.push_back(next);
        }
        std::vector<char> free(targets.size(), 0);
        std::vector<std::future<void>> workers;
        for (int t = 0; t < threads_; ++t) {
            workers.push_back(std::async(std::launch::async, [&, t] {
                for (std::size_t e = static_cast<std::size_t>(t); e < targets.size();
                     e += static_cast<std::size_t>(threads_))
                    free[e] = check_segment(q, targets[e], clearance_, check_).free ? 1 : 0;
            }));
        }
        for (auto& w : workers) w.get();
        if (free[0]) {
            finish(id);
            return result;
        }
        for (std::size_t e = 1; e < targets.size(); ++e) {
            if (!free[e]) continue;
            const double g = nodes[static_cast<std::size_t>(id)].g + cost(q, targets[e]);
            const Key key = key_of(targets[e]);
            const auto found = index.find(key);
            int child = 0;
            if (found == index.end()) {
                child = static_cast<int>(nodes.size());
                nodes.push_back({targets[e], id, g, false});
                index.emplace(key, child);
            } else {
                child = found->second;
                if (g >= nodes[static_cast<std::size_t>(child)].g) continue;
                nodes[static_cast<std::size_t>(child)].g = g;
                nodes[static_cast<std::size_t>(child)].parent = id;
            }
            open.push({g + heuristic(targets[e]), child});
        }
    }
    return result;
}

}  // namespace parry::plan
