// The six-joint online trajectory plan over a fixed seeded mix of starts and targets: mostly
// inside the limits, one in eight starting outside them (braking), one in five with a moving
// target. Besides Google Benchmark's mean, a steady-clock pass prints the per-call median, p99
// and maximum, the figures a control cycle budgets against.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "parry/online_trajectory.hpp"

namespace parry {
namespace {

struct Case {
    JointVector q0, qd0, qdd0, qf, qdf;
};

struct Workload {
    JointLimits limits;
    std::vector<Case> cases;
};

const Workload& workload() {
    static const Workload w = [] {
        Workload out;
        std::mt19937_64 rng(1600);
        auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
        for (int j = 0; j < kJointCount; ++j) {
            out.limits.velocity[j] = uniform(2.0, 6.0);
            out.limits.acceleration[j] = uniform(10.0, 60.0);
            out.limits.jerk[j] = uniform(200.0, 1500.0);
        }
        for (int i = 0; i < 4096; ++i) {
            Case c;
            const double k = i % 8 == 0 ? 1.5 : 0.9;
            const bool moving = i % 5 == 0;
            for (int j = 0; j < kJointCount; ++j) {
                c.q0[j] = uniform(-2.0, 2.0);
                c.qd0[j] = uniform(-k, k) * out.limits.velocity[j];
                c.qdd0[j] = uniform(-k, k) * out.limits.acceleration[j];
                c.qf[j] = uniform(-2.0, 2.0);
                c.qdf[j] = moving ? uniform(-0.5, 0.5) * out.limits.velocity[j] : 0.0;
            }
            out.cases.push_back(c);
        }
        return out;
    }();
    return w;
}

void BM_PlanSixJoints(benchmark::State& state) {
    const Workload& w = workload();
    otg::Trajectory traj;
    std::size_t next = 0;
    std::int64_t ok = 0;
    for (auto _ : state) {
        const Case& c = w.cases[next];
        ok += otg::plan(c.q0, c.qd0, c.qdd0, c.qf, c.qdf, w.limits, traj) == otg::OtgResult::kOk ? 1 : 0;
        benchmark::DoNotOptimize(traj);
        next = (next + 1) % w.cases.size();
    }
    state.counters["ok_share"] = benchmark::Counter(static_cast<double>(ok) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_PlanSixJoints);

void print_distribution() {
    const Workload& w = workload();
    constexpr int kCalls = 100'000;
    std::vector<double> us;
    us.reserve(kCalls);
    otg::Trajectory traj;
    int failed = 0;
    for (int i = 0; i < kCalls; ++i) {
        const Case& c = w.cases[static_cast<std::size_t>(i) % w.cases.size()];
        const auto t0 = std::chrono::steady_clock::now();
        const otg::OtgResult r = otg::plan(c.q0, c.qd0, c.qdd0, c.qf, c.qdf, w.limits, traj);
        const auto t1 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(traj);
        failed += r == otg::OtgResult::kOk ? 0 : 1;
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    std::sort(us.begin(), us.end());
    std::printf("otg::plan, six joints, %d calls: median %.2f us, p99 %.2f us, max %.2f us (%d not kOk)\n", kCalls,
                us[us.size() / 2], us[us.size() * 99 / 100], us.back(), failed);
}

}  // namespace
}  // namespace parry

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    parry::print_distribution();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
