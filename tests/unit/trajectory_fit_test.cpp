// The ball fit against the truth: synthetic flights integrated with a fine RK4 step (1e-4 s),
// observed like a stereo camera near the protected object at 100 fps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>
#include <vector>

#include "../support/sim_cell.hpp"
#include "../support/throw_sim.hpp"
#include "daemon/alloc_guard.hpp"
#include "fit/trajectory_fit.hpp"
#include "parry/cell_config_toml.hpp"

namespace {

using parry::PerceptionConfig;
using parry::fit::AddStatus;
using parry::fit::FitStatus;
using parry::fit::TrajectoryEstimate;
using parry::fit::TrajectoryFitter;
namespace sim = parry::sim_throw;

using parry::testing::sim_cell;

sim::StereoCamera camera(double focal_px) {
    return sim::forward_camera(sim_cell().T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), focal_px);
}

parry::fit::ParameterVector truth_at(const sim::Flight& f, double t) {
    const parry::fit::BallState s = f.state_at(t);
    parry::fit::ParameterVector theta;
    theta << s.p, s.v, f.k;
    return theta;
}

// Feeds frames one by one, fitting after each like the perception thread; the last estimate.
TrajectoryEstimate fit_frames(TrajectoryFitter& fitter, const std::vector<parry::fit::Observation>& frames, int count) {
    fitter.reset();
    TrajectoryEstimate estimate;
    for (int i = 0; i < count; ++i) {
        EXPECT_EQ(fitter.add(frames[static_cast<std::size_t>(i)]), AddStatus::kAdded);
        (void)fitter.fit(estimate);
    }
    return estimate;
}

TEST(DragModel, OneRk4StepPerFrameMatchesTheFineReference) {
    const double k = sim::reference_drag();
    EXPECT_NEAR(k, 0.0221, 0.0001);
    const parry::fit::DragModel model(Eigen::Vector3d(0.0, 0.0, -9.81), k);
    const parry::fit::BallState start{Eigen::Vector3d(10.0, 0.5, 1.5), Eigen::Vector3d(-25.0, 1.0, 4.0)};
    parry::fit::BallState coarse = start;
    for (int i = 0; i < 100; ++i) model.step(0.01, coarse);  // 1 s at 100 fps
    const parry::fit::BallState fine = sim::fine_state(model, start, 1.0);
    EXPECT_LT((coarse.p - fine.p).norm(), 1e-7);
    EXPECT_LT((coarse.v - fine.v).norm(), 1e-7);
}

TEST(DragModel, SensitivitiesMatchCentralDifferencesOfTheFineReference) {
    const Eigen::Vector3d g(0.0, 0.0, -9.81);
    const double k = sim::reference_drag();
    const parry::fit::BallState start{Eigen::Vector3d(8.0, -0.3, 1.2), Eigen::Vector3d(-18.0, 0.8, 3.0)};
    parry::fit::BallTangent y = parry::fit::BallTangent::at_start(start);
    parry::fit::DragModel(g, k).advance(0.6, 60, y);
    const double h = 1e-5;
    for (int c = 0; c < 4; ++c) {
        parry::fit::BallState plus = start, minus = start;
        double k_plus = k, k_minus = k;
        if (c < 3) {
            plus.v[c] += h;
            minus.v[c] -= h;
        } else {
            k_plus += h;
            k_minus -= h;
        }
        const auto fp = sim::fine_state(parry::fit::DragModel(g, k_plus), plus, 0.6);
        const auto fm = sim::fine_state(parry::fit::DragModel(g, k_minus), minus, 0.6);
        const Eigen::Vector3d dp = (fp.p - fm.p) / (2 * h);
        const Eigen::Vector3d dv = (fp.v - fm.v) / (2 * h);
        EXPECT_LT((dp - y.dp_dvk.col(c)).norm(), 1e-5 * (1.0 + dp.norm())) << "column " << c;
        EXPECT_LT((dv - y.dv_dvk.col(c)).norm(), 1e-5 * (1.0 + dv.norm())) << "column " << c;
    }
}

TEST(TrajectoryFit, RecoversP0V0AndKFromNoiselessFrames) {
    const parry::testing::SimCell& cell = sim_cell();
    PerceptionConfig config;
    config.drag_prior_sigma = 0.0;  // no prior: the data alone
    TrajectoryFitter fitter(config, parry::fit::gravity_in_base(cell.config.robot));
    std::mt19937_64 rng(7);
    for (int trial = 0; trial < 20; ++trial) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        const auto frames = sim::observe(f, camera(700.0), cell.T_world_base, cell.inner, 100.0, nullptr);
        ASSERT_GE(frames.size(), 20u);
        const TrajectoryEstimate e = fit_frames(fitter, frames, static_cast<int>(frames.size()));
        ASSERT_EQ(e.status, FitStatus::kOk);
        const parry::fit::ParameterVector truth = truth_at(f, e.t_ref);
        EXPECT_LT((e.start.p - truth.head<3>()).norm(), 1e-6) << "trial " << trial;
        EXPECT_LT((e.start.v - truth.segment<3>(3)).norm(), 1e-6) << "trial " << trial;
        EXPECT_NEAR(e.k, f.k, 1e-6) << "trial " << trial;
    }
}

