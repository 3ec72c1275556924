// Dome crossings of the fitted flight against brute force (dense sampling of a fine-step path)
// and against the analytic parabola query, their covariance against Monte Carlo, and the
// commit rule frame by frame.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "../support/throw_sim.hpp"
#include "../support/uniform_tunnels.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/table_query.hpp"
#include "predict/crossing_predictor.hpp"
#include "predict/fitted_path.hpp"
#include "predict/intercept_tracker.hpp"

namespace {

using parry::LocateStatus;
using parry::PerceptionConfig;
using parry::fit::TrajectoryEstimate;
using parry::predict::CrossingPrediction;
using parry::predict::CrossingPredictor;
namespace sim = parry::sim_throw;

struct Cell {
    parry::CellConfig config;
    parry::DomeGrid outer, inner;
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
};

const Cell& sim_cell() {
    static const Cell* cell = [] {
        auto* c = new Cell;
        parry::ErrorText error;
        EXPECT_EQ(parry::load_cell_config("board/sim/cell.toml", c->config, error), parry::ConfigStatus::kOk)
            << error.c_str();
        const parry::DomeConfig& d = c->config.domes;
        c->outer = parry::DomeGrid::make(d.center, d.outer_half, d.outer_faces, d.cell_size);
        c->inner = parry::DomeGrid::make(d.center, d.inner_half, d.inner_faces, d.cell_size);
        c->T_world_base = c->config.robot.T_world_base();
        return c;
    }();
    return *cell;
}

// An estimate that is exactly the flight's true state at launch.
TrajectoryEstimate exact_estimate(const sim::Flight& f) {
    TrajectoryEstimate e;
    e.status = parry::fit::FitStatus::kOk;
    e.t_ref = f.t_launch;
    e.start = f.launch;
    e.k = f.k;
    e.gravity = f.gravity;
    return e;
}

struct BruteEntry {
    bool found = false;
    int face = -1;
    double time = 0.0;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// The first of dense samples (1e-5 s) inside the box; the face is the one whose plane the last
// step crossed.
BruteEntry brute_entry(const parry::DomeGrid& box, const TrajectoryEstimate& e, const Eigen::Isometry3d& T) {
    const parry::fit::DragModel model = e.model();
    parry::fit::BallState s = e.start;
    Eigen::Vector3d previous = T * s.p;
    constexpr double kStep = 1e-5;
    for (int i = 1; i < 200000; ++i) {
        model.step(kStep, s);
        const Eigen::Vector3d p = T * s.p;
        if (box.contains(p)) {
            BruteEntry b;
            b.found = true;
            b.time = e.t_ref + i * kStep;
            b.point = p;
            for (int f = 0; f < parry::kFaceCount; ++f) {
                const int a = parry::face_axis(f);
                const double plane = box.center[a] + parry::face_sign(f) * box.half[a];
                if (parry::face_sign(f) * (previous[a] - plane) > 0.0) b.face = f;
            }
            return b;
        }
        previous = p;
    }
    return BruteEntry{};
}

// Distance of a face point to the nearest cell border on its face.
double border_distance(const parry::DomeGrid& box, int face, const Eigen::Vector3d& p) {
    const std::int32_t cell = box.cell_at(face, p);
    const Eigen::Vector3d lo = box.cell_point(cell, 0.0, 0.0), hi = box.cell_point(cell, 1.0, 1.0);
    double d = 1e9;
    for (const int a : {parry::face_u_axis(face), parry::face_v_axis(face)}) {
        d = std::min({d, p[a] - lo[a], hi[a] - p[a]});
    }
    return d;
}

TEST(CrossingPredictor, MatchesDenseSamplingOfTheDragPath) {
    const Cell& cell = sim_cell();
    const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
    std::mt19937_64 rng(31);
    int compared = 0;
    for (int i = 0; i < 100; ++i) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        const TrajectoryEstimate e = exact_estimate(f);
        CrossingPrediction c;
        const LocateStatus status = predictor.predict(e, c);
        const BruteEntry outer = brute_entry(cell.outer, e, cell.T_world_base);
        const BruteEntry inner = brute_entry(cell.inner, e, cell.T_world_base);
        ASSERT_EQ(c.outer.found, outer.found) << "flight " << i;
        ASSERT_EQ(c.inner.found, inner.found) << "flight " << i;
        if (!outer.found || !inner.found) continue;
        for (const auto& [predicted, brute, box] :
             {std::tuple{c.outer, outer, &cell.outer}, std::tuple{c.inner, inner, &cell.inner}}) {
            EXPECT_EQ(predicted.face, brute.face) << "flight " << i;
            EXPECT_NEAR(predicted.time, brute.time, 2e-5) << "flight " << i;
            EXPECT_LT((predicted.point - brute.point).norm(), 1e-3) << "flight " << i;
            if (border_distance(*box, brute.face, brute.point) > 1e-3) {
                EXPECT_EQ(predicted.cell, box->cell_at(brute.face, brute.point)) << "flight " << i;
            }
        }
        if (status == LocateStatus::kFound) ++compared;
    }
    EXPECT_GT(compared, 75);
}

TEST(CrossingPredictor, WithoutDragEqualsTheAnalyticParabolaQuery) {
    const Cell& cell = sim_cell();
    const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
    std::mt19937_64 rng(32);
    for (int i = 0; i < 300; ++i) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, 0.0);
        const TrajectoryEstimate e = exact_estimate(f);
        CrossingPrediction c;
        const LocateStatus status = predictor.predict(e, c);
        parry::BallisticPath world;
        world.p0 = cell.T_world_base * f.launch.p;
        world.v0 = cell.T_world_base.linear() * f.launch.v;
        const parry::TunnelLocation analytic = parry::locate_tunnel(cell.outer, cell.inner, world);
        ASSERT_EQ(status, analytic.status) << "flight " << i;
        if (status != LocateStatus::kFound) continue;
        EXPECT_EQ(c.outer.cell, analytic.outer_cell);
        EXPECT_EQ(c.inner.cell, analytic.inner_cell);
        EXPECT_NEAR(c.outer.time - e.t_ref, analytic.outer.time, 1e-9);
        EXPECT_NEAR(c.inner.time - e.t_ref, analytic.inner.time, 1e-9);
        EXPECT_LT((c.outer.point - analytic.outer.point).norm(), 1e-9);
        EXPECT_LT((c.inner.point - analytic.inner.point).norm(), 1e-9);
    }
}

