// The online trajectory generator against independent checks: every profile is verified
// analytically (final state, limits on every segment), rest-to-rest durations against the
// planner's closed-form S-curve, general durations against an exact numeric optimum (a GLPK grid
// LP's shape solved by Newton's method), and the fastest reach against forward integration of
// the full-throttle control law.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "parry/online_trajectory.hpp"
#include "../support/jerk_limited_oracle.hpp"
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

AxisLimits random_limits(Rng& r) { return {r.uniform(0.5, 8.0), r.uniform(5.0, 100.0), r.uniform(100.0, 2000.0)}; }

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
        if (v_ext > vl + 1e-12)
            return ::testing::AssertionFailure() << "segment " << i << " |v| " << v_ext << " > " << vl;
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
    if (std::abs(e.p - pf) > kStateTol * scale || std::abs(e.v - vf) > kStateTol ||
        std::abs(e.a) > kStateTol * l.acceleration)
        return ::testing::AssertionFailure()
               << "end (" << e.p << ", " << e.v << ", " << e.a << ") target (" << pf << ", " << vf << ", 0)";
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

// ---- the numeric optimum (tests/support/jerk_limited_oracle.hpp) ----
enum class OracleCase { kInsideLimits, kMovingAway, kMovingTarget, kOutsideLimits };

const char* oracle_case_name(OracleCase c) {
    switch (c) {
        case OracleCase::kInsideLimits: return "inside the limits, to rest";
        case OracleCase::kMovingAway: return "moving away from the target, to rest";
        case OracleCase::kMovingTarget: return "inside the limits, to a moving target";
        case OracleCase::kOutsideLimits: return "outside the limits (after the brake)";
    }
    return "?";
}

// A start (p = 0) and target of the given kind; false when the draw does not fit the kind.
bool draw_oracle_case(Rng& r, OracleCase kind, AxisLimits& l, AxisState& s, double& d, double& vf) {
    l = random_limits(r);
    const double k = kind == OracleCase::kOutsideLimits ? 2.0 : 1.0;
    s = {0.0, r.uniform(-k, k) * l.velocity, r.uniform(-k, k) * l.acceleration};
    const double vs = s.v + s.a * std::abs(s.a) / (2.0 * l.jerk);
    const bool inside = std::abs(s.v) <= l.velocity && std::abs(s.a) <= l.acceleration && std::abs(vs) <= l.velocity;
    if (inside != (kind != OracleCase::kOutsideLimits)) return false;
    d = r.uniform(-1.0, 1.0) * std::pow(10.0, r.uniform(-2.0, 0.3));
    if (kind == OracleCase::kMovingAway) {
        if (std::abs(vs) < 0.1 * l.velocity) return false;
        d = vs > 0.0 ? -std::abs(d) : std::abs(d);
    }
    vf = kind == OracleCase::kMovingTarget || (kind == OracleCase::kOutsideLimits && r.chance(0.5))
             ? r.uniform(-0.8, 0.8) * l.velocity
             : 0.0;
    return true;
}

// The OTG's minimum duration against an exact profile built apart from it: the grid LP's shape,
// its arc durations solved by Newton's method, its feasibility shown by forward integration. A
// feasible profile faster than the OTG's is an OTG bug; a slower one, or none, is the oracle's
// miss (the grid lost the optimum's shape), counted and shown. No profile on a grid whose every
// knot meets the limits (feasible in continuous time) may beat the OTG either. After a brake the
// motion from the braked state is compared: the brake itself is a policy, not an optimum.
TEST(OnlineTrajectory, NumericOptimumMatchesOtgWithin1us) {
    using namespace parry::test;
    constexpr int kCasesPerKind = 60;
    constexpr double kAgreement = 1e-6;  // s
    int total = 0, total_agree = 0;
    for (OracleCase kind :
         {OracleCase::kInsideLimits, OracleCase::kMovingAway, OracleCase::kMovingTarget, OracleCase::kOutsideLimits}) {
        Rng r(99 + static_cast<int>(kind));
        int cases = 0, agree = 0, misses = 0;
        double worst = 0.0;
        while (cases < kCasesPerKind) {
            AxisLimits l;
            AxisState s;
            double d = 0.0, vf = 0.0;
            if (!draw_oracle_case(r, kind, l, s, d, vf)) continue;
            AxisPlan plan;
            ASSERT_EQ(prepare_axis(s, d, vf, l, plan), OtgResult::kOk) << describe(s, d, vf, l);
            const AxisTask task{
                plan.braked.v, plan.braked.a, d - plan.braked.p, vf, {l.velocity, l.acceleration, l.jerk}};
            const double T = plan.optimum.time;
            if (T < 1e-3) continue;
            ++cases;
            const OracleOutcome oracle = time_optimal_profile(task, T);
            const int steps = oracle.steps > 0 ? oracle.steps : grid_steps(task, T);
            EXPECT_FALSE(grid_profile(task, T * (1.0 - 1e-6), steps, VelocityLimit::kEveryKnot))
                << describe(s, d, vf, l) << " T " << T;
            if (!oracle.profile) {
                ++misses;
                std::printf("  oracle miss (%s): %s; %s, OTG %.9g s\n", oracle_case_name(kind), oracle.why.c_str(),
                            describe(s, d, vf, l).c_str(), T);
                continue;
            }
            const double t_oracle = oracle.profile->duration();
            EXPECT_LE(T, t_oracle + kAgreement)
                << "a feasible profile beats the OTG: " << oracle.profile->describe() << "; " << describe(s, d, vf, l);
            if (std::abs(T - t_oracle) <= kAgreement) {
                ++agree;
                worst = std::max(worst, std::abs(T - t_oracle));
            } else if (t_oracle > T) {
                ++misses;
                std::printf("  oracle miss (%s): its profile %s is %.3g s slower; %s\n", oracle_case_name(kind),
                            oracle.profile->describe().c_str(), t_oracle - T, describe(s, d, vf, l).c_str());
            }
        }
        std::printf("%s: %d of %d within %.0e s of the numeric optimum (worst %.2g s), %d oracle misses\n",
                    oracle_case_name(kind), agree, cases, kAgreement, worst, misses);
        total += cases;
        total_agree += agree;
    }
    // The oracle's own reach, so the comparison above cannot pass by finding nothing.
    EXPECT_GE(total_agree, total - total / 20);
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
    const AxisState starts[] = {{0.0, 2.0, 0.0},   {0.0, -1.5, -10.0}, {0.0, 3.0, 0.0},  {0.0, 1.0, 35.0},
                                {0.0, -2.5, 30.0}, {0.0, 1.9, 19.0},   {0.0, 0.0, -25.0}};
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
        if (v_land < l.velocity * (1.0 - 1e-14) && a < l.acceleration)
            j = l.jerk;
        else if (v_land >= l.velocity && a > 0.0)
            j = -l.jerk;
        double step = dt;
        if (j > 0.0) step = std::min(step, (l.acceleration - a) / j);
        if (j > 0.0 && a >= 0.0)  // the landing velocity grows as 2 a t + J t^2: stop where it meets V
            step = std::min(step, (std::sqrt(a * a + l.jerk * (l.velocity - v_land)) - a) / l.jerk);
        if (j < 0.0) step = std::min(step, a / l.jerk);
        if (j == 0.0 && a > 0.0)
            step = std::min(step,
                            std::max((l.velocity - l.acceleration * l.acceleration / (2.0 * l.jerk) - v) / a, 1e-12));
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
