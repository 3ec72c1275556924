// One EGM cycle of the simulated cell (tools/sim/sim_cell): four 1 ms physics steps, each the
// control law, the ball's RK4 step, MuJoCo kinematics + contacts over the cell's explicit pairs
// and two inverse-dynamics passes. Items per second = EGM cycles; physics steps/s is 4x that.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>

#include "../repo_file.hpp"
#include "sim/sim_cell.hpp"

namespace {

using namespace parry;

void BM_SimCycle(benchmark::State& state) {
    CellSetup cell;
    std::string error;
    if (!load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) {
        state.SkipWithError(error.c_str());
        return;
    }
    auto model = sim::SimModel::load(cell, error);
    sim::EgmMotionConfig motion;
    motion.velocity_limit = cell.limits().velocity;
    sim::SimCell world(cell, *model, motion);
    sim::Launcher launcher(cell.config, sim::protocol_distribution(sim::Protocol::kSim), 1);
    const bool with_ball = state.range(0) != 0;
    // A reference that keeps the arm moving: a slow sweep of J1 around home.
    JointVector reference = cell.config.robot.home;
    EgmSensor sensor;
    sensor.has_planned = true;
    sensor.planned.has_joints = true;
    for (auto _ : state) {
        if (with_ball && !world.ball_in_flight()) world.launch(launcher.next());
        reference[0] = cell.config.robot.home[0] + 0.3 * std::sin(world.time());
        sensor.planned.joints = egm_joints_to_degrees(reference);
        (void)world.apply_sensor(sensor, world.time());
        world.advance_cycle();
        if (world.ball_in_flight() && world.time() > 100.0) world.park_ball();
        benchmark::DoNotOptimize(world.ball());
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["physics_steps_per_s"] =
        benchmark::Counter(static_cast<double>(state.iterations() * sim::kStepsPerCycle), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimCycle)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
