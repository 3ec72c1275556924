// The online trajectory generator against independent checks: every profile is verified
// analytically (final state, limits on every segment), rest-to-rest durations against the
// planner's closed-form S-curve, general durations against a discretised LP solved by GLPK, and
// the fastest reach against forward integration of the full-throttle control law.
#include <glpk.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "parry/online_trajectory.hpp"
#include "plan/rest_to_rest_profile.hpp"

namespace {

using namespace parry::otg;
using parry::JointVector;
using parry::kJointCount;

constexpr double kStateTol = 1e-8;
constexpr double kLimitTol = 1e-9;

struct Rng {
    std::mt19937_64 gen;
    explicit Rng(std::uint64_t seed) : gen(seed) {}
    double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
    bool chance(double p) { return uniform(0.0, 1.0) < p; }
};

AxisLimits random_limits(Rng& r) {
    return {r.uniform(0.5, 8.0), r.uniform(5.0, 100.0), r.uniform(100.0, 2000.0)};
}

// Inside the limits mostly; sometimes anywhere up to twice them (the brake's cases).
AxisState random_start(Rng& r, const AxisLimits& l, bool outside) {
    const double k = outside ? 2.0 : 1.0;
    return {r.uniform(-3.0, 3.0), r.uniform(-k, k) * l.velocity, r.uniform(-k, k) * l.acceleration};
}

double random_distance(Rng& r) { return r.uniform(-1.0, 1.0) * std::pow(10.0, r.uniform(-5.0, 0.7)); }

AxisState end_of(const JointProfile& p) {
    const Segment& s = p.segments[p.count - 1];
    AxisState e{s.p, s.v, s.a};
    parry::otg::detail::advance(e, s.jerk, s.duration);
    return e;
}

// The whole profile analytically: acceleration is linear per segment (ends suffice); velocity is
// quadratic (ends and the interior a = 0 point). In the brake the excess over a limit may not grow
// past the start's own (the velocity's: past what the start's acceleration makes inevitable).
::testing::AssertionResult check_profile(const JointProfile& p, const AxisState& start, double pf, double vf,
                                         const AxisLimits& l) {
    if (p.count == 0 && start.p == pf && start.v == vf && start.a == 0.0) return ::testing::AssertionSuccess();
    if (p.count <= 0 || p.count > kMaxSegments) return ::testing::AssertionFailure() << "count " << p.count;
    const double vs0 = start.v + start.a * std::abs(start.a) / (2.0 * l.jerk);
    const double v_brake = std::max({l.velocity, std::abs(start.v), std::abs(vs0)}) * (1.0 + kLimitTol);
    const double a_brake = std::max(l.acceleration, std::abs(start.a)) * (1.0 + kLimitTol);
    const double v_max = l.velocity * (1.0 + kLimitTol), a_max = l.acceleration * (1.0 + kLimitTol);
    double last_a_excess = std::max(std::abs(start.a) - l.acceleration, 0.0);
    double t = 0.0;
    for (int i = 0; i < p.count; ++i) {
        const Segment& s = p.segments[i];
        if (!(s.duration >= 0.0) || std::abs(s.start_time - t) > 1e-12 * (1.0 + t))
            return ::testing::AssertionFailure() << "segment " << i << " timing";
        const bool braking = s.start_time < p.brake_duration - 1e-15;
        const double vl = braking ? v_brake : v_max, al = braking ? a_brake : a_max;
        AxisState e{s.p, s.v, s.a};
        parry::otg::detail::advance(e, s.jerk, s.duration);
        double v_ext = std::max(std::abs(s.v), std::abs(e.v));
        if (s.jerk != 0.0) {
            const double tz = -s.a / s.jerk;
            if (tz > 0.0 && tz < s.duration) v_ext = std::max(v_ext, std::abs(s.v + 0.5 * s.a * tz));
        }
        if (v_ext > vl + 1e-12) return ::testing::AssertionFailure() << "segment " << i << " |v| " << v_ext << " > " << vl;
        if (std::max(std::abs(s.a), std::abs(e.a)) > al + 1e-12)
            return ::testing::AssertionFailure() << "segment " << i << " |a| " << std::abs(e.a) << " > " << al;
        if (braking) {
            const double excess = std::abs(e.a) - l.acceleration;
            if (excess > last_a_excess + 1e-9 * l.acceleration)
                return ::testing::AssertionFailure() << "brake acceleration excess grows at " << i;
            last_a_excess = std::max(excess, 0.0);
        }
        t += s.duration;
    }
    const AxisState e = end_of(p);
    const double scale = 1.0 + std::abs(pf);
    if (std::abs(e.p - pf) > kStateTol * scale || std::abs(e.v - vf) > kStateTol || std::abs(e.a) > kStateTol * l.acceleration)
        return ::testing::AssertionFailure() << "end (" << e.p << ", " << e.v << ", " << e.a << ") target (" << pf
                                             << ", " << vf << ", 0)";
    if (std::abs(t - p.duration) > 1e-12 * (1.0 + t)) return ::testing::AssertionFailure() << "duration sum";
    return ::testing::AssertionSuccess();
}

std::string describe(const AxisState& s, double pf, double vf, const AxisLimits& l) {
    char text[256];
    std::snprintf(text, sizeof text, "start (%.17g, %.17g, %.17g) target (%.17g, %.17g) limits (%.17g, %.17g, %.17g)",
                  s.p, s.v, s.a, pf, vf, l.velocity, l.acceleration, l.jerk);
    return text;
}

TEST(OnlineTrajectory, ResultNames) {
    EXPECT_STREQ(otg_result_name(OtgResult::kOk), "ok");
    EXPECT_STREQ(otg_result_name(OtgResult::kDurationInfeasible), "duration infeasible");
}

// A million single-joint cases: time-optimal and re-timed to a random longer duration.
TEST(OnlineTrajectory, RandomStress) {
    Rng r(20240611);
    constexpr int kCases = 1'000'000;
    int failures = 0, retime_infeasible = 0, retime_tried_moving = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kCases && failures < 10; ++i) {
        const AxisLimits l = random_limits(r);
        const AxisState s = random_start(r, l, r.chance(0.15));
        const double pf = s.p + random_distance(r);
        const double vf = r.chance(0.5) ? 0.0 : r.uniform(-1.0, 1.0) * l.velocity;
        JointProfile p;
        const OtgResult res = plan_time_optimal(s, pf, vf, l, p);
        if (res != OtgResult::kOk) {
            ADD_FAILURE() << otg_result_name(res) << " " << describe(s, pf, vf, l);
            ++failures;
            continue;
        }
        if (auto ok = check_profile(p, s, pf, vf, l); !ok) {
            ADD_FAILURE() << ok.message() << " " << describe(s, pf, vf, l);
            ++failures;
            continue;
        }
        const double T = p.duration * (1.0 + r.uniform(0.0, 1.0)) + (r.chance(0.1) ? r.uniform(0.0, 2.0) : 0.0);
        JointProfile q;
        const OtgResult rr = plan_with_duration(s, pf, vf, l, T, q);
        if (vf != 0.0) ++retime_tried_moving;
        if (rr == OtgResult::kDurationInfeasible && vf != 0.0) {
            ++retime_infeasible;
            continue;
        }
        if (rr != OtgResult::kOk) {
            ADD_FAILURE() << "retime to " << T << ": " << otg_result_name(rr) << " " << describe(s, pf, vf, l);
            ++failures;
            continue;
        }
        if (auto ok = check_profile(q, s, pf, vf, l); !ok || std::abs(q.duration - T) > 1e-9 * (1.0 + T)) {
            ADD_FAILURE() << "retime to " << T << " (got " << q.duration << "): " << ok.message() << " "
                          << describe(s, pf, vf, l);
            ++failures;
        }
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%d cases in %.2f s; re-timing a moving target: %d of %d infeasible\n", kCases, seconds,
                retime_infeasible, retime_tried_moving);
    // A moving target cannot always be stretched by a slower cruise; it must stay the exception.
    EXPECT_LT(retime_infeasible, retime_tried_moving / 10);
}