TEST(TrajectoryFit, PaperParabolaIsExactWithoutDragAndBiasedWithIt) {
    const parry::testing::SimCell& cell = sim_cell();
    PerceptionConfig config;
    TrajectoryFitter fitter(config, parry::fit::gravity_in_base(cell.config.robot));
    std::mt19937_64 rng(8);
    for (const double k : {0.0, sim::reference_drag()}) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, k);
        const auto frames = sim::observe(f, camera(700.0), cell.T_world_base, cell.inner, 100.0, nullptr);
        (void)fit_frames(fitter, frames, 30);
        TrajectoryEstimate e;
        ASSERT_EQ(fitter.fit_paper_parabola(e), FitStatus::kOk);
        const double error = (e.start.p - f.state_at(e.t_ref).p).norm();
        if (k == 0.0) {
            EXPECT_LT(error, 1e-9);
        } else {
            EXPECT_GT(error, 1e-3);  // drag the parabola cannot express
        }
    }
}

// Normalised estimation errors of theta against its reported covariance: chi-square, 7 dof.
struct Consistency {
    double mean_nees = 0.0;
    double fraction_beyond_p99 = 0.0;
};

Consistency consistency(parry::RobustLoss loss, int frames_used, std::uint64_t seed) {
    const parry::testing::SimCell& cell = sim_cell();
    PerceptionConfig config;
    config.robust_loss = loss;
    config.drag_prior = sim::reference_drag();  // the prior is centred on the truth
    TrajectoryFitter fitter(config, parry::fit::gravity_in_base(cell.config.robot));
    std::mt19937_64 rng(seed);
    constexpr int kThrows = 300;
    constexpr double kChiSquare7P99 = 18.475;
    double sum = 0.0;
    int beyond = 0;
    for (int i = 0; i < kThrows; ++i) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        const auto frames = sim::observe(f, camera(1400.0), cell.T_world_base, cell.inner, 100.0, &rng);
        const int used = std::min(frames_used, static_cast<int>(frames.size()));
        const TrajectoryEstimate e = fit_frames(fitter, frames, used);
        EXPECT_EQ(e.status, FitStatus::kOk);
        const parry::fit::ParameterVector error = e.parameters() - truth_at(f, e.t_ref);
        const double nees = error.dot(e.covariance.ldlt().solve(error));
        sum += nees;
        if (nees > kChiSquare7P99) ++beyond;
    }
    return Consistency{sum / kThrows, static_cast<double>(beyond) / kThrows};
}

TEST(TrajectoryFit, HuberCovarianceIsConsistentWithTheErrors) {
    for (const int frames : {15, 40}) {
        const Consistency c = consistency(parry::RobustLoss::kHuber, frames, 11);
        // E[chi2_7] = 7; the mean of 300 has a standard error of 0.22.
        EXPECT_GT(c.mean_nees, 6.0) << frames << " frames";
        EXPECT_LT(c.mean_nees, 8.2) << frames << " frames";
        EXPECT_LT(c.fraction_beyond_p99, 0.03) << frames << " frames";
    }
}

TEST(TrajectoryFit, CauchyCovarianceIsConservative) {
    const Consistency c = consistency(parry::RobustLoss::kCauchy, 30, 12);
    EXPECT_GT(c.mean_nees, 3.0);
    EXPECT_LT(c.mean_nees, 7.7);
    EXPECT_LT(c.fraction_beyond_p99, 0.02);
}

TEST(TrajectoryFit, RobustWeightsRejectInjectedOutliers) {
    const parry::testing::SimCell& cell = sim_cell();
    PerceptionConfig robust;
    PerceptionConfig plain;
    plain.robust_loss = parry::RobustLoss::kHuber;
    plain.robust_scale = 100.0;  // every residual below 100 sigma: ordinary least squares
    TrajectoryFitter robust_fitter(robust, parry::fit::gravity_in_base(cell.config.robot));
    TrajectoryFitter plain_fitter(plain, parry::fit::gravity_in_base(cell.config.robot));
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double robust_error = 0.0, plain_error = 0.0, clean_error = 0.0;
    constexpr int kThrows = 40;
    for (int i = 0; i < kThrows; ++i) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        auto frames = sim::observe(f, camera(1400.0), cell.T_world_base, cell.inner, 100.0, &rng);
        const int used = std::min(40, static_cast<int>(frames.size()));
        const Eigen::Vector3d truth = f.state_at(frames[0].t).v;
        clean_error += (fit_frames(robust_fitter, frames, used).start.v - truth).norm();
        // Every fifth frame after the first six: a false detection 0.5-1.5 m off (a hand, a reflection).
        for (int j = 6; j < used; j += 5) {
            Eigen::Vector3d direction(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
            frames[static_cast<std::size_t>(j)].p += (0.5 + unit(rng)) * direction.normalized();
        }
        const TrajectoryEstimate r = fit_frames(robust_fitter, frames, used);
        const TrajectoryEstimate p = fit_frames(plain_fitter, frames, used);
        EXPECT_LE(r.inliers, used - (used - 6) / 5 + 1);
        robust_error += (r.start.v - truth).norm();
        plain_error += (p.start.v - truth).norm();
    }
    EXPECT_LT(robust_error, 2.0 * clean_error);
    EXPECT_GT(plain_error, 5.0 * robust_error);
}

