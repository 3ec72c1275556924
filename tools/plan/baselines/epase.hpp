#pragma once
// The search baseline, REDUCED from ePA*SE (Mukherjee, Aine, Likhachev, SoCS 2022): weighted A*
// (w = 10, the authors' weight) on INSAT's lattice and primitives (plus snap-to-goal), edges
// being straight joint-space segments evaluated by the certified segment check. What is kept of
// ePA*SE: edge evaluation, the expensive part, runs in parallel, one thread per core. What is
// reduced: the evaluations of one expanded state's edges run concurrently (a batch per
// expansion) instead of ePA*SE's edge-level OPEN list with its independence check across
// states; the result is the same path wA* finds, only the wall time differs. The geometric
// path is then time-parameterised by TOPP-RA, as the paper did for its online baselines.
#include <vector>

#include "plan/insat_planner.hpp"

namespace parry::plan {

struct SearchPlan {
    bool solved = false;
    std::vector<JointVector> path;
    int expansions = 0;
};

class EpasePlanner {
public:
    EpasePlanner(const JointLimits& limits, ClearanceFunction clearance, const SegmentCheckSettings& check,
                 const InsatSettings& lattice, int threads);

    [[nodiscard]] SearchPlan plan(const JointVector& start, const JointVector& goal, double time_budget) const;

private:
    JointLimits limits_;
    ClearanceFunction clearance_;
    SegmentCheckSettings check_;
    InsatSettings lattice_;
    int threads_;
    std::vector<JointVector> primitives_;
};

}  // namespace parry::plan