TEST(OnlineTrajectory, SixJointsArriveTogether) {
    Rng r(1600);
    parry::JointLimits lim;
    int infeasible = 0, moving = 0;
    constexpr int kCases = 100'000;
    for (int i = 0; i < kCases; ++i) {
        JointVector q0, qd0, qdd0, qf, qdf;
        const bool move_on = r.chance(0.2);
        for (int j = 0; j < kJointCount; ++j) {
            const AxisLimits l = random_limits(r);
            lim.velocity[j] = l.velocity;
            lim.acceleration[j] = l.acceleration;
            lim.jerk[j] = l.jerk;
            const AxisState s = random_start(r, l, r.chance(0.05));
            q0[j] = s.p;
            qd0[j] = s.v;
            qdd0[j] = s.a;
            qf[j] = s.p + random_distance(r);
            qdf[j] = move_on ? r.uniform(-1.0, 1.0) * l.velocity : 0.0;
        }
        Trajectory traj;
        const OtgResult res = plan(q0, qd0, qdd0, qf, qdf, lim, traj);
        moving += move_on ? 1 : 0;
        if (move_on && res == OtgResult::kDurationInfeasible) {
            ++infeasible;
            continue;
        }
        ASSERT_EQ(res, OtgResult::kOk) << "case " << i;
        if (!move_on && i % 10 == 0) {  // the common duration is the slowest joint's minimum
            double slowest = 0.0;
            for (int j = 0; j < kJointCount; ++j) {
                JointProfile p;
                ASSERT_EQ(plan_time_optimal({q0[j], qd0[j], qdd0[j]}, qf[j], 0.0, parry::otg::axis_limits(lim, j), p),
                          OtgResult::kOk);
                slowest = std::max(slowest, p.duration);
            }
            ASSERT_NEAR(traj.duration, slowest, 1e-12 * (1.0 + slowest)) << "case " << i;
        }
        for (int j = 0; j < kJointCount; ++j) {
            const JointProfile& p = traj.joints[j];
            ASSERT_TRUE(check_profile(p, {q0[j], qd0[j], qdd0[j]}, qf[j], qdf[j], parry::otg::axis_limits(lim, j)))
                << "case " << i << " joint " << j;
            ASSERT_NEAR(p.segments[p.count - 1].start_time + p.segments[p.count - 1].duration, traj.duration,
                        1e-9 * (1.0 + traj.duration));
        }
        JointVector q, qd, qdd;
        traj.sample(traj.duration + 0.5, q, qd, qdd);
        ASSERT_TRUE(((q - (qf + 0.5 * qdf)).array().abs() < 1e-12 * (1.0 + qf.array().abs())).all());
        traj.sample(-1.0, q, qd, qdd);
        ASSERT_TRUE(((q - q0).array().abs() < 1e-12 * (1.0 + q0.array().abs())).all());
    }
    std::printf("six-joint plans with a moving target: %d of %d infeasible to synchronise\n", infeasible, moving);
    EXPECT_LT(infeasible, moving / 5);
}

