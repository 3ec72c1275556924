// Dome crossings of the fitted flight against brute force (dense sampling of a fine-step path)
// and against the analytic parabola query, their covariance against Monte Carlo, the covers
// criterion against dense sampling of the likely crossings, and the commit rule frame by frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "../support/sim_cell.hpp"
#include "../support/throw_sim.hpp"
#include "../support/uniform_tunnels.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/table_query.hpp"
#include "predict/cover_check.hpp"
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

using parry::testing::sim_cell;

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
    const parry::testing::SimCell& cell = sim_cell();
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
    const parry::testing::SimCell& cell = sim_cell();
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
    const parry::testing::SimCell& cell = sim_cell();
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
    const parry::testing::SimCell& cell = sim_cell();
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

// ---- the covers criterion ----

using parry::predict::LikelyCrossings;
using parry::predict::PlaneCrossing;

TEST(CoverCheck, LikelyRadiusHoldsTheProbabilityOfAThreeDimensionalGaussian) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> normal;
    for (const double p : {0.5, 0.9, 0.95, 0.999}) {
        const double r = parry::predict::likely_radius(p);
        constexpr int kSamples = 200000;
        int inside = 0;
        for (int i = 0; i < kSamples; ++i) {
            const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
            if (z.norm() <= r) ++inside;
        }
        EXPECT_NEAR(static_cast<double>(inside) / kSamples, p, 4.0 * std::sqrt(p * (1 - p) / kSamples) + 1e-4) << p;
    }
}

TEST(CoverCheck, TheHullOfTheFourteenDirectionsHoldsTheBallOfItsInradius) {
    // Brute force: the support of the 14 directions in every one of many directions is at least
    // the inradius, and reaches it (to sampling precision) somewhere.
    LikelyCrossings unit;
    PlaneCrossing c;
    c.found = true;
    c.velocity = Eigen::Vector3d(-1.0, 0.0, 0.0);   // speed 1: the time axis is metres too
    c.covariance.diagonal() << 0.0, 1.0, 1.0, 1.0;  // u, v in the x = 0 plane, time
    parry::predict::likely_crossings(c, Eigen::Vector3d::UnitX(), parry::predict::kHullInradius, unit);
    ASSERT_TRUE(unit.valid);
    std::mt19937_64 rng(6);
    std::normal_distribution<double> normal;
    double least = 1e9;
    for (int i = 0; i < 200000; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        double support = -1e9;
        for (int k = 0; k < LikelyCrossings::kCount; ++k) {
            const Eigen::Vector3d x(unit.point[k].y(), unit.point[k].z(), unit.time[k]);
            EXPECT_NEAR(x.norm(), 1.0, 1e-12);
            support = std::max(support, x.dot(d));
        }
        least = std::min(least, support);
    }
    EXPECT_GE(least, parry::predict::kHullInradius - 1e-12);
    EXPECT_LT(least, parry::predict::kHullInradius + 2e-3);
}

// A random crossing of a random reference plane, and a random plate nearby.
struct CoverCase {
    PlaneCrossing crossing;
    Eigen::Vector3d plane_normal, plate_center, plate_normal;
    double reach = 0.1, ready_by = 0.0;
};

CoverCase random_case(std::mt19937_64& rng, double scale) {
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    CoverCase k;
    k.plane_normal = Eigen::Vector3d(1.0, 0.3 * uniform(rng), 0.3 * uniform(rng)).normalized();
    k.plate_normal = (k.plane_normal + 0.2 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng))).normalized();
    k.crossing.found = true;
    k.crossing.time = 0.5;
    k.crossing.velocity = -12.0 * (k.plane_normal + 0.4 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
    // The plate 0-0.3 m behind the plane, its centre up to 0.1 m off the mean path.
    const double depth = 0.3 * (0.5 + 0.5 * uniform(rng));
    const Eigen::Vector3d along = k.crossing.velocity * (depth / -k.plane_normal.dot(k.crossing.velocity));
    k.plate_center = along + 0.1 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
    // (point, time) covariance: the point in the plane, correlated with the time.
    Eigen::Matrix<double, 4, 3> J;
    for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 3; ++c) J(r, c) = normal(rng);
    }
    J.topRows<3>() = (Eigen::Matrix3d::Identity() - k.plane_normal * k.plane_normal.transpose()) * J.topRows<3>();
    J.topRows<3>() *= scale;
    J.row(3) *= scale / 12.0;
    k.crossing.covariance = J * J.transpose();
    k.ready_by = k.crossing.time + depth / 12.0 - 0.02 * (1.0 + uniform(rng));
    return k;
}