// The fitted path eq. (1)'s fallback tests candidate shield poses against: without drag it is
// the parabola, in position and in its crossing of any plane (the alternative search is then
// the one table_query_test checks against brute force).
TEST(FittedPath, WithoutDragIsTheParabolaInPositionAndPlaneCrossings) {
    const Cell& cell = sim_cell();
    const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    int crossings = 0;
    for (int i = 0; i < 200; ++i) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, 0.0);
        const TrajectoryEstimate e = exact_estimate(f);
        const parry::predict::FittedPath path(predictor, e);
        parry::BallisticPath world;
        world.p0 = cell.T_world_base * f.launch.p;
        world.v0 = cell.T_world_base.linear() * f.launch.v;
        const double t = 0.8 * std::abs(unit(rng));
        EXPECT_LT((path.position(e.t_ref + t) - world.position(t)).norm(), 1e-9) << "flight " << i;
        const Eigen::Vector3d normal = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
        const Eigen::Vector3d point = world.position(t) + 0.01 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
        const double analytic = parry::plane_crossing_time(world, point, normal, 0.0);
        const double fitted = path.plane_crossing(point, normal, e.t_ref);
        // The fitted path reports entering crossings (against the normal), the parabola any.
        if (!std::isfinite(fitted)) continue;
        ++crossings;
        EXPECT_NEAR(fitted - e.t_ref, parry::plane_crossing_time(world, point, normal, fitted - e.t_ref - 1e-6), 1e-9)
            << "flight " << i << " analytic first crossing " << analytic;
        EXPECT_LT(std::abs(normal.dot(path.position(fitted) - point)), 1e-9);
    }
    EXPECT_GT(crossings, 50);
}