TEST(OnlineTrajectory, RestToRestMatchesClosedForm) {
    Rng r(7);
    for (int i = 0; i < 200'000; ++i) {
        const AxisLimits l = random_limits(r);
        const double d = random_distance(r);
        JointProfile p;
        ASSERT_EQ(plan_time_optimal({0.0, 0.0, 0.0}, d, 0.0, l, p), OtgResult::kOk);
        const double oracle = parry::plan::time_optimal_duration(std::abs(d), l.velocity, l.acceleration, l.jerk);
        ASSERT_NEAR(p.duration, oracle, 1e-9) << describe({}, d, 0.0, l);
    }
}

// ---- the discretised oracle ----
// Piecewise-constant jerk on N uniform steps, integrated exactly, limits at the knots. The
// velocity limit is tightened by J h^2 / 2, the most a step whose acceleration changes sign can
// overshoot its knots by, so every LP-feasible profile is feasible in continuous time: the LP's
// minimum duration is an upper bound on the true optimum and converges to it as h -> 0.
bool lp_feasible(const AxisState& s, double d, double vf, const AxisLimits& l, double T, int n) {
    const double h = T / n;
    const double v_lim = l.velocity - 0.5 * l.jerk * h * h;
    if (v_lim <= 0.0) return false;
    // Knot state = constant part + coefficients (per unit jerk J) times x, x in [-1, 1].
    std::vector<double> ca(n, 0.0), cv(n, 0.0), cp(n, 0.0);
    double a = s.a, v = s.v, p = 0.0;
    glp_prob* lp = glp_create_prob();
    glp_add_cols(lp, n);
    for (int k = 1; k <= n; ++k) glp_set_col_bnds(lp, k, GLP_DB, -1.0, 1.0);
    std::vector<int> ia{0}, ja{0};
    std::vector<double> ar{0.0};
    auto add_row = [&](const std::vector<double>& c, int upto, double scale, double lo, double hi) {
        const int row = glp_add_rows(lp, 1);
        for (int k = 0; k < upto; ++k) {
            if (c[k] == 0.0) continue;
            ia.push_back(row);
            ja.push_back(k + 1);
            ar.push_back(c[k] / scale);
        }
        if (lo == hi) glp_set_row_bnds(lp, row, GLP_FX, lo / scale, lo / scale);
        else glp_set_row_bnds(lp, row, GLP_DB, lo / scale, hi / scale);
    };
    const double J = l.jerk;
    const double d_scale = std::max({std::abs(d), l.velocity * T, 1e-9});
    for (int k = 0; k < n; ++k) {
        // Step k: p += h v + h^2/2 a + h^3/6 j, v += h a + h^2/2 j, a += h j (with j = J x_k).
        for (int i = 0; i < k; ++i) {
            cp[i] += h * cv[i] + 0.5 * h * h * ca[i];
            cv[i] += h * ca[i];
        }
        cp[k] = J * h * h * h / 6.0;
        cv[k] = 0.5 * J * h * h;
        ca[k] = J * h;
        p += h * v + 0.5 * h * h * a;
        v += h * a;
        const int upto = k + 1;
        if (k + 1 < n) {
            add_row(ca, upto, l.acceleration, -l.acceleration - a, l.acceleration - a);
            add_row(cv, upto, l.velocity, -v_lim - v, v_lim - v);
        } else {
            add_row(ca, upto, l.acceleration, -a, -a);
            add_row(cv, upto, l.velocity, vf - v, vf - v);
            add_row(cp, upto, d_scale, d - p, d - p);
        }
    }
    glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
    glp_smcp parm;
    glp_init_smcp(&parm);
    parm.msg_lev = GLP_MSG_OFF;
    parm.presolve = GLP_ON;
    const int rc = glp_simplex(lp, &parm);
    const bool feasible = rc == 0 && (glp_get_status(lp) == GLP_OPT || glp_get_status(lp) == GLP_FEAS);
    glp_delete_prob(lp);
    return feasible;
}