// Stops (the same model as cover_check.hpp: along the mean velocity to the plate's plane).
bool stops(const CoverCase& k, const Eigen::Vector3d& point, double time) {
    const double closing = k.plate_normal.dot(k.crossing.velocity);
    const double dt = k.plate_normal.dot(k.plate_center - point) / closing;
    return closing < 0.0 &&
           parry::within_plate(point + dt * k.crossing.velocity, k.plate_center, k.plate_normal, k.reach) &&
           time + dt >= k.ready_by;
}

// Dense sampling: whether every point of the ellipsoid of Mahalanobis radius `radius` (its
// surface, which decides for a convex stop set, from `directions` random directions; a Cholesky
// factor, not the eigen decomposition cover_check uses) stops.
bool ellipsoid_stops(const CoverCase& k, double radius, int directions, std::mt19937_64& rng) {
    const Eigen::Vector3d u = k.plane_normal.unitOrthogonal();
    const Eigen::Vector3d v = k.plane_normal.cross(u);
    Eigen::Matrix<double, 3, 4> B = Eigen::Matrix<double, 3, 4>::Zero();
    B.block<1, 3>(0, 0) = u.transpose();
    B.block<1, 3>(1, 0) = v.transpose();
    B(2, 3) = 1.0;
    const Eigen::Matrix3d C = B * k.crossing.covariance * B.transpose() + 1e-18 * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d L = C.llt().matrixL();
    std::normal_distribution<double> normal;
    for (int i = 0; i < directions; ++i) {
        const Eigen::Vector3d w = radius * L * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        if (!stops(k, k.crossing.point + w[0] * u + w[1] * v, k.crossing.time + w[2])) return false;
    }
    return true;
}

parry::predict::Coverage rule(const CoverCase& k, double radius) {
    LikelyCrossings likely;
    parry::predict::likely_crossings(k.crossing, k.plane_normal, radius, likely);
    return parry::predict::coverage(likely, k.plate_center, k.plate_normal, k.reach, k.ready_by);
}

TEST(CoverCheck, ATinyCovarianceIsCoveredAHugeOneIsNot) {
    std::mt19937_64 rng(7);
    const double r = parry::predict::likely_radius(0.95);
    int tiny_on_plate = 0;
    for (int n = 0; n < 200; ++n) {
        CoverCase k = random_case(rng, 1e-5);
        const bool mean_stops = stops(k, k.crossing.point, k.crossing.time);
        tiny_on_plate += mean_stops;
        EXPECT_EQ(rule(k, r).stops_all, mean_stops) << n;  // 10 µm: the mean decides
        k.crossing.covariance *= 1e8;                      // 10 cm sigmas against a 10 cm reach
        EXPECT_FALSE(rule(k, r).stops_all) << n;
    }
    EXPECT_GT(tiny_on_plate, 20);
    EXPECT_LT(tiny_on_plate, 180);
}

