// Perception accuracy on synthetic flights (printed tables), then the per-frame cost of the
// whole perception step (Google Benchmark). Flights: 6-12 m launches at 15-25 m/s toward the
// inner dome of board/sim/cell.toml (override with PARRY_BENCH_CELL), drag of the 0.1 kg,
// 0.05 m ball (k = 0.0221 1/m), seeded. Observations: a stereo camera 0.78 m from the protected
// object looking at the thrower, b = 0.12 m, sigma_px = 0.3, f = 700 px (672x376) or 1400 px
// (1280x720), 100 fps, sigma_z = z^2 sigma_px / (f b).
//
// Table 1: crossing error at D_o and D_i (mean, p95) against frames used: the drag fit and the
// paper's gravity-only unweighted parabola on the same frames. Table 2: the same against throw
// distance, at 20 frames. Table 3: the commit rule (perception.commit_probability, deadline from
// a 0.25 s block time), without (perception.commit_covers = false: confident or deadline only, no
// covers criterion) and with the covers criterion: when it commits, why, how often the committed
// tunnel is wrong and how often the committed trajectory would not stop the true ball (its
// flight, marched at 0.5 ms steps, crosses the trajectory's blocking plane farther than the
// plate's reach, 0.5 shield.side - ball_radius, from the plate's centre, or before the shield is
// there: commit + block time). The table is tests/support/uniform_tunnels.hpp: every tunnel has
// a trajectory, its plate on the tunnel's axis 0.2 m inside the outer face. Table 4: the same
// by the criterion that fired.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "../support/throw_sim.hpp"
#include "../support/uniform_tunnels.hpp"
#include "fit/trajectory_fit.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/table_query.hpp"
#include "predict/cover_check.hpp"
#include "predict/crossing_predictor.hpp"
#include "predict/intercept_tracker.hpp"

namespace {

namespace sim = parry::sim_throw;
using parry::LocateStatus;
using parry::fit::TrajectoryEstimate;
using parry::predict::CommitReason;
using parry::predict::CrossingPrediction;

constexpr int kThrows = 300;
constexpr double kBlockTime = 0.25;  // s: the paper's executions take 0.21-0.31 s
constexpr int kFrameCounts[] = {6, 10, 15, 20, 30, 40, 60};
constexpr double kFocalLengths[] = {700.0, 1400.0};

struct Scene {
    parry::CellConfig cell;
    parry::DomeGrid outer, inner;
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
};

const Scene& scene() {
    static const Scene* s = [] {
        auto* sc = new Scene;
        const char* path = std::getenv("PARRY_BENCH_CELL");
        parry::ErrorText error;
        if (parry::load_cell_config(path != nullptr ? path : "board/sim/cell.toml", sc->cell, error) !=
            parry::ConfigStatus::kOk) {
            std::fprintf(stderr, "fit_accuracy_bench: %s\n", error.c_str());
            std::exit(1);
        }
        const parry::DomeConfig& d = sc->cell.domes;
        sc->outer = parry::DomeGrid::make(d.center, d.outer_half, d.outer_faces, d.cell_size);
        sc->inner = parry::DomeGrid::make(d.center, d.inner_half, d.inner_faces, d.cell_size);
        sc->T_world_base = sc->cell.robot.T_world_base();
        return sc;
    }();
    return *s;
}

double plate_reach() { return 0.5 * scene().cell.shield.side - scene().cell.ball_radius; }

// What-if: the same stand-in table with a plate stopping balls farther from its centre.
constexpr double kWideReach = 0.30;

sim::UniformTunnels bench_tunnels(double reach = plate_reach()) {
    const Scene& s = scene();
    return sim::UniformTunnels(s.outer, s.inner, s.T_world_base, kBlockTime, 0.2, -1, reach);
}

parry::PerceptionConfig fine_prediction() {
    parry::PerceptionConfig c;
    c.prediction_step = 0.0005;
    return c;
}

sim::StereoCamera camera(double focal_px) {
    return sim::forward_camera(scene().T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), focal_px);
}

