#include "table/table_builder.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "plan/tunnel_planner.hpp"

namespace parry {

bool build_table(const CellSetup& cell, const BuildOptions& options, TableContent& out, BuildSummary& summary,
                 std::string& error) {
    const auto start = std::chrono::steady_clock::now();
    plan::TunnelPlannerOptions planner_options;
    planner_options.insat = options.insat;
    planner_options.insat_expansion_budget = options.insat_expansion_budget;
    const plan::TunnelPlanner planner(cell, planner_options);
    if (planner.clearance(cell.config.robot.home) <= 0.0) {
        Eigen::Isometry3d frames[kArmFrameCount];
        forward_links(cell.geometry(), cell.config.robot.home, frames);
        error = cell.config_path + ": robot.home is in collision (" +
                cell.collision->describe(cell.collision->closest_pair_arm(frames)).c_str() + ")";
        return false;
    }
    if (options.shard_count == 0 || options.shard_index >= options.shard_count) {
        error = "shard " + std::to_string(options.shard_index) + "/" + std::to_string(options.shard_count) +
                " does not exist: K/N needs 0 <= K < N";
        return false;
    }

    out = TableContent{};
    out.dome = make_dome_section(cell.inner, cell.outer, cell.T_world_base, cell.config.domes.cell_size,
                                 cell.config.shield.side, cell.config.ball_radius, cell.config.robot.home);
    out.cell_hash = cell.cell_hash;
    out.shard_index = options.shard_index;
    out.shard_count = options.shard_count;
    out.tool_version = kTableToolVersion;
    out.reset_tunnels();

    const std::size_t total = out.tunnel_count();
    const auto [first, last] = shard_tunnel_range(total, options.shard_index, options.shard_count);
    for (std::size_t t = 0; t < total; ++t) {
        if (t < first || t >= last) out.set_unreachable(t, table::Unreachable::kOtherShard);
    }
    const std::size_t inner_count = static_cast<std::size_t>(cell.inner.cell_count);
    std::vector<plan::TunnelPlan> plans(last - first);
    std::atomic<std::size_t> next{first};
    std::atomic<std::size_t> done{0};
    auto work = [&] {
        for (;;) {
            const std::size_t t = next.fetch_add(1);
            if (t >= last) return;
            plans[t - first] =
                planner.plan(static_cast<std::int32_t>(t / inner_count), static_cast<std::int32_t>(t % inner_count));
            done.fetch_add(1);
        }
    };
    const int jobs =
        options.jobs > 0 ? options.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> workers;
    for (int j = 0; j < jobs; ++j) workers.emplace_back(work);
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    while (done.load() < plans.size()) {
        if (options.progress) options.progress(BuildProgress{done.load(), plans.size(), elapsed()});
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (std::thread& worker : workers) worker.join();
    if (options.progress) options.progress(BuildProgress{plans.size(), plans.size(), elapsed()});

    summary = BuildSummary{};
    summary.tunnels = plans.size();
    double duration_sum = 0.0;
    for (std::size_t k = 0; k < plans.size(); ++k) {
        plan::TunnelPlan& plan = plans[k];
        summary.collision_checked += static_cast<std::size_t>(plan.collision_checked);
        summary.covered_at_home += plan.covered_at_home ? 1u : 0u;
        if (plan.insat_plans > 0) {
            ++summary.insat_tunnels;
            summary.insat_recovered += plan.insat_recovered ? 1u : 0u;
            summary.insat_too_slow += plan.reason == static_cast<std::uint32_t>(table::Unreachable::kTooSlow) ? 1u : 0u;
            summary.insat_expansions += static_cast<std::size_t>(plan.insat_expansions);
            summary.insat_time_total += plan.insat_time;
            summary.insat_time_max = std::max(summary.insat_time_max, plan.insat_time);
        }
        if (plan.trajectory) {
            const double d = plan.trajectory->duration;
            summary.min_duration = summary.feasible == 0 ? d : std::min(summary.min_duration, d);
            summary.max_duration = std::max(summary.max_duration, d);
            duration_sum += d;
            ++summary.feasible;
            out.set_trajectory(first + k, std::move(*plan.trajectory));
        } else {
            ++summary.by_reason[plan.reason & 7u];
            out.set_unreachable(first + k, static_cast<table::Unreachable>(plan.reason));
        }
    }
    summary.mean_duration = summary.feasible > 0 ? duration_sum / static_cast<double>(summary.feasible) : 0.0;
    summary.wall_time = elapsed();
    return true;
}

}  // namespace parry