TEST(CoverCheck, AgreesWithDenseSamplingOfTheLikelyEllipsoid) {
    std::mt19937_64 rng(8);
    std::mt19937_64 draw(9);
    std::normal_distribution<double> normal;
    const double p = 0.95;
    const double r = parry::predict::likely_radius(p);
    int fired = 0, not_fired = 0;
    for (int n = 0; n < 400; ++n) {
        const CoverCase k = random_case(rng, 0.008);
        const parry::predict::Coverage c = rule(k, r);
        if (c.stops_all) {
            ++fired;
            // Fired: the whole likely ellipsoid stops (the hull holds it)...
            EXPECT_TRUE(ellipsoid_stops(k, r, 4000, draw)) << n;
            // ...so at least p of the Gaussian's samples do.
            constexpr int kSamples = 4000;
            const Eigen::Matrix4d C = k.crossing.covariance + 1e-18 * Eigen::Matrix4d::Identity();
            const Eigen::Matrix4d L = C.llt().matrixL();
            int stopped = 0;
            for (int i = 0; i < kSamples; ++i) {
                const Eigen::Vector4d x = L * Eigen::Vector4d(normal(draw), normal(draw), normal(draw), normal(draw));
                stopped += stops(k, k.crossing.point + x.head<3>(), k.crossing.time + x[3]);
            }
            EXPECT_GE(static_cast<double>(stopped) / kSamples, p - 4.0 * std::sqrt(p * (1 - p) / kSamples)) << n;
        } else {
            ++not_fired;
            // Not fired: some point of the sampled ellipsoid (radius r / inradius) fails.
            EXPECT_FALSE(ellipsoid_stops(k, 1.001 * r / parry::predict::kHullInradius, 20000, draw)) << n;
        }
    }
    std::printf("covers fired in %d of %d random cases\n", fired, fired + not_fired);
    EXPECT_GT(fired, 40);
    EXPECT_GT(not_fired, 40);
}

// The tracker's covers criterion by brute force: every trajectory of the tunnel and its
// neighbours (any tunnel whose cells are within one of the predicted ones: the whole grid
// searched), tested with the sampled likely crossings of the fitted path at the tunnel's plane.
int cell_distance(const parry::DomeGrid& grid, std::int32_t a, std::int32_t b) {
    const int fa = grid.face_of_cell(a), fb = grid.face_of_cell(b);
    if (fa != fb) return 1 << 20;
    const int la = a - grid.first_cell[fa], lb = b - grid.first_cell[fb];
    return std::max(std::abs(la / grid.nv[fa] - lb / grid.nv[fb]), std::abs(la % grid.nv[fa] - lb % grid.nv[fb]));
}

bool covers_with(const parry::predict::InterceptTracker& tracker, const parry::predict::TunnelTable& tunnels,
                 const parry::predict::InterceptPlan& plan, double now, const PerceptionConfig& config,
                 const parry::predict::TunnelAnswer& candidate) {
    const auto own = tunnels.lookup(plan.crossings.outer.cell, plan.crossings.inner.cell);
    PlaneCrossing at;
    if (!own.has_trajectory || !candidate.has_trajectory ||
        !tracker.predictor().plane_crossing(tracker.estimate(), own.shield_point, own.shield_normal,
                                            plan.crossings.outer.time, at)) {
        return false;
    }
    LikelyCrossings likely;
    parry::predict::likely_crossings(at, own.shield_normal, parry::predict::likely_radius(config.commit_probability),
                                     likely);
    return parry::predict::coverage(likely, candidate.shield_point, candidate.shield_normal, tunnels.plate_reach(),
                                    now + config.deadline_margin + candidate.block_time)
        .stops_all;
}

bool covers_brute_force(const parry::predict::InterceptTracker& tracker, const parry::predict::TunnelTable& tunnels,
                        const parry::predict::InterceptPlan& plan, double now, const PerceptionConfig& config) {
    if (!config.commit_covers) return false;
    for (std::int32_t o = 0; o < tunnels.outer().cell_count; ++o) {
        if (cell_distance(tunnels.outer(), o, plan.crossings.outer.cell) > 1) continue;
        for (std::int32_t i = 0; i < tunnels.inner().cell_count; ++i) {
            if (cell_distance(tunnels.inner(), i, plan.crossings.inner.cell) > 1) continue;
            if (covers_with(tracker, tunnels, plan, now, config, tunnels.lookup(o, i))) return true;
        }
    }
    return false;
}