// General in-limit starts and targets: no profile on the LP's grid beats the OTG, and the LP's
// best is within its discretisation bound above it.
TEST(OnlineTrajectory, DiscretisedOptimumNeverBeatsOtg) {
    Rng r(99);
    constexpr int kSteps = 60;
    double worst_gap = 0.0, worst_gap_in_steps = 0.0;
    int cases = 0;
    while (cases < 120) {
        const AxisLimits l = random_limits(r);
        AxisState s{0.0, r.uniform(-1.0, 1.0) * l.velocity, r.uniform(-1.0, 1.0) * l.acceleration};
        if (std::abs(s.v + s.a * std::abs(s.a) / (2.0 * l.jerk)) > l.velocity) continue;
        const double d = r.uniform(-1.0, 1.0) * std::pow(10.0, r.uniform(-2.0, 0.3));
        const double vf = r.chance(0.5) ? 0.0 : r.uniform(-0.8, 0.8) * l.velocity;
        JointProfile p;
        ASSERT_EQ(plan_time_optimal(s, d, vf, l, p), OtgResult::kOk);
        const double T = p.duration;
        if (T < 1e-3) continue;
        ++cases;
        EXPECT_FALSE(lp_feasible(s, d, vf, l, T * (1.0 - 1e-6), kSteps)) << describe(s, d, vf, l) << " T " << T;
        // The LP's minimum on this grid, by bisection.
        double lo = T * (1.0 - 1e-6), hi = T * 1.05;
        while (!lp_feasible(s, d, vf, l, hi, kSteps) && hi < 4.0 * T) hi *= 1.1;
        ASSERT_TRUE(lp_feasible(s, d, vf, l, hi, kSteps)) << describe(s, d, vf, l);
        for (int k = 0; k < 12; ++k) {
            const double mid = 0.5 * (lo + hi);
            (lp_feasible(s, d, vf, l, mid, kSteps) ? hi : lo) = mid;
        }
        worst_gap = std::max(worst_gap, hi - T);
        worst_gap_in_steps = std::max(worst_gap_in_steps, (hi - T) / (hi / kSteps));
    }
    std::printf("LP oracle (%d steps): worst gap above the OTG %.3g s = %.2f grid steps\n", kSteps, worst_gap,
                worst_gap_in_steps);
    // Seven switching times rounded to the grid, each costing about a step.
    EXPECT_LT(worst_gap_in_steps, 8.0);
}

