#pragma once
// parry-bench planners: the paper's Table I, measured side by side in one run. Seeded random
// projectiles (the paper's simulation protocol: 200 throws from 6-12 m crossing both domes, the
// pole in place; or the hardware protocol: 6-8 m, about 350 ms from first sight to impact) are
// served by the table (ours) and by online planners given the same goals (the tunnel's
// candidate shield poses and their IK solutions, tried in order of their time-optimal lower
// bound within the paper's 2 s budget):
//   * RRT-Connect, full strength: OMPL RRT-Connect + OMPL simplifier + TOPP-RA (v, a limits);
//   * RRT-Connect, the paper's variant: the raw RRT-Connect path fitted with B-splines (INSAT's
//     trajectory optimiser through the path's vertices), no simplifier;
//   * online INSAT (no table): the ablation.
// A block succeeds when query time + execution time (+ perception and overhead, hardware
// protocol) beat the ball to the shield plane, the trajectory is collision-free (certified) and
// the final shield pose stops the ball (its centre crosses the plate's square).
namespace parry::bench {

inline constexpr const char* kPlannerBenchUsage =
    "planners [--throws N] [--protocol sim|hardware] [--seed S] [--out DIR] [--table FILE] [--cell CELL.toml]";

int run_planner_bench(int argc, char** argv);

}  // namespace parry::bench