struct Sampled {
    std::vector<double> values;
    void add(double v) { values.push_back(v); }
    [[nodiscard]] double mean() const {
        double s = 0.0;
        for (const double v : values) s += v;
        return values.empty() ? 0.0 : s / static_cast<double>(values.size());
    }
    [[nodiscard]] double quantile(double q) const {
        if (values.empty()) return 0.0;
        std::vector<double> sorted = values;
        std::sort(sorted.begin(), sorted.end());
        return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5)];
    }
};

// Crossing errors (m) of both fits at D_o and D_i.
struct ErrorSet {
    Sampled drag_outer, drag_inner, paper_outer, paper_inner;
    int missed_drag = 0, missed_paper = 0;  // prediction found no tunnel where there is one
};

struct Flight {
    sim::Flight flight;
    std::vector<parry::fit::Observation> frames;
    TrajectoryEstimate exact;  // the true flight as an estimate without uncertainty
    CrossingPrediction truth;
};

std::vector<Flight> flights(double focal_px, std::uint64_t seed) {
    const Scene& s = scene();
    const parry::predict::CrossingPredictor truth_predictor(s.outer, s.inner, s.T_world_base, fine_prediction());
    std::mt19937_64 rng(seed);
    std::vector<Flight> out;
    while (static_cast<int>(out.size()) < kThrows) {
        Flight f;
        f.flight = sim::random_flight(rng, s.inner, s.T_world_base, sim::reference_drag());
        TrajectoryEstimate& exact = f.exact;
        exact.status = parry::fit::FitStatus::kOk;
        exact.t_ref = f.flight.t_launch;
        exact.start = f.flight.launch;
        exact.k = f.flight.k;
        exact.gravity = f.flight.gravity;
        if (truth_predictor.predict(exact, f.truth) != LocateStatus::kFound) continue;
        f.frames = sim::observe(f.flight, camera(focal_px), s.T_world_base, s.inner, 100.0, &rng);
        out.push_back(std::move(f));
    }
    return out;
}

void add_errors(const CrossingPrediction& truth, const CrossingPrediction& p, LocateStatus status, Sampled& outer,
                Sampled& inner, int& missed) {
    if (status != LocateStatus::kFound) {
        ++missed;
        return;
    }
    outer.add((p.outer.point - truth.outer.point).norm());
    inner.add((p.inner.point - truth.inner.point).norm());
}

// Errors after `frames` frames (only flights still short of D_o by then).
void evaluate(const std::vector<Flight>& all, int frames, double min_distance, double max_distance, ErrorSet& out) {
    const Scene& s = scene();
    const parry::PerceptionConfig config;
    const parry::predict::CrossingPredictor predictor(s.outer, s.inner, s.T_world_base, config);
    parry::fit::TrajectoryFitter fitter(config, parry::fit::gravity_in_base(s.cell.robot));
    for (const Flight& f : all) {
        if (f.flight.distance < min_distance || f.flight.distance >= max_distance) continue;
        if (static_cast<int>(f.frames.size()) < frames ||
            f.frames[static_cast<std::size_t>(frames - 1)].t >= f.truth.outer.time) {
            continue;
        }
        fitter.reset();
        TrajectoryEstimate drag, paper;
        for (int i = 0; i < frames; ++i) {
            (void)fitter.add(f.frames[static_cast<std::size_t>(i)]);
            (void)fitter.fit(drag);
        }
        (void)fitter.fit_paper_parabola(paper);
        CrossingPrediction p;
        LocateStatus status =
            drag.status == parry::fit::FitStatus::kOk ? predictor.predict(drag, p) : LocateStatus::kMissesOuter;
        add_errors(f.truth, p, status, out.drag_outer, out.drag_inner, out.missed_drag);
        status = paper.status == parry::fit::FitStatus::kOk ? predictor.predict(paper, p) : LocateStatus::kMissesOuter;
        add_errors(f.truth, p, status, out.paper_outer, out.paper_inner, out.missed_paper);
    }
}

