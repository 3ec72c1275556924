// Table figures for `make bench`: the online query (the paper: 0.109 ms; our target <= 1 us
// median) and the offline build throughput (tunnels planned per second). Runs from the
// repository root on board/sim/cell.toml (override with PARRY_BENCH_CELL).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <vector>
#include <cstdlib>
#include <memory>
#include <string>

#include "cell/cell_setup.hpp"
#include "parry/table_query.hpp"
#include "plan/tunnel_planner.hpp"
#include "table/sample_throws.hpp"
#include "table/table_builder.hpp"

namespace {

const char* bench_cell() {
    const char* cell = std::getenv("PARRY_BENCH_CELL");
    return cell != nullptr ? cell : "board/sim/cell.toml";
}

const parry::CellSetup& cell() {
    static const std::unique_ptr<parry::CellSetup> setup = [] {
        auto s = std::make_unique<parry::CellSetup>();
        std::string error;
        if (!parry::load_cell_setup(bench_cell(), *s, error)) {
            std::fprintf(stderr, "table_bench: %s\n", error.c_str());
            std::exit(1);
        }
        return s;
    }();
    return *setup;
}

// Built once per run into a temporary file, then mapped like the firmware maps it.
const parry::TableView& table() {
    static parry::TableView view;
    if (!view.is_open()) {
        parry::TableContent content;
        parry::BuildSummary summary;
        std::string error;
        const std::string path = "/tmp/parry-bench-" + std::to_string(getpid()) + ".parry";
        if (!parry::build_table(cell(), parry::BuildOptions{}, content, summary, error) ||
            !parry::write_table(content, path, error)) {
            std::fprintf(stderr, "table_bench: %s\n", error.c_str());
            std::exit(1);
        }
        std::fprintf(stderr, "table_bench: built %zu tunnels in %.1f s (%.0f tunnels/s, %zu feasible)\n",
                     summary.tunnels, summary.wall_time, static_cast<double>(summary.tunnels) / summary.wall_time,
                     summary.feasible);
        parry::ErrorText load_error;
        if (view.open(path.c_str(), cell().cell_hash, load_error) != parry::LoadStatus::kOk) {
            std::fprintf(stderr, "table_bench: %s\n", load_error.c_str());
            std::exit(1);
        }
        std::remove(path.c_str());  // the mapping stays valid
    }
    return view;
}

void BM_TableQuery(benchmark::State& state) {
    const parry::TableQuery query(table());
    const auto throws = parry::sample_throws(query.inner(), parry::ThrowDistribution{}, 1024, 7);
    std::size_t i = 0;
    int answered = 0;
    for (auto _ : state) {
        const parry::TableAnswer answer = query.query_world(throws[i++ & 1023].path);
        answered += answer.status == parry::AnswerStatus::kTrajectory;
        benchmark::DoNotOptimize(answer);
    }
    state.counters["answered"] = benchmark::Counter(answered, benchmark::Counter::kAvgIterations);
}
// Repeated so the report carries min / median / max over runs, not only a mean.
BENCHMARK(BM_TableQuery)
    ->Repetitions(9)
    ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); })
    ->ComputeStatistics("max", [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); })
    ->ReportAggregatesOnly(true);

void BM_PlanOneTunnel(benchmark::State& state) {
    const parry::plan::TunnelPlanner planner(cell());
    const std::int32_t inner_count = cell().inner.cell_count;
    const std::int64_t tunnels = static_cast<std::int64_t>(cell().outer.cell_count) * inner_count;
    std::int64_t t = 0;
    for (auto _ : state) {
        // A fixed stride through all tunnels, so the mix of easy and hard ones is representative.
        const auto plan =
            planner.plan(static_cast<std::int32_t>(t / inner_count), static_cast<std::int32_t>(t % inner_count));
        benchmark::DoNotOptimize(plan);
        t = (t + 97) % tunnels;
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlanOneTunnel)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