// The aim by brute force: the lateral margin (plate reach less the offset from its centre) with
// which a trajectory's plate stops the fitted path, marched to the plate's own plane (the tracker
// goes there straight from its reference plane), in time: crossing no sooner than now +
// block_time + spare. -inf when it does not.
double stop_margin(const parry::predict::InterceptTracker& tracker, const parry::predict::TunnelTable& tunnels,
                   const parry::predict::InterceptPlan& plan, double now, const parry::predict::TunnelAnswer& candidate,
                   double spare) {
    constexpr double kNever = -std::numeric_limits<double>::infinity();
    if (!candidate.has_trajectory) return kNever;
    const double t = tracker.predictor().plane_crossing_time(tracker.estimate(), candidate.shield_point,
                                                             candidate.shield_normal, plan.crossings.outer.time);
    if (!(t >= now + candidate.block_time + spare)) return kNever;
    const Eigen::Vector3d offset = tracker.predictor().position(tracker.estimate(), t) - candidate.shield_point;
    return tunnels.plate_reach() - (offset - offset.dot(candidate.shield_normal) * candidate.shield_normal).norm();
}

// Checks the plan's aim against stop_margin over the whole grid: one that stops the ball about as
// well as the best of those in time with the deadline margin to spare, else of those in time at
// all, the own trajectory when none is; returns whether the aim is a neighbour's.
bool expect_aim_is_best(const parry::predict::InterceptTracker& tracker, const parry::predict::TunnelTable& tunnels,
                        const parry::predict::InterceptPlan& plan, double now, double deadline_margin) {
    constexpr double kTolerance = 0.01;   // m; the straight line between nearby planes, a few mm off
    constexpr double kTimeSlack = 0.003;  // s; the same on the time
    const std::int32_t outer = plan.crossings.outer.cell, inner = plan.crossings.inner.cell;
    const parry::predict::TunnelAnswer aim = tunnels.lookup(plan.aim_outer_cell, plan.aim_inner_cell);
    EXPECT_TRUE(aim.has_trajectory);
    EXPECT_EQ(aim.trajectory_id, plan.trajectory_id);
    const bool neighbour = plan.aim_outer_cell != outer || plan.aim_inner_cell != inner;
    for (const double spare : {deadline_margin, 0.0}) {
        double best = -std::numeric_limits<double>::infinity();
        for (std::int32_t o = 0; o < tunnels.outer().cell_count; ++o) {
            if (cell_distance(tunnels.outer(), o, outer) > 1) continue;
            for (std::int32_t i = 0; i < tunnels.inner().cell_count; ++i) {
                if (cell_distance(tunnels.inner(), i, inner) > 1) continue;
                best =
                    std::max(best, stop_margin(tracker, tunnels, plan, now, tunnels.lookup(o, i), spare + kTimeSlack));
            }
        }
        if (best < kTolerance) continue;  // none clearly stops the ball with this much to spare
        const double margin = stop_margin(tracker, tunnels, plan, now, aim, spare - kTimeSlack);
        EXPECT_GE(margin, best - 2.0 * kTolerance)
            << "a trajectory stops the ball better than the aim (spare " << spare << " s)";
        return neighbour;
    }
    // None clearly stops it: the aim stops it at the edge, or is the own trajectory.
    if (stop_margin(tracker, tunnels, plan, now, aim, -kTimeSlack) < -kTolerance) {
        EXPECT_FALSE(neighbour) << "the aim is a neighbour's that does not stop the ball";
        EXPECT_TRUE(tunnels.lookup(outer, inner).has_trajectory);
    }
    return neighbour;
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
    // The last frame before the latest start: the next one, 10 ms on, would be too late.
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.6399, 0.2, 1.0, 0.3, false, 0.01}),
              CommitReason::kNone);
    EXPECT_EQ(parry::predict::commit_decision(config, CommitInputs{0.64, 0.2, 1.0, 0.3, false, 0.01}),
              CommitReason::kDeadline);
}