void print_row(const char* label, const ErrorSet& e) {
    std::printf("%-9s %5zu | %7.1f %7.1f %7.1f %7.1f | %7.1f %7.1f %7.1f %7.1f | %4d %4d\n", label,
                e.drag_outer.values.size(), 1e3 * e.drag_outer.mean(), 1e3 * e.drag_outer.quantile(0.95),
                1e3 * e.drag_inner.mean(), 1e3 * e.drag_inner.quantile(0.95), 1e3 * e.paper_outer.mean(),
                1e3 * e.paper_outer.quantile(0.95), 1e3 * e.paper_inner.mean(), 1e3 * e.paper_inner.quantile(0.95),
                e.missed_drag, e.missed_paper);
}

void print_header(const char* first) {
    std::printf("%-9s %5s | %-31s | %-31s | %-9s\n", first, "n", "drag fit: error [mm]", "paper parabola: error [mm]",
                "no tunnel");
    std::printf("%-9s %5s | %7s %7s %7s %7s | %7s %7s %7s %7s | %4s %4s\n", "", "", "Do mean", "Do p95", "Di mean",
                "Di p95", "Do mean", "Do p95", "Di mean", "Di p95", "drag", "pap");
}

// Whether the trajectory of tunnel (outer_cell, inner_cell), started at `start`, stops the true
// flight: crossing its blocking plane within the plate's reach, with the shield already there.
enum class Stop : std::uint8_t { kStops, kMisses, kLate };
Stop true_stop(const parry::predict::CrossingPredictor& truth, const sim::UniformTunnels& tunnels, const Flight& f,
               std::int32_t outer_cell, std::int32_t inner_cell, double start) {
    const parry::predict::TunnelAnswer a = tunnels.lookup(outer_cell, inner_cell);
    const double t = truth.plane_crossing_time(f.exact, a.shield_point, a.shield_normal, f.truth.outer.time);
    if (!a.has_trajectory || std::isnan(t) ||
        !parry::within_plate(truth.position(f.exact, t), a.shield_point, a.shield_normal, tunnels.plate_reach())) {
        return Stop::kMisses;
    }
    return t < start + a.block_time ? Stop::kLate : Stop::kStops;
}

struct CommitStats {
    int flights = 0, committed = 0, wrong = 0, not_stop = 0, misses = 0, late_stop = 0, changed_after = 0, late = 0;
    int true_tunnel_misses = 0;  // the true tunnel's own trajectory misses the true flight (the table's limit)
    Sampled commit_after_launch, frames_at_commit, slack;  // s, frames, s (latest start - commit)
    void add(const parry::predict::InterceptPlan& plan, const Flight& f, Stop stop) {
        ++committed;
        if (plan.committed_outer_cell != f.truth.outer.cell || plan.committed_inner_cell != f.truth.inner.cell) ++wrong;
        if (stop != Stop::kStops) ++not_stop;
        if (stop == Stop::kMisses) ++misses;
        if (stop == Stop::kLate) ++late_stop;
        if (plan.tunnel_changed) ++changed_after;
        // Late: the true arrival leaves less than the block time after the commit.
        const double true_arrival = f.truth.inner.time;
        if (plan.commit_time + kBlockTime > true_arrival) ++late;
        commit_after_launch.add(plan.commit_time - f.flight.t_launch);
        frames_at_commit.add(plan.commit_frame);
        slack.add(true_arrival - kBlockTime - plan.commit_time);
    }
};

struct RuleStats {
    CommitStats all;
    CommitStats by_reason[4];  // CommitReason order
};