TEST(CrossingPredictor, CrossingCovarianceMatchesMonteCarlo) {
    const Cell& cell = sim_cell();
    const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
    std::mt19937_64 rng(33);
    sim::Flight f;
    CrossingPrediction nominal;
    TrajectoryEstimate e;
    do {  // a flight through the +x faces, the common case
        f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        e = exact_estimate(f);
    } while (predictor.predict(e, nominal) != LocateStatus::kFound || nominal.outer.face != 0 ||
             nominal.inner.face != 0);
    // A covariance like a fit's after ~10 frames: 2 cm, 0.3 m/s, 0.005 1/m, some correlation.
    Eigen::Matrix<double, 7, 7> a = Eigen::Matrix<double, 7, 7>::Random();
    Eigen::Matrix<double, 7, 1> scale;
    scale << 0.02, 0.02, 0.02, 0.3, 0.3, 0.3, 0.005;
    e.covariance = scale.asDiagonal() * (0.5 * Eigen::Matrix<double, 7, 7>::Identity() + 0.1 * a * a.transpose()) *
                   scale.asDiagonal();
    ASSERT_EQ(predictor.predict(e, nominal), LocateStatus::kFound);
    const Eigen::Matrix<double, 7, 7> L = e.covariance.llt().matrixL();
    std::normal_distribution<double> normal(0.0, 1.0);
    constexpr int kSamples = 4000;
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    double time_scatter = 0.0;
    int in_cell = 0;
    for (int i = 0; i < kSamples; ++i) {
        Eigen::Matrix<double, 7, 1> z;
        for (int j = 0; j < 7; ++j) z[j] = normal(rng);
        const Eigen::Matrix<double, 7, 1> theta = e.parameters() + L * z;
        TrajectoryEstimate s = e;
        s.start.p = theta.head<3>();
        s.start.v = theta.segment<3>(3);
        s.k = theta[6];
        CrossingPrediction c;
        (void)predictor.predict(s, c);
        const Eigen::Vector3d d = c.outer.point - nominal.outer.point;
        scatter += d * d.transpose();
        time_scatter += (c.outer.time - nominal.outer.time) * (c.outer.time - nominal.outer.time);
        if (c.outer.cell == nominal.outer.cell && c.inner.cell == nominal.inner.cell) ++in_cell;
    }
    scatter /= kSamples;
    for (const int axis : {1, 2}) {  // the in-face axes of +x
        const double linear = std::sqrt(nominal.outer.point_covariance(axis, axis));
        EXPECT_NEAR(std::sqrt(scatter(axis, axis)), linear, 0.08 * linear) << "axis " << axis;
    }
    EXPECT_NEAR(std::sqrt(time_scatter / kSamples), nominal.outer.time_sigma, 0.08 * nominal.outer.time_sigma);
    // The reported probability is a lower bound (sampling error ~0.008).
    EXPECT_LE(nominal.tunnel_probability, static_cast<double>(in_cell) / kSamples + 0.02);
}

TEST(CrossingPredictor, IntervalProbability) {
    EXPECT_NEAR(parry::predict::interval_probability(0.0, 1.0, -1.0, 1.0), 0.682689492, 1e-8);
    EXPECT_NEAR(parry::predict::interval_probability(5.0, 2.0, 5.0, 1e9), 0.5, 1e-12);
    EXPECT_EQ(parry::predict::interval_probability(0.3, 0.0, 0.0, 1.0), 1.0);
    EXPECT_EQ(parry::predict::interval_probability(1.3, 0.0, 0.0, 1.0), 0.0);
}

// ---- the commit rule ----

using parry::predict::CommitInputs;
using parry::predict::CommitReason;

TEST(CommitDecision, ConfidentDeadlineOrWait) {
    PerceptionConfig config;
    config.commit_probability = 0.9;
    config.deadline_margin = 0.05;
    // arrival 1.0, block 0.3, margin 0.05: latest start 0.65
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.5, 0.95, 1.0, 0.3}), CommitReason::kConfident);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.5, 0.90, 1.0, 0.3}), CommitReason::kConfident);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.5, 0.89, 1.0, 0.3}), CommitReason::kNone);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.6499, 0.2, 1.0, 0.3}), CommitReason::kNone);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.65, 0.2, 1.0, 0.3}), CommitReason::kDeadline);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.9, 0.0, 1.0, 0.3}), CommitReason::kDeadline);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.9, 0.0, std::nan(""), 0.3}), CommitReason::kNone);
}