TEST(OnlineTrajectory, DegenerateCases) {
    const AxisLimits l{2.0, 20.0, 500.0};
    JointProfile p;
    // Start = target, at rest.
    ASSERT_EQ(plan_time_optimal({1.0, 0.0, 0.0}, 1.0, 0.0, l, p), OtgResult::kOk);
    EXPECT_NEAR(p.duration, 0.0, 1e-12);
    JointProfile q;
    ASSERT_EQ(plan_with_duration({1.0, 0.0, 0.0}, 1.0, 0.0, l, 0.7, q), OtgResult::kOk);
    EXPECT_NEAR(q.duration, 0.7, 1e-12);
    EXPECT_TRUE(check_profile(q, {1.0, 0.0, 0.0}, 1.0, 0.0, l));
    // Targets and starts at the velocity limit, moving away, above V, above A.
    const AxisState starts[] = {{0.0, 2.0, 0.0}, {0.0, -1.5, -10.0}, {0.0, 3.0, 0.0}, {0.0, 1.0, 35.0},
                                {0.0, -2.5, 30.0}, {0.0, 1.9, 19.0}, {0.0, 0.0, -25.0}};
    for (const AxisState& s : starts) {
        for (double pf : {-1.0, 1e-12, 0.0, 2.0}) {
            for (double vf : {0.0, 2.0, -2.0, 1.0}) {
                ASSERT_EQ(plan_time_optimal(s, pf, vf, l, p), OtgResult::kOk) << describe(s, pf, vf, l);
                EXPECT_TRUE(check_profile(p, s, pf, vf, l)) << describe(s, pf, vf, l);
            }
        }
    }
    // Very small distances, and jerk far above what the acceleration limit needs.
    for (double d : {1e-12, -1e-12, 1e-9}) {
        ASSERT_EQ(plan_time_optimal({0.0, 0.0, 0.0}, d, 0.0, l, p), OtgResult::kOk);
        EXPECT_TRUE(check_profile(p, {}, d, 0.0, l));
        EXPECT_NEAR(p.duration, parry::plan::time_optimal_duration(std::abs(d), 2.0, 20.0, 500.0), 1e-9);
    }
    const AxisLimits stiff{2.0, 20.0, 1e9};
    ASSERT_EQ(plan_time_optimal({0.0, -1.0, 5.0}, 0.5, 0.0, stiff, p), OtgResult::kOk);
    EXPECT_TRUE(check_profile(p, {0.0, -1.0, 5.0}, 0.5, 0.0, stiff));
    EXPECT_NEAR(parry::plan::time_optimal_duration(0.5, 2.0, 20.0, 1e9), 0.35, 1e-6);
    // Errors.
    EXPECT_EQ(plan_time_optimal({}, 1.0, 2.5, l, p), OtgResult::kTargetOutOfLimits);
    EXPECT_EQ(plan_time_optimal({NAN, 0.0, 0.0}, 1.0, 0.0, l, p), OtgResult::kInvalidInput);
    EXPECT_EQ(plan_time_optimal({}, INFINITY, 0.0, l, p), OtgResult::kInvalidInput);
    EXPECT_EQ(plan_time_optimal({}, 1.0, 0.0, {2.0, 0.0, 1.0}, p), OtgResult::kInvalidLimits);
    EXPECT_EQ(plan_time_optimal({}, 1.0, 0.0, {2.0, 1.0, NAN}, p), OtgResult::kInvalidLimits);
    ASSERT_EQ(plan_time_optimal({}, 1.0, 0.0, l, p), OtgResult::kOk);
    EXPECT_EQ(plan_with_duration({}, 1.0, 0.0, l, p.duration * 0.99, q), OtgResult::kDurationInfeasible);
    EXPECT_EQ(plan_with_duration({}, 1.0, 0.0, l, NAN, q), OtgResult::kInvalidInput);
}

