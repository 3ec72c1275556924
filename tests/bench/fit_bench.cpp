// The per-frame fit cost for `make bench` (target: <= 20 us with 60 observations): one frame of
// the drag fit (warm-started, perception.gauss_newton_iterations iterations), the paper's
// parabola on the same window, and the dome crossing prediction with covariance.
#include <benchmark/benchmark.h>

#include <random>

#include "../support/throw_sim.hpp"
#include "fit/trajectory_fit.hpp"
#include "predict/crossing_predictor.hpp"

namespace {

namespace sim = parry::sim_throw;

struct Scene {
    parry::DomeGrid outer =
        parry::DomeGrid::make(Eigen::Vector3d(0.1, 0.0, 1.0), Eigen::Vector3d(0.95, 1.05, 0.85), 0x35, 0.25);
    parry::DomeGrid inner =
        parry::DomeGrid::make(Eigen::Vector3d(0.1, 0.0, 1.0), Eigen::Vector3d(0.3, 0.4, 0.5), 0x35, 0.25);
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.45));
    std::vector<parry::fit::Observation> frames;

    explicit Scene(int count) {
        std::mt19937_64 rng(1);
        while (static_cast<int>(frames.size()) < count) {
            const sim::Flight f = sim::random_flight(rng, inner, T_world_base, sim::reference_drag(), 11.0, 12.0);
            const sim::StereoCamera camera = sim::forward_camera(T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 1400.0);
            frames = sim::observe(f, camera, T_world_base, inner, 100.0, &rng);
        }
        frames.resize(static_cast<std::size_t>(count));
    }
};

// The window holds `count` observations and a warm estimate; each iteration refits it.
void BM_DragFit(benchmark::State& state) {
    const int count = static_cast<int>(state.range(0));
    const Scene scene(count);
    parry::PerceptionConfig config;
    config.gauss_newton_iterations = static_cast<int>(state.range(1));
    parry::fit::TrajectoryFitter fitter(config, Eigen::Vector3d(0.0, 0.0, -9.81));
    parry::fit::TrajectoryEstimate estimate;
    for (const auto& o : scene.frames) {
        (void)fitter.add(o);
        (void)fitter.fit(estimate);
    }
    for (auto _ : state) {
        benchmark::DoNotOptimize(fitter.fit(estimate));
        benchmark::ClobberMemory();
    }
    state.counters["observations"] = count;
    state.counters["iterations"] = config.gauss_newton_iterations;
}
BENCHMARK(BM_DragFit)
    ->Args({60, 2})
    ->Args({60, 1})
    ->Args({60, 3})
    ->Args({30, 2})
    ->Args({128, 2})
    ->Unit(benchmark::kMicrosecond);

void BM_PaperParabola(benchmark::State& state) {
    const Scene scene(60);
    parry::fit::TrajectoryFitter fitter(parry::PerceptionConfig{}, Eigen::Vector3d(0.0, 0.0, -9.81));
    for (const auto& o : scene.frames) (void)fitter.add(o);
    parry::fit::TrajectoryEstimate estimate;
    for (auto _ : state) benchmark::DoNotOptimize(fitter.fit_paper_parabola(estimate));
    state.counters["observations"] = 60;
}
BENCHMARK(BM_PaperParabola)->Unit(benchmark::kMicrosecond);

void BM_CrossingPrediction(benchmark::State& state) {
    const Scene scene(60);
    const parry::PerceptionConfig config;
    parry::fit::TrajectoryFitter fitter(config, Eigen::Vector3d(0.0, 0.0, -9.81));
    parry::fit::TrajectoryEstimate estimate;
    for (const auto& o : scene.frames) {
        (void)fitter.add(o);
        (void)fitter.fit(estimate);
    }
    const parry::predict::CrossingPredictor predictor(scene.outer, scene.inner, scene.T_world_base, config);
    parry::predict::CrossingPrediction prediction;
    for (auto _ : state) benchmark::DoNotOptimize(predictor.predict(estimate, prediction));
}
BENCHMARK(BM_CrossingPrediction)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
