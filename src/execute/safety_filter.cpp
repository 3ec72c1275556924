#include "execute/safety_filter.hpp"

#include <algorithm>
#include <cmath>

namespace parry::execute {

const char* safety_rule_name(SafetyRule rule) {
    switch (rule) {
        case SafetyRule::kNone: return "none";
        case SafetyRule::kNotConfigured: return "not-configured";
        case SafetyRule::kBadCycleTime: return "bad-cycle-time";
        case SafetyRule::kNotFinite: return "not-finite";
        case SafetyRule::kPositionLimit: return "position-limit";
        case SafetyRule::kPositionStep: return "position-step";
        case SafetyRule::kVelocityLimit: return "velocity-limit";
        case SafetyRule::kAccelerationStep: return "acceleration-step";
        case SafetyRule::kJerkStep: return "jerk-step";
    }
    return "unknown";
}

const char* safety_init_name(SafetyInit status) {
    switch (status) {
        case SafetyInit::kOk: return "ok";
        case SafetyInit::kBadLimits: return "bad-limits";
        case SafetyInit::kNotFinite: return "not-finite";
        case SafetyInit::kOutsideLimits: return "outside-limits";
    }
    return "unknown";
}

SafetyFilter::SafetyFilter(const JointLimits& limits) : limits_(limits) {
    limits_ok_ = true;
    for (int j = 0; j < kJointCount; ++j) {
        const bool finite = std::isfinite(limits.lower[j]) && std::isfinite(limits.upper[j]) &&
                            std::isfinite(limits.velocity[j]) && std::isfinite(limits.acceleration[j]) &&
                            std::isfinite(limits.jerk[j]);
        if (!finite || !(limits.lower[j] <= limits.upper[j]) || !(limits.velocity[j] > 0.0) ||
            !(limits.acceleration[j] > 0.0) || !(limits.jerk[j] > 0.0))
            limits_ok_ = false;
    }
}

SafetyInit SafetyFilter::reset(const JointVector& position) {
    if (!limits_ok_) return SafetyInit::kBadLimits;
    if (!position.allFinite()) return SafetyInit::kNotFinite;
    if (!limits_.contains(position)) return SafetyInit::kOutsideLimits;
    previous_.position = position;
    previous_.velocity.setZero();
    previous_acceleration_.setZero();
    previous_interval_ = 0.0;
    previous_time_known_ = false;
    ready_ = true;
    return SafetyInit::kOk;
}

namespace {

struct Tally {
    SafetyFault fault;
    void note(SafetyRule rule, int joint) {
        const auto r = static_cast<std::uint32_t>(rule);
        fault.rule_mask |= 1u << r;
        if (joint >= 0) fault.joint_mask |= 1u << joint;
        // First by rule order, then by joint.
        if (fault.rule == SafetyRule::kNone || r < static_cast<std::uint32_t>(fault.rule) ||
            (rule == fault.rule && joint >= 0 && joint < fault.joint)) {
            fault.rule = rule;
            fault.joint = joint;
        }
    }
};

}  // namespace

SafetyFault SafetyFilter::filter(const Setpoint& in, double sample_time, double dt, Setpoint& out) {
    Tally tally;
    if (!limits_ok_ || !ready_) {
        tally.note(SafetyRule::kNotConfigured, -1);
        out = previous_;
        ++fault_count_;
        return tally.fault;
    }
    if (!(std::isfinite(dt) && dt > 0.0)) {
        tally.note(SafetyRule::kBadCycleTime, -1);
        out = previous_;
        ++fault_count_;
        return tally.fault;
    }
    double interval = dt;
    if (previous_time_known_ && std::isfinite(sample_time) && sample_time > previous_time_)
        interval = sample_time - previous_time_;
    Setpoint result;
    JointVector acceleration;
    for (int j = 0; j < kJointCount; ++j) {
        const double q_prev = previous_.position[j];
        const double v_prev = previous_.velocity[j];
        const double v_max = limits_.velocity[j];
        // A time-optimal trajectory runs exactly at its limits: a setpoint within kRoundingSlack
        // (relative) of a limit is the rounding of evaluating it, passed unchanged; beyond that it
        // is a violation, clamped to the exact limit.
        const double step = v_max * dt;
        const double dv = limits_.acceleration[j] * dt;
        constexpr double kTolerance = 1.0 + SafetyFilter::kRoundingSlack;

        double q = in.position[j];
        if (!std::isfinite(q)) {
            tally.note(SafetyRule::kNotFinite, j);
            q = q_prev;
        } else {
            const bool outside = q < limits_.lower[j] || q > limits_.upper[j];
            const bool jump = std::abs(q - q_prev) > step * kTolerance;
            if (outside) tally.note(SafetyRule::kPositionLimit, j);
            if (jump) tally.note(SafetyRule::kPositionStep, j);
            if (outside || jump) {
                const double lo = std::max(limits_.lower[j], q_prev - step);
                const double hi = std::min(limits_.upper[j], q_prev + step);
                q = std::clamp(q, std::min(lo, q_prev), std::max(hi, q_prev));
                // Rounding of q_prev ± step can leave |q - q_prev| a few ulps above the bound.
                while (std::abs(q - q_prev) > step) q = std::nextafter(q, q_prev);
            }
        }

        double v = in.velocity[j];
        if (!std::isfinite(v)) {
            tally.note(SafetyRule::kNotFinite, j);
            v = 0.0;
        }
        // The velocities the jerk bound admits: a = (v - v_prev) / h within j_max (h + h_prev) / 2
        // of the previous acceleration.
        const double a_prev = previous_acceleration_[j];
        const double da = limits_.jerk[j] * 0.5 * (interval + previous_interval_);
        const double jerk_lo = v_prev + interval * (a_prev - da);
        const double jerk_hi = v_prev + interval * (a_prev + da);
        const double jerk_slack = kRoundingSlack * interval * (std::abs(a_prev) + da);
        const bool too_fast = std::abs(v) > v_max * kTolerance;
        const bool too_sudden = std::abs(v - v_prev) > dv * kTolerance;
        const bool too_jerky = v < jerk_lo - jerk_slack || v > jerk_hi + jerk_slack;
        if (too_fast) tally.note(SafetyRule::kVelocityLimit, j);
        if (too_sudden) tally.note(SafetyRule::kAccelerationStep, j);
        if (too_jerky) tally.note(SafetyRule::kJerkStep, j);
        if (too_fast || too_sudden || too_jerky) {
            const double vlo = std::max(-v_max, v_prev - dv);
            const double vhi = std::min(v_max, v_prev + dv);
            // Nearest to the jerk interval within the hard interval: the nearest point of their
            // intersection when they meet.
            v = std::clamp(std::clamp(v, jerk_lo, jerk_hi), std::min(vlo, v_prev), std::max(vhi, v_prev));
            while (std::abs(v - v_prev) > dv) v = std::nextafter(v, v_prev);
        }
        result.position[j] = q;
        result.velocity[j] = v;
        acceleration[j] = (v - v_prev) / interval;
    }
    out = result;
    previous_ = result;
    previous_acceleration_ = acceleration;
    previous_interval_ = interval;
    previous_time_ = sample_time;
    previous_time_known_ = std::isfinite(sample_time);
    if (!tally.fault.ok()) ++fault_count_;
    return tally.fault;
}

}  // namespace parry::execute