TEST(InterceptTracker, CommitsAtTheFirstFrameTheRuleAllowsAndKeepsIt) {
    const parry::testing::SimCell& cell = sim_cell();
    struct Variant {
        double commit_probability, plate_reach, focal_px;
    };
    // Confident early / deadline-driven / a plate reaching 0.3 m, the sharper camera: often covered.
    for (const Variant variant :
         {Variant{0.95, 0.10, 700.0}, Variant{0.999999, 0.10, 700.0}, Variant{0.95, 0.30, 1400.0}}) {
        const double commit_probability = variant.commit_probability;
        PerceptionConfig config;
        config.commit_probability = commit_probability;
        const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, 0.25, 0.2, -1,
                                          variant.plate_reach);
        parry::predict::InterceptTracker tracker(config, tunnels);
        std::mt19937_64 rng(41);
        const sim::StereoCamera camera =
            sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), variant.focal_px);
        int committed_flights = 0;
        int reasons[5] = {};
        int aimed_at_neighbour = 0;  // frames
        int misses = 0;              // frames after the commit whose path misses the committed plate
        for (int n = 0; n < 30; ++n) {
            const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
            const auto frames = sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, &rng);
            tracker.reset();
            parry::predict::InterceptPlan at_commit;
            double previous = std::nan("");
            for (const auto& o : frames) {
                const double interval = std::isnan(previous) ? 0.0 : o.t - previous;
                previous = o.t;
                const bool before = tracker.plan().committed;
                const parry::predict::InterceptPlan& plan = tracker.on_observation(o);
                if (plan.frames < config.min_observations) {
                    EXPECT_EQ(plan.status, parry::predict::TrackStatus::kFitting);
                }
                const bool covered = !before && plan.locate == LocateStatus::kFound &&
                                     covers_brute_force(tracker, tunnels, plan, o.t, config);
                if (!before && plan.committed) {
                    at_commit = plan;
                    ++reasons[static_cast<int>(plan.reason)];
                    // The rule held at this frame, the first criterion that holds named...
                    const bool confident = plan.crossings.tunnel_probability >= commit_probability;
                    const bool late = o.t + interval >= plan.latest_start;
                    EXPECT_TRUE(confident || covered || late);
                    EXPECT_EQ(plan.reason, confident ? CommitReason::kConfident
                                           : covered ? CommitReason::kCovers
                                                     : CommitReason::kDeadline);
                    if (plan.reason == CommitReason::kCovers) {
                        // ...a covering trajectory of the tunnel or a neighbour's...
                        const auto own = tunnels.lookup(plan.crossings.outer.cell, plan.crossings.inner.cell);
                        EXPECT_TRUE(cell_distance(cell.outer, plan.committed_outer_cell, plan.crossings.outer.cell) <=
                                    1);
                        EXPECT_TRUE(cell_distance(cell.inner, plan.committed_inner_cell, plan.crossings.inner.cell) <=
                                    1);
                        if (covers_with(tracker, tunnels, plan, o.t, config, own)) {
                            EXPECT_EQ(plan.committed_trajectory_id, own.trajectory_id);  // its own, when it covers
                        }
                        EXPECT_EQ(plan.tunnel_changed, plan.committed_trajectory_id != own.trajectory_id);
                    } else {
                        // ...or the aim.
                        aimed_at_neighbour += expect_aim_is_best(tracker, tunnels, plan, o.t, config.deadline_margin);
                        EXPECT_EQ(plan.committed_outer_cell, plan.aim_outer_cell);
                        EXPECT_EQ(plan.committed_inner_cell, plan.aim_inner_cell);
                        EXPECT_EQ(plan.committed_trajectory_id, plan.trajectory_id);
                        EXPECT_EQ(plan.tunnel_ever_changed, plan.aim_outer_cell != plan.crossings.outer.cell ||
                                                                plan.aim_inner_cell != plan.crossings.inner.cell);
                    }
                } else if (!before && plan.status == parry::predict::TrackStatus::kTracking) {
                    // ...and not at any tracked frame before it.
                    EXPECT_LT(plan.crossings.tunnel_probability, commit_probability);
                    EXPECT_FALSE(covered);
                    EXPECT_LT(o.t + interval, plan.latest_start);
                    aimed_at_neighbour += expect_aim_is_best(tracker, tunnels, plan, o.t, config.deadline_margin);
                }
                if (plan.committed) {
                    EXPECT_EQ(plan.committed_trajectory_id, at_commit.committed_trajectory_id);
                    EXPECT_EQ(plan.commit_time, at_commit.commit_time);
                    if (plan.locate == LocateStatus::kFound) {
                        EXPECT_EQ(plan.tunnel_changed, plan.crossings.outer.cell != plan.committed_outer_cell ||
                                                           plan.crossings.inner.cell != plan.committed_inner_cell);
                    }
                    if (plan.tunnel_changed) {
                        EXPECT_TRUE(plan.tunnel_ever_changed);
                    }
                    if (before && plan.locate == LocateStatus::kFound) {
                        // Misses: the refined path crosses the committed plate's plane off the plate.
                        const auto c = tunnels.lookup(plan.committed_outer_cell, plan.committed_inner_cell);
                        const double margin = stop_margin(tracker, tunnels, plan, -1e9, c, 0.0);
                        if (std::abs(margin) > 1e-9) {
                            EXPECT_EQ(plan.committed_misses, !(margin > 0.0));
                        }
                        misses += plan.committed_misses;
                    }
                }
            }
            if (tracker.plan().committed) ++committed_flights;
        }
        EXPECT_GT(committed_flights, 20) << "commit probability " << commit_probability;
        EXPECT_GT(aimed_at_neighbour, 0) << "no frame aimed at a neighbour's trajectory";
        EXPECT_GT(misses, 0) << "no refined path missed the committed plate";
        EXPECT_EQ(reasons[static_cast<int>(CommitReason::kLastView)], 0);  // only when the caller says so
        std::printf(
            "commit probability %g, plate reach %.2f m: %d confident, %d covers, %d deadline commits; "
            "%d frames aimed at a neighbour\n",
            commit_probability, variant.plate_reach, reasons[1], reasons[2], reasons[3], aimed_at_neighbour);
        if (variant.plate_reach > 0.2) {
            EXPECT_GE(reasons[static_cast<int>(CommitReason::kCovers)], 3);
        }
    }
}