TEST(TrajectoryFit, RejectsBadObservationsByValue) {
    TrajectoryFitter fitter(PerceptionConfig{}, Eigen::Vector3d(0.0, 0.0, -9.81));
    parry::fit::Observation o;
    o.t = 1.0;
    o.covariance = 1e-4 * Eigen::Matrix3d::Identity();
    EXPECT_EQ(fitter.add(o), AddStatus::kAdded);
    EXPECT_EQ(fitter.add(o), AddStatus::kTimeNotIncreasing);
    o.t = 1.01;
    o.p.x() = std::nan("");
    EXPECT_EQ(fitter.add(o), AddStatus::kNotFinite);
    o.p.x() = 0.0;
    o.covariance(2, 2) = -1.0;
    EXPECT_EQ(fitter.add(o), AddStatus::kCovarianceNotPositive);
    o.covariance = 1e-4 * Eigen::Matrix3d::Identity();
    o.covariance(0, 1) = 1e-3;  // not symmetric
    EXPECT_EQ(fitter.add(o), AddStatus::kCovarianceNotPositive);
    TrajectoryEstimate e;
    EXPECT_EQ(fitter.fit(e), FitStatus::kTooFewObservations);
    // Six frames at one place and time spacing 10 ms: a ball at rest, well determined.
    for (int i = 1; i < 6; ++i) {
        o.t = 1.0 + 0.01 * i;
        o.covariance = 1e-4 * Eigen::Matrix3d::Identity();
        EXPECT_EQ(fitter.add(o), AddStatus::kAdded);
    }
    EXPECT_EQ(fitter.fit(e), FitStatus::kOk);
}

TEST(TrajectoryFit, WindowKeepsTheNewestFramesAndMovesItsReferenceTime) {
    const parry::testing::SimCell& cell = sim_cell();
    PerceptionConfig config;
    config.drag_prior_sigma = 0.0;
    TrajectoryFitter fitter(config, parry::fit::gravity_in_base(cell.config.robot));
    std::mt19937_64 rng(5);
    sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag(), 11.5, 12.0);
    // A slow lob: long enough to overflow the window.
    f.launch.v *= 0.6;
    std::vector<parry::fit::Observation> frames;
    for (int i = 0; i < TrajectoryFitter::kCapacity + 40; ++i) {
        const double t = f.t_launch + 0.01 * i;
        frames.push_back(parry::fit::Observation{t, f.state_at(t).p, 1e-4 * Eigen::Matrix3d::Identity()});
    }
    const TrajectoryEstimate e = fit_frames(fitter, frames, static_cast<int>(frames.size()));
    ASSERT_EQ(e.status, FitStatus::kOk);
    EXPECT_EQ(fitter.size(), TrajectoryFitter::kCapacity);
    EXPECT_DOUBLE_EQ(e.t_ref, frames[40].t);
    EXPECT_LT((e.start.v - f.state_at(e.t_ref).v).norm(), 1e-6);
}

TEST(TrajectoryFit, AddAndFitNeverAllocate) {
    const parry::testing::SimCell& cell = sim_cell();
    std::mt19937_64 rng(3);
    const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
    const auto frames = sim::observe(f, camera(700.0), cell.T_world_base, cell.inner, 100.0, &rng);
    ASSERT_TRUE(parry::daemon::alloc_guard_active());
    const std::uint64_t before = parry::daemon::alloc_guard_count();
    int fits = 0;
    std::thread loop([&] {
        TrajectoryFitter fitter(PerceptionConfig{}, parry::fit::gravity_in_base(cell.config.robot));
        TrajectoryEstimate estimate;
        parry::daemon::alloc_guard_enter_loop();
        for (int round = 0; round < 3; ++round) {
            fitter.reset();
            for (const auto& o : frames) {
                if (fitter.add(o) == AddStatus::kAdded && fitter.fit(estimate) == FitStatus::kOk) ++fits;
                if (fitter.fit_paper_parabola(estimate) == FitStatus::kOk) ++fits;
            }
        }
    });
    loop.join();
    EXPECT_GT(fits, 100);
    EXPECT_EQ(parry::daemon::alloc_guard_count(), before);
}

}  // namespace
