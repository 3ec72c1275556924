// Closed-form kinematics throughput over a fixed set of reachable poses of the IRB 1600-6/1.2.
// The poses come from uniformly random joint vectors within the URDF limits (fixed seed), so
// the mix of branches, turn expansions and rejected branches is that of the whole workspace.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "../repo_file.hpp"
#include "cell/robot_model.hpp"
#include "parry/kinematics.hpp"

namespace parry {
namespace {

constexpr int kPoseCount = 1024;

using parry::testing::repo_file;

struct Workload {
    RobotModel model;
    std::vector<JointVector> joints;
    std::vector<Eigen::Isometry3d> poses;
};

const Workload& workload() {
    static const Workload loaded = [] {
        Workload w;
        std::string error;
        if (!load_robot_model(repo_file("board/robots/irb1600_6_12.urdf"), w.model, error)) {
            std::fprintf(stderr, "ik_bench: %s\n", error.c_str());
            std::exit(1);
        }
        std::mt19937_64 rng(1600);
        for (int i = 0; i < kPoseCount; ++i) {
            JointVector q;
            for (int j = 0; j < kJointCount; ++j) {
                q[j] = std::uniform_real_distribution<double>(w.model.limits.lower[j], w.model.limits.upper[j])(rng);
            }
            w.joints.push_back(q);
            w.poses.push_back(forward_tool0(w.model.geometry, q));
        }
        return w;
    }();
    return loaded;
}

void BM_InverseTool0(benchmark::State& state) {
    const Workload& w = workload();
    IkSolutions solutions;
    std::size_t next = 0;
    std::int64_t solution_count = 0;
    for (auto _ : state) {
        solution_count += inverse_tool0(w.model.geometry, w.model.limits, w.poses[next], solutions);
        benchmark::DoNotOptimize(solutions);
        next = (next + 1) % w.poses.size();
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["solutions_per_pose"] =
        benchmark::Counter(static_cast<double>(solution_count) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_InverseTool0);

// The usual use: solve, then take the solution closest to where the arm is.
void BM_InverseTool0NearestToCurrent(benchmark::State& state) {
    const Workload& w = workload();
    IkSolutions solutions;
    std::size_t next = 0;
    for (auto _ : state) {
        const int count = inverse_tool0(w.model.geometry, w.model.limits, w.poses[next], solutions);
        benchmark::DoNotOptimize(count);
        benchmark::DoNotOptimize(nearest_solution_to(solutions, w.joints[next]));
        next = (next + 1) % w.poses.size();
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_InverseTool0NearestToCurrent);

void BM_ForwardTool0(benchmark::State& state) {
    const Workload& w = workload();
    std::size_t next = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(forward_tool0(w.model.geometry, w.joints[next]));
        next = (next + 1) % w.joints.size();
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardTool0);

void BM_ForwardLinks(benchmark::State& state) {
    const Workload& w = workload();
    Eigen::Isometry3d frames[kArmFrameCount];
    std::size_t next = 0;
    for (auto _ : state) {
        forward_links(w.model.geometry, w.joints[next], frames);
        benchmark::DoNotOptimize(frames);
        next = (next + 1) % w.joints.size();
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ForwardLinks);

}  // namespace
}  // namespace parry

BENCHMARK_MAIN();