RuleStats commit_stats(const std::vector<Flight>& all, bool drag, bool covers, double reach = plate_reach()) {
    const Scene& s = scene();
    parry::PerceptionConfig config;
    config.drag = drag;
    config.commit_covers = covers;
    const sim::UniformTunnels tunnels = bench_tunnels(reach);
    const parry::predict::CrossingPredictor truth(s.outer, s.inner, s.T_world_base, fine_prediction());
    parry::predict::InterceptTracker tracker(config, tunnels);
    RuleStats st;
    for (const Flight& f : all) {
        tracker.reset();
        ++st.all.flights;
        if (true_stop(truth, tunnels, f, f.truth.outer.cell, f.truth.inner.cell, -1e9) != Stop::kStops) {
            ++st.all.true_tunnel_misses;
        }
        for (const auto& o : f.frames) (void)tracker.on_observation(o);
        const parry::predict::InterceptPlan& plan = tracker.plan();
        if (!plan.committed) continue;
        const Stop stop =
            true_stop(truth, tunnels, f, plan.committed_outer_cell, plan.committed_inner_cell, plan.commit_time);
        st.all.add(plan, f, stop);
        st.by_reason[static_cast<int>(plan.reason)].add(plan, f, stop);
    }
    return st;
}

double percent(int part, int whole) { return 100.0 * part / std::max(1, whole); }

void print_commit_header() {
    std::printf("%-27s %4s %4s %4s %5s %4s | %-29s | %-9s | %-25s | %-9s\n", "fit, rule", "n", "cmt", "conf", "cover",
                "dead", "commit after launch [ms]", "frames", "% of commits", "% late");
    std::printf("%-27s %4s %4s %4s %5s %4s | %5s %5s %5s %5s %5s | %4s %4s | %5s %5s %5s %5s %5s | %4s %4s\n", "", "",
                "", "", "", "", "p5", "p25", "p50", "p75", "p95", "p50", "p95", "wrong", "nstop", "miss", "late", "chg",
                "old", "true");
}

void print_commit(const char* label, const RuleStats& r) {
    const CommitStats& c = r.all;
    std::printf(
        "%-27s %4d %4d %4d %5d %4d | %5.0f %5.0f %5.0f %5.0f %5.0f | %4.0f %4.0f | %5.1f %5.1f %5.1f %5.1f %5.1f "
        "| %4.1f %4.1f\n",
        label, c.flights, c.committed, r.by_reason[static_cast<int>(CommitReason::kConfident)].committed,
        r.by_reason[static_cast<int>(CommitReason::kCovers)].committed,
        r.by_reason[static_cast<int>(CommitReason::kDeadline)].committed, 1e3 * c.commit_after_launch.quantile(0.05),
        1e3 * c.commit_after_launch.quantile(0.25), 1e3 * c.commit_after_launch.quantile(0.5),
        1e3 * c.commit_after_launch.quantile(0.75), 1e3 * c.commit_after_launch.quantile(0.95),
        c.frames_at_commit.quantile(0.5), c.frames_at_commit.quantile(0.95), percent(c.wrong, c.committed),
        percent(c.not_stop, c.committed), percent(c.misses, c.committed), percent(c.late_stop, c.committed),
        percent(c.changed_after, c.committed), percent(c.late, c.committed), percent(c.true_tunnel_misses, c.flights));
}

void print_by_reason(const char* label, const RuleStats& r) {
    for (const CommitReason reason : {CommitReason::kConfident, CommitReason::kCovers, CommitReason::kDeadline}) {
        const CommitStats& c = r.by_reason[static_cast<int>(reason)];
        char row[64];
        std::snprintf(row, sizeof row, "%s: %s", label, parry::predict::commit_reason_name(reason));
        if (c.committed == 0) {
            std::printf("%-27s %4d |\n", row, 0);
            continue;
        }
        std::printf("%-27s %4d | %5.0f %5.0f %5.0f %5.0f %5.0f | %5.1f %5.1f %5.1f %5.1f\n", row, c.committed,
                    1e3 * c.commit_after_launch.quantile(0.05), 1e3 * c.commit_after_launch.quantile(0.25),
                    1e3 * c.commit_after_launch.quantile(0.5), 1e3 * c.commit_after_launch.quantile(0.75),
                    1e3 * c.commit_after_launch.quantile(0.95), percent(c.wrong, c.committed),
                    percent(c.not_stop, c.committed), percent(c.misses, c.committed),
                    percent(c.late_stop, c.committed));
    }
}

