#pragma once
// One joint's jerk-limited time-optimal profile, the maths under online_trajectory.hpp: a list of
// constant-jerk segments from a start state (inside the limits or not) to a target position and
// velocity with zero acceleration (src/core/otg_profile.cpp says how it is found).
//
// Everything is bounded: fixed-size arrays, root finds of at most kMaxIterations steps.
#include <cstdint>

namespace parry::otg {

enum class OtgResult : std::uint8_t {
    kOk,
    kInvalidLimits,       // a limit that is not finite and positive
    kInvalidInput,        // a NaN or infinite state, target or duration
    kTargetOutOfLimits,   // |vf| > V
    kDurationInfeasible,  // the requested duration is below the minimum or cannot be met
    kNoConvergence,       // a bounded search ended without a profile (not expected)
};

[[nodiscard]] const char* otg_result_name(OtgResult r);

struct AxisLimits {
    double velocity = 0.0;      // rad/s
    double acceleration = 0.0;  // rad/s^2
    double jerk = 0.0;          // rad/s^3
};

struct AxisState {
    double p = 0.0, v = 0.0, a = 0.0;
};

struct Segment {
    double start_time = 0.0, duration = 0.0;
    double p = 0.0, v = 0.0, a = 0.0;  // state at start_time
    double jerk = 0.0;
};

// Brake (<= 4) + change, bridge ramp, cruise, change (<= 8) + a final wait (1).
inline constexpr int kMaxSegments = 14;
inline constexpr int kMaxIterations = 100;

struct JointProfile {
    Segment segments[kMaxSegments];
    int count = 0;
    double duration = 0.0;        // s, the target is reached here
    double brake_duration = 0.0;  // s, the leading part that brings a start outside the limits in
    double target_p = 0.0, target_v = 0.0;

    // Where the segments themselves end: the target only to the generator's accuracy (1e-8), so a
    // motion that carries on from a profile's end (a brake after a moving arrival) starts here,
    // not at the target, or the velocity would step by that much.
    void end_state(double& p, double& v, double& a) const;

    // Past the end the joint moves on at the target velocity with zero acceleration.
    void sample(double t, double& p, double& v, double& a) const;
};

namespace detail {

inline void advance(AxisState& s, double jerk, double t) {
    s.p += t * (s.v + t * (0.5 * s.a + t * jerk / 6.0));
    s.v += t * (s.a + 0.5 * t * jerk);
    s.a += jerk * t;
}

struct Pieces {
    struct Piece {
        double jerk, duration;
    };
    Piece items[10];
    int count = 0;
    void add(double jerk, double duration);
    void append(const Pieces& o);
    [[nodiscard]] double time() const;
    [[nodiscard]] AxisState run(AxisState s) const;
};

// A post-brake motion; `peak` is its cruise or a = 0 velocity, absent for a bridge member.
struct Motion {
    Pieces pieces;
    double time = 0.0;
    double peak = 0.0;
    bool has_peak = false;
};

}  // namespace detail

// A joint's problem once braked: what sync needs to re-time it without solving it again.
struct AxisPlan {
    AxisState start;
    detail::Pieces brake;
    AxisState braked;
    double target_p = 0.0, target_v = 0.0;
    AxisLimits limits;
    detail::Motion optimum;
    double brake_time = 0.0;
    [[nodiscard]] double min_duration() const { return brake_time + optimum.time; }
};

[[nodiscard]] OtgResult prepare_axis(const AxisState& start, double pf, double vf, const AxisLimits& lim,
                                     AxisPlan& plan);

// The profile of a prepared joint that reaches its target at exactly `duration`. A rest target
// that no slower cruise can stretch to is reached at the optimum and then held.
[[nodiscard]] OtgResult retime_axis(const AxisPlan& plan, double duration, JointProfile& out);

[[nodiscard]] OtgResult plan_time_optimal(const AxisState& start, double pf, double vf, const AxisLimits& lim,
                                          JointProfile& out);

[[nodiscard]] OtgResult plan_with_duration(const AxisState& start, double pf, double vf, const AxisLimits& lim,
                                           double duration, JointProfile& out);

// The least time until the joint's position first reaches p0 + distance, the final velocity and
// acceleration free: full throttle towards the target (jerk to the acceleration limit, hold, jerk
// down so the acceleration reaches zero exactly at the velocity limit, cruise). Assumes a start
// inside the limits (|v0| <= V, |a0| <= A, and no inevitable overshoot of V); otherwise NaN.
[[nodiscard]] double fastest_reach_time(double distance, double v0, double a0, const AxisLimits& lim);

}  // namespace parry::otg
