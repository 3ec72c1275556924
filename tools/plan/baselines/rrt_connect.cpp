#include "plan/baselines/rrt_connect.hpp"

#include <chrono>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

namespace parry::plan {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

JointVector to_joints(const ob::State* state) {
    const auto* values = state->as<ob::RealVectorStateSpace::StateType>();
    JointVector q;
    for (int j = 0; j < kJointCount; ++j) q[j] = values->values[j];
    return q;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

RrtConnectPlanner::RrtConnectPlanner(const JointLimits& limits, ClearanceFunction clearance,
                                     const SegmentCheckSettings& check, const RrtConnectSettings& settings)
    : limits_(limits), clearance_(std::move(clearance)), check_(check), settings_(settings) {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
}

void RrtConnectPlanner::seed(std::uint32_t seed) { ompl::RNG::setSeed(seed); }

GeometricPlan RrtConnectPlanner::plan(const JointVector& start, const JointVector& goal, double time_budget,
                                      bool simplify) const {
    GeometricPlan result;
    const auto started = std::chrono::steady_clock::now();
    auto space = std::make_shared<ob::RealVectorStateSpace>(kJointCount);
    ob::RealVectorBounds bounds(kJointCount);
    for (int j = 0; j < kJointCount; ++j) {
        bounds.setLow(static_cast<unsigned>(j), limits_.lower[j]);
        bounds.setHigh(static_cast<unsigned>(j), limits_.upper[j]);
    }
    space->setBounds(bounds);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    const double required = check_.min_clearance + settings_.planning_margin;
    si->setStateValidityChecker(
        [this, required](const ob::State* state) { return clearance_(to_joints(state)) >= required; });
    si->setStateValidityCheckingResolution(settings_.resolution / space->getMaximumExtent());
    si->setup();
    ob::ScopedState<> from(space), to(space);
    for (int j = 0; j < kJointCount; ++j) {
        from[static_cast<unsigned>(j)] = start[j];
        to[static_cast<unsigned>(j)] = goal[j];
    }
    auto problem = std::make_shared<ob::ProblemDefinition>(si);
    problem->setStartAndGoalStates(from, to);
    // Through a PlannerPtr: RRTConnect's own solve(double) is hidden by its override.
    ob::PlannerPtr planner(new og::RRTConnect(si));
    planner->setProblemDefinition(problem);
    planner->setup();
    const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(time_budget));
    result.plan_time = seconds_since(started);
    if (status != ob::PlannerStatus::EXACT_SOLUTION) return result;
    const auto simplify_started = std::chrono::steady_clock::now();
    auto& path = *problem->getSolutionPath()->as<og::PathGeometric>();
    if (simplify) {
        og::PathSimplifier simplifier(si);
        simplifier.reduceVertices(path);
        simplifier.shortcutPath(path);
        simplifier.smoothBSpline(path);
    }
    for (unsigned i = 0; i < path.getStateCount(); ++i) result.path.push_back(to_joints(path.getState(i)));
    bool certified = true;
    for (std::size_t i = 1; i < result.path.size() && certified; ++i)
        certified = check_segment(result.path[i - 1], result.path[i], clearance_, check_).free;
    result.simplify_time = seconds_since(simplify_started);
    result.solved = certified;
    return result;
}

}  // namespace parry::plan
