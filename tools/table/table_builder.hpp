#pragma once
// Builds the table (or one shard of it): every tunnel of the cell planned by TunnelPlanner, in
// parallel, assembled in tunnel order so the output never depends on thread timing.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "cell/cell_setup.hpp"
#include "table/table_file.hpp"

namespace parry {

inline constexpr const char* kTableToolVersion = "parry-table 0.1.0";

struct BuildProgress {
    std::size_t done = 0;
    std::size_t total = 0;
    double elapsed = 0.0;  // s
};

struct BuildOptions {
    std::uint32_t shard_index = 0;
    std::uint32_t shard_count = 1;
    int jobs = 0;                                        // worker threads; 0 = one per core
    bool insat = true;                                   // INSAT detours where every straight trajectory collides
    int insat_expansion_budget = 80;                     // per tunnel (plan::TunnelPlannerOptions)
    std::function<void(const BuildProgress&)> progress;  // called from the calling thread
};

struct BuildSummary {
    std::size_t tunnels = 0;  // built in this shard
    std::size_t feasible = 0;
    std::size_t covered_at_home = 0;  // of the feasible: the shield at home already blocks them
    std::size_t by_reason[8] = {};    // index = table::Unreachable value
    double min_duration = 0.0, mean_duration = 0.0, max_duration = 0.0;  // s, feasible tunnels
    std::size_t collision_checked = 0;                                   // candidate trajectories collision-checked
    double wall_time = 0.0;                                              // s
    // INSAT, over the tunnels where every straight candidate collided and it ran.
    std::size_t insat_tunnels = 0;
    std::size_t insat_recovered = 0;  // of those, now with a trajectory
    std::size_t insat_too_slow = 0;   // of those, found only trajectories over planner.max_duration
    std::size_t insat_expansions = 0;
    double insat_time_total = 0.0, insat_time_max = 0.0;  // s, summed over worker threads
};

[[nodiscard]] bool build_table(const CellSetup& cell, const BuildOptions& options, TableContent& out,
                               BuildSummary& summary, std::string& error);

}  // namespace parry