void print_tables() {
    for (const double focal : kFocalLengths) {
        const std::vector<Flight> all = flights(focal, 2026);
        std::printf("\n== f = %.0f px, %d flights 6-12 m, 100 fps: crossing error against frames used\n", focal,
                    kThrows);
        print_header("frames");
        for (const int frames : kFrameCounts) {
            ErrorSet e;
            evaluate(all, frames, 0.0, 1e9, e);
            char label[16];
            std::snprintf(label, sizeof label, "%d", frames);
            print_row(label, e);
        }
        std::printf("\n== f = %.0f px: crossing error against throw distance, 20 frames (0.2 s)\n", focal);
        print_header("distance");
        for (const double lo : {6.0, 8.0, 10.0}) {
            ErrorSet e;
            evaluate(all, 20, lo, lo + 2.0, e);
            char label[16];
            std::snprintf(label, sizeof label, "%.0f-%.0f m", lo, lo + 2.0);
            print_row(label, e);
        }
        std::printf(
            "\n== f = %.0f px: commit rule (p >= %.2f, or covers, or deadline; block time %.2f s, margin %.2f s, "
            "plate reach %.2f m)\n",
            focal, parry::PerceptionConfig{}.commit_probability, kBlockTime, parry::PerceptionConfig{}.deadline_margin,
            plate_reach());
        const RuleStats rules[4] = {commit_stats(all, true, false), commit_stats(all, true, true),
                                    commit_stats(all, false, false), commit_stats(all, false, true)};
        const char* labels[4] = {"drag, before (no covers)", "drag, after (covers)", "gravity only, before",
                                 "gravity only, after"};
        print_commit_header();
        for (int i = 0; i < 4; ++i) print_commit(labels[i], rules[i]);
        char wide[2][40];
        std::snprintf(wide[0], sizeof wide[0], "what-if reach %.2f m, before", kWideReach);
        std::snprintf(wide[1], sizeof wide[1], "what-if reach %.2f m, after", kWideReach);
        print_commit(wide[0], commit_stats(all, true, false, kWideReach));
        print_commit(wide[1], commit_stats(all, true, true, kWideReach));
        std::printf("\n== f = %.0f px: the same by the criterion that fired\n", focal);
        std::printf("%-27s %4s | %-29s | %-23s\n", "fit, rule: criterion", "cmt", "commit after launch [ms]",
                    "% of these commits");
        std::printf("%-27s %4s | %5s %5s %5s %5s %5s | %5s %5s %5s %5s\n", "", "", "p5", "p25", "p50", "p75", "p95",
                    "wrong", "nstop", "miss", "late");
        for (int i = 0; i < 4; ++i)
            print_by_reason(i % 2 == 0 ? (i == 0 ? "drag, before" : "gravity, before")
                                       : (i == 1 ? "drag, after" : "gravity, after"),
                            rules[i]);
    }
    std::printf(
        "\nwrong: committed tunnel != true tunnel; nstop: the committed trajectory would not stop the true\n"
        "ball (miss: it crosses the blocking plane outside the plate's reach; late: before commit + block\n"
        "time); chg: the last frame's prediction is not the committed tunnel; old: the earlier 'late',\n"
        "commit + block time after the true D_i arrival; true: the true tunnel's own trajectory misses the\n"
        "true ball (%% of flights: the stand-in table's own limit); what-if: the drag fit with the\n"
        "stand-in table's plates stopping balls up to %.2f m from their centre (the cell's: %.2f m).\n\n",
        kWideReach, plate_reach());
}

