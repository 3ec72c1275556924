#pragma once
// The online sampling baseline: OMPL's RRT-Connect in joint space, then (full strength) OMPL's
// path simplifier (vertex reduction, shortcutting, B-spline smoothing). Collision checking is
// OMPL's discrete motion check against the robot inflated by planning_margin (so that what it
// misses between samples is covered), and the final path is re-checked densely with the
// project's certified segment checker at the real margin: a path that fails it is no solution.
#include <cstdint>
#include <vector>

#include "plan/straight_line_planner.hpp"

namespace parry::plan {

struct RrtConnectSettings {
    double planning_margin = 0.01;  // m, extra clearance OMPL's checker demands
    double resolution = 0.02;       // rad, OMPL's motion-check step (converted to its extent fraction)
};

struct GeometricPlan {
    bool solved = false;
    std::vector<JointVector> path;  // start .. goal
    double plan_time = 0.0;         // s, RRT-Connect
    double simplify_time = 0.0;     // s, simplifier and the certified re-check
};

class RrtConnectPlanner {
public:
    RrtConnectPlanner(const JointLimits& limits, ClearanceFunction clearance, const SegmentCheckSettings& check,
                      const RrtConnectSettings& settings = {});

    // One query within time_budget seconds; simplify = false leaves the raw tree path.
    [[nodiscard]] GeometricPlan plan(const JointVector& start, const JointVector& goal, double time_budget,
                                     bool simplify) const;

    // OMPL's generator is global: seed it once, before any planner exists, for repeatable runs.
    static void seed(std::uint32_t seed);

private:
    JointLimits limits_;
    ClearanceFunction clearance_;
    SegmentCheckSettings check_;
    RrtConnectSettings settings_;
};

}  // namespace parry::plan