TEST(InterceptTracker, CommitsAtTheFirstFrameTheRuleAllowsAndKeepsIt) {
    const Cell& cell = sim_cell();
    for (const double commit_probability : {0.95, 0.999999}) {  // confident early / deadline-driven
        PerceptionConfig config;
        config.commit_probability = commit_probability;
        const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, 0.25);
        parry::predict::InterceptTracker tracker(config, tunnels);
        std::mt19937_64 rng(41);
        const sim::StereoCamera camera =
            sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 700.0);
        int committed_flights = 0;
        for (int n = 0; n < 30; ++n) {
            const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
            const auto frames = sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, &rng);
            tracker.reset();
            parry::predict::InterceptPlan at_commit;
            for (const auto& o : frames) {
                const bool before = tracker.plan().committed;
                const parry::predict::InterceptPlan& plan = tracker.on_observation(o);
                if (plan.frames < config.min_observations) {
                    EXPECT_EQ(plan.status, parry::predict::TrackStatus::kFitting);
                }
                if (!before && plan.committed) {
                    at_commit = plan;
                    // The rule held at this frame...
                    const bool confident = plan.crossings.tunnel_probability >= commit_probability;
                    const bool late = o.t >= plan.latest_start;
                    EXPECT_TRUE(confident || late);
                    EXPECT_EQ(plan.reason, confident ? CommitReason::kConfident : CommitReason::kDeadline);
                    EXPECT_EQ(plan.committed_outer_cell, plan.crossings.outer.cell);
                    EXPECT_EQ(plan.committed_trajectory_id, plan.trajectory_id);
                    EXPECT_FALSE(plan.tunnel_ever_changed);
                } else if (!before && plan.status == parry::predict::TrackStatus::kTracking) {
                    // ...and not at any tracked frame before it.
                    EXPECT_LT(plan.crossings.tunnel_probability, commit_probability);
                    EXPECT_LT(o.t, plan.latest_start);
                }
                if (plan.committed) {
                    EXPECT_EQ(plan.committed_trajectory_id, at_commit.committed_trajectory_id);
                    EXPECT_EQ(plan.commit_time, at_commit.commit_time);
                    if (plan.locate == LocateStatus::kFound) {
                        EXPECT_EQ(plan.tunnel_changed,
                                  plan.crossings.outer.cell != plan.committed_outer_cell ||
                                      plan.crossings.inner.cell != plan.committed_inner_cell);
                    }
                    if (plan.tunnel_changed) {
                        EXPECT_TRUE(plan.tunnel_ever_changed);
                    }
                }
            }
            if (tracker.plan().committed) ++committed_flights;
        }
        EXPECT_GT(committed_flights, 20) << "commit probability " << commit_probability;
    }
}

TEST(InterceptTracker, NeverCommitsToATunnelWithoutTrajectory) {
    const Cell& cell = sim_cell();
    std::mt19937_64 rng(42);
    const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
    CrossingPrediction truth;
    const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
    ASSERT_EQ(predictor.predict(exact_estimate(f), truth), LocateStatus::kFound);
    const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, 0.25, 0.2, truth.outer.cell);
    parry::predict::InterceptTracker tracker(PerceptionConfig{}, tunnels);
    const auto frames = sim::observe(f, sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 1400.0),
                                     cell.T_world_base, cell.inner, 100.0, nullptr);
    for (const auto& o : frames) {
        const auto& plan = tracker.on_observation(o);
        EXPECT_FALSE(plan.committed);
    }
    EXPECT_EQ(tracker.plan().status, parry::predict::TrackStatus::kNoTrajectory);
    EXPECT_EQ(tracker.plan().unreachable, parry::table::Unreachable::kNoIk);
    // A rejected frame leaves the plan as it was and says why.
    const auto& plan = tracker.on_observation(frames.back());
    EXPECT_EQ(plan.status, parry::predict::TrackStatus::kRejectedObservation);
    EXPECT_EQ(plan.add, parry::fit::AddStatus::kTimeNotIncreasing);
}

}  // namespace