// The whole perception step per frame (fit + crossings + lookup + rule), 40 frames into a flight.
void BM_PerceptionFrame(benchmark::State& state) {
    const std::vector<Flight> all = flights(1400.0, 7);
    const sim::UniformTunnels tunnels = bench_tunnels();
    parry::predict::InterceptTracker tracker(parry::PerceptionConfig{}, tunnels);
    const Flight* f = &all[0];
    for (const Flight& candidate : all) {
        if (candidate.frames.size() > 45) f = &candidate;
    }
    for (auto _ : state) {
        state.PauseTiming();
        tracker.reset();
        for (std::size_t i = 0; i + 1 < 40 && i < f->frames.size(); ++i) (void)tracker.on_observation(f->frames[i]);
        state.ResumeTiming();
        benchmark::DoNotOptimize(tracker.on_observation(f->frames[std::min<std::size_t>(39, f->frames.size() - 1)]));
    }
}
BENCHMARK(BM_PerceptionFrame)->Unit(benchmark::kMicrosecond);

// The covers criterion's work in one frame (the shield-plane crossing with its uncertainty, the
// 14 likely crossings, the search over the tunnel and its neighbours), `state.range(0)` frames into
// flights: early, no candidate covers and all 81 are tested (the most work). Reports how many of
// the measured frames found a covering trajectory.
void BM_CoverCheck(benchmark::State& state) {
    const std::vector<Flight> all = flights(1400.0, 7);
    const sim::UniformTunnels tunnels = bench_tunnels();
    parry::PerceptionConfig config;
    config.commit_covers = false;  // the tracker only fits: the criterion is timed here alone
    config.commit_probability = 1.0;
    parry::predict::InterceptTracker tracker(config, tunnels);
    const int frames = static_cast<int>(state.range(0));
    const double radius = parry::predict::likely_radius(parry::PerceptionConfig{}.commit_probability);
    struct Case {
        TrajectoryEstimate estimate;
        CrossingPrediction crossings;
        double now;
    };
    std::vector<Case> cases;
    for (const Flight& f : all) {
        if (static_cast<int>(f.frames.size()) < frames) continue;
        tracker.reset();
        for (int i = 0; i < frames; ++i) (void)tracker.on_observation(f.frames[static_cast<std::size_t>(i)]);
        if (tracker.plan().locate == LocateStatus::kFound && tracker.plan().fit == parry::fit::FitStatus::kOk) {
            cases.push_back(
                {tracker.estimate(), tracker.plan().crossings, f.frames[static_cast<std::size_t>(frames - 1)].t});
        }
    }
    std::size_t next = 0;
    std::int64_t found = 0;
    for (auto _ : state) {
        const Case& c = cases[next];
        next = (next + 1) % cases.size();
        const parry::predict::TunnelAnswer own = tunnels.lookup(c.crossings.outer.cell, c.crossings.inner.cell);
        parry::predict::PlaneCrossing at;
        parry::predict::LikelyCrossings likely;
        (void)tracker.predictor().plane_crossing(c.estimate, own.shield_point, own.shield_normal,
                                                 c.crossings.outer.time, at);
        parry::predict::likely_crossings(at, own.shield_normal, radius, likely);
        const parry::predict::CoverChoice choice = parry::predict::covering_trajectory(
            tunnels, likely, c.crossings.outer.cell, c.crossings.inner.cell, own, c.now, config.deadline_margin);
        found += choice.found;
        benchmark::DoNotOptimize(choice);
    }
    state.counters["covered"] =
        benchmark::Counter(static_cast<double>(found) / static_cast<double>(state.iterations()));
    state.counters["flights"] = static_cast<double>(cases.size());
}
BENCHMARK(BM_CoverCheck)->Arg(8)->Arg(15)->Arg(25)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    print_tables();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