TEST(InterceptTracker, ATunnelWithoutTrajectoryIsStoodInForByANeighbourThatStopsTheBallOrNotCommitted) {
    const parry::testing::SimCell& cell = sim_cell();
    std::mt19937_64 rng(42);
    const auto camera = sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 1400.0);
    int stood_in = 0, never_aimed = 0;
    for (int n = 0; n < 20; ++n) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        CrossingPrediction truth;
        const CrossingPredictor predictor(cell.outer, cell.inner, cell.T_world_base, PerceptionConfig{});
        if (predictor.predict(exact_estimate(f), truth) != LocateStatus::kFound) continue;
        // Every tunnel through the true outer cell has no trajectory.
        const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, 0.25, 0.2, truth.outer.cell);
        const PerceptionConfig config;
        parry::predict::InterceptTracker tracker(config, tunnels);
        bool aimed = false;
        for (const auto& o : sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, nullptr)) {
            const bool before = tracker.plan().committed;
            const auto& plan = tracker.on_observation(o);
            if (plan.status == parry::predict::TrackStatus::kNoTrajectory) {
                EXPECT_EQ(plan.unreachable, parry::table::Unreachable::kNoIk);
                EXPECT_EQ(plan.crossings.outer.cell, truth.outer.cell);
            }
            if (before || plan.locate != LocateStatus::kFound || plan.crossings.outer.cell != truth.outer.cell)
                continue;
            if (plan.status == parry::predict::TrackStatus::kTracking || plan.committed) {
                aimed = true;
                EXPECT_TRUE(expect_aim_is_best(tracker, tunnels, plan, o.t, config.deadline_margin)) << "flight " << n;
            }
            if (plan.committed) {
                EXPECT_NE(plan.committed_outer_cell, truth.outer.cell);
                EXPECT_TRUE(tunnels.lookup(plan.committed_outer_cell, plan.committed_inner_cell).has_trajectory);
                ++stood_in;
            }
        }
        never_aimed += !aimed;
        // A rejected frame leaves the plan as it was and says why.
        const auto& plan =
            tracker.on_observation(sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, nullptr).back());
        EXPECT_EQ(plan.status, parry::predict::TrackStatus::kRejectedObservation);
        EXPECT_EQ(plan.add, parry::fit::AddStatus::kTimeNotIncreasing);
    }
    std::printf("%d flights committed to a neighbour standing in, %d never aimed\n", stood_in, never_aimed);
    EXPECT_GT(stood_in, 0);
    EXPECT_GT(never_aimed, 0);  // where no neighbour's plate reaches the ball, no commit
}

