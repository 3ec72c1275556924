#pragma once
// INSAT (the paper's Algorithm 2; Natarajan et al., INterleaved Search And Trajectory
// optimisation): weighted A* on a joint-space lattice whose every generated edge triggers a
// trajectory optimisation (insat_trajopt.hpp) over the whole ancestor chain, start -> ... ->
// parent -> successor, warm-started from the parent's trajectory. A successor is kept only if
// that full trajectory from the start is within every limit and certified collision-free
// (spline_check.hpp); when the optimum collides the best collision-free iterate of the duration
// search is used instead (INSAT's fallback on cached iterates). g is the cost of the whole
// trajectory (duration + w * path length), never a sum of edge costs. The search ends as soon
// as a trajectory to the goal exists (Algorithm 2, line 3): every expansion also tries the
// snap-to-goal edge.
//
// Lattice (after the authors' setup, steps snapped to the lattice): a grid of lattice_step rad
// around the start; 20 primitives: +-2 steps on each of J1-J4 and +-1 step on each of the six
// joints (the authors: +-7 deg on J1-J4 and +-4 deg on all six, on a 0.05 rad grid). Lattice
// edges are first checked as straight segments (check_segment), as the authors' successor
// generator does, so no optimisation is spent on an edge through an obstacle.
//
// Heuristic: the remaining move's Euclidean length in cruise time (joint j scaled by 1/v_j) plus
// w times its joint-space distance (the units of g), inflated by heuristic_weight. Not the
// time-optimal lower bound: that is a max over joints, flat in every joint but the slowest, and
// the greedy search floods those plateaus.
//
// Deterministic: no clocks, no threads; ties broken by node creation order. The work budget is
// a count of expansions, so a result never depends on machine speed.
#include <limits>
#include <optional>

#include "plan/insat_trajopt.hpp"
#include "plan/straight_line_planner.hpp"

namespace parry::plan {

struct InsatSettings {
    double lattice_step = 0.1;       // rad
    double heuristic_weight = 10.0;  // the authors' value
    int max_expansions = 40;
    TrajOptSettings trajopt;
};

struct InsatStats {
    int expansions = 0;
    int generated = 0;  // successors that passed the lattice-edge check
    int trajopts = 0;   // trajectory optimisations (one per generated edge, plus snaps)
    int qp_solves = 0;
    int optimum_collided = 0;  // the optimum collided but a cached iterate was free
    int rejected = 0;          // no limit-feasible, collision-free iterate
};

struct InsatResult {
    std::optional<SplineTrajectory> trajectory;
    InsatStats stats;
};

class InsatPlanner {
public:
    InsatPlanner(const JointLimits& limits, ClearanceFunction clearance, const SegmentCheckSettings& check,
                 const InsatSettings& settings = {});

    // max_expansions < 0: settings().max_expansions. time_budget (s) is for online use only:
    // a finite budget makes the result depend on machine speed.
    [[nodiscard]] InsatResult plan(const JointVector& start, const JointVector& goal, int max_expansions = -1,
                                   double time_budget = std::numeric_limits<double>::infinity()) const;

    [[nodiscard]] const InsatSettings& settings() const { return settings_; }
    // Lattice successors of q within the joint limits (the 20 primitives), for ePA*SE.
    [[nodiscard]] int primitive_count() const { return static_cast<int>(primitives_.size()); }
    [[nodiscard]] const JointVector& primitive(int i) const { return primitives_[static_cast<std::size_t>(i)]; }

private:
    JointLimits limits_;
    ClearanceFunction clearance_;
    SegmentCheckSettings check_;
    InsatSettings settings_;
    TrajectoryOptimizer optimizer_;
    std::vector<JointVector> primitives_;
};

}  // namespace parry::plan