// Full throttle as a control law, stepped finely with exact integration per step.
double integrate_full_throttle(double d, double v, double a, const AxisLimits& l, double dt) {
    double p = 0.0, t = 0.0;
    while (p < d && t < 100.0) {
        double j = 0.0;
        const double v_land = v + a * std::abs(a) / (2.0 * l.jerk);
        if (v_land < l.velocity * (1.0 - 1e-14) && a < l.acceleration) j = l.jerk;
        else if (v_land >= l.velocity && a > 0.0) j = -l.jerk;
        double step = dt;
        if (j > 0.0) step = std::min(step, (l.acceleration - a) / j);
        if (j > 0.0 && a >= 0.0)  // the landing velocity grows as 2 a t + J t^2: stop where it meets V
            step = std::min(step, (std::sqrt(a * a + l.jerk * (l.velocity - v_land)) - a) / l.jerk);
        if (j < 0.0) step = std::min(step, a / l.jerk);
        if (j == 0.0 && a > 0.0) step = std::min(step, std::max((l.velocity - l.acceleration * l.acceleration / (2.0 * l.jerk) - v) / a, 1e-12));
        step = std::max(step, 1e-12);
        const double pn = p + step * (v + step * (0.5 * a + step * j / 6.0));
        if (pn >= d) {  // the crossing, by bisection inside the step
            double lo = 0.0, hi = step;
            for (int k = 0; k < 80; ++k) {
                const double m = 0.5 * (lo + hi);
                (p + m * (v + m * (0.5 * a + m * j / 6.0)) >= d ? hi : lo) = m;
            }
            return t + hi;
        }
        p = pn;
        v += step * (a + 0.5 * step * j);
        a += step * j;
        t += step;
    }
    return t;
}

TEST(OnlineTrajectory, FastestReachMatchesForwardIntegration) {
    Rng r(5);
    for (int i = 0; i < 40; ++i) {
        const AxisLimits l = random_limits(r);
        double v0 = 0.0, a0 = 0.0;
        if (i >= 10) {
            v0 = r.uniform(-0.9, 0.9) * l.velocity;
            a0 = r.uniform(-0.9, 0.9) * l.acceleration;
            if (std::abs(v0 + a0 * std::abs(a0) / (2.0 * l.jerk)) > l.velocity) continue;
        }
        const double d = std::pow(10.0, r.uniform(-3.0, 0.7)) * (r.chance(0.5) ? 1.0 : -1.0);
        const double m = d > 0.0 ? 1.0 : -1.0;
        const double t = fastest_reach_time(d, v0, a0, l);
        const double brute = integrate_full_throttle(m * d, m * v0, m * a0, l, 1e-4);
        EXPECT_NEAR(t, brute, 1e-9 * (1.0 + t)) << describe({0.0, v0, a0}, d, 0.0, l);
        // No time-optimal rest target is reached sooner than the free-final-state bound.
        JointProfile p;
        ASSERT_EQ(plan_time_optimal({0.0, v0, a0}, d, 0.0, l, p), OtgResult::kOk);
        EXPECT_LE(t, p.duration + 1e-12);
    }
    EXPECT_EQ(fastest_reach_time(0.0, 0.0, 0.0, {1.0, 1.0, 1.0}), 0.0);
    EXPECT_TRUE(std::isnan(fastest_reach_time(1.0, 2.0, 0.0, {1.0, 1.0, 1.0})));
}

}  // namespace