TEST(InterceptTracker, DoesNotCommitWhenEveryTrajectoryNearbyIsTooLate) {
    const parry::testing::SimCell& cell = sim_cell();
    std::mt19937_64 rng(44);
    const auto camera = sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 1400.0);
    for (const double block_time : {5.0, 0.25}) {  // slower than any flight / quick enough
        const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, block_time);
        parry::predict::InterceptTracker tracker(PerceptionConfig{}, tunnels);
        int too_late = 0, committed = 0;
        for (int n = 0; n < 10; ++n) {
            const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
            tracker.reset();
            for (const auto& o : sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, nullptr)) {
                const auto& plan = tracker.on_observation(o);
                if (plan.status == parry::predict::TrackStatus::kTooLate) {
                    ++too_late;
                    EXPECT_GT(o.t, plan.latest_start + PerceptionConfig{}.deadline_margin);
                    EXPECT_FALSE(tracker.commit_last_view(o.t));
                }
            }
            committed += tracker.plan().committed;
        }
        if (block_time > 1.0) {
            EXPECT_EQ(committed, 0);
            EXPECT_GT(too_late, 100);
        } else {
            EXPECT_GE(committed, 5);
        }
    }
}

TEST(InterceptTracker, CommitsToTheAimWhenTheCallerSaysTheBallLeavesTheView) {
    const parry::testing::SimCell& cell = sim_cell();
    std::mt19937_64 rng(43);
    PerceptionConfig config;
    config.commit_probability = 0.999999;  // no confident commit: only the deadline or the caller
    config.commit_covers = false;
    const sim::UniformTunnels tunnels(cell.outer, cell.inner, cell.T_world_base, 0.25);
    parry::predict::InterceptTracker tracker(config, tunnels);
    const auto camera = sim::forward_camera(cell.T_world_base, Eigen::Vector3d(0.6, 0.0, 1.6), 700.0);
    int tracked = 0, committed = 0;
    for (int n = 0; n < 10; ++n) {
        const sim::Flight f = sim::random_flight(rng, cell.inner, cell.T_world_base, sim::reference_drag());
        tracker.reset();
        EXPECT_FALSE(tracker.commit_last_view(0.0));  // nothing to commit to yet
        for (const auto& o : sim::observe(f, camera, cell.T_world_base, cell.inner, 100.0, &rng)) {
            const auto& plan = tracker.on_observation(o);
            if (plan.status != parry::predict::TrackStatus::kTracking) {
                if (plan.committed) break;  // the deadline came first
                continue;
            }
            ++tracked;
            const parry::predict::InterceptPlan aim = plan;
            ASSERT_TRUE(tracker.commit_last_view(o.t));
            EXPECT_EQ(plan.reason, CommitReason::kLastView);
            EXPECT_EQ(plan.commit_time, o.t);
            EXPECT_EQ(plan.committed_trajectory_id, aim.trajectory_id);
            EXPECT_EQ(plan.committed_outer_cell, aim.aim_outer_cell);
            EXPECT_EQ(plan.committed_inner_cell, aim.aim_inner_cell);
            EXPECT_EQ(plan.committed_latest_start, aim.latest_start);
            EXPECT_FALSE(tracker.commit_last_view(o.t));  // once
            ++committed;
            break;
        }
    }
    EXPECT_EQ(committed, tracked);
    EXPECT_GE(tracked, 5);
}

}  // namespace
