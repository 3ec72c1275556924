#pragma once
// The last gate before EGM: every outgoing setpoint, relative to the
// previously sent one, must be
//   finite                      position and velocity feed-forward
//   inside the joint limits     lower <= q <= upper, |v| <= v_max
//   within the velocity limit   |q - q_prev| <= v_max * dt
//   within the accel limit      |v - v_prev| <= a_max * dt
//   within the jerk limit       |a - a_prev| <= j_max * (h + h_prev) / 2, a = (v - v_prev) / h
//
// The jerk rule works on the times the setpoints were sampled at (h = the interval between this
// sample and the previous one), not on the cycle dt: a reply that comes early after a late one
// samples a smooth motion at uneven times, and a rule on dt would take that for a jerk. On any
// motion whose jerk stays within j_max the bound holds exactly: the second divided difference of
// the velocity over three samples is half the jerk at some point between them. After reset() the
// arm has been at rest "since forever" (a_prev = 0, h_prev = 0), so a motion starting from rest
// passes only if its acceleration starts at zero.
// A setpoint that breaks a rule is replaced by the nearest admissible one (per joint: the nearest
// point of the admissible interval; a non-finite position holds q_prev, a non-finite velocity is
// taken as 0 before clamping) and the fault names the first rule and joint broken. Because the
// previous setpoint is always admissible, the position and velocity intervals are never empty;
// where the jerk interval does not meet the velocity one (only after an earlier clamp), the
// velocity and acceleration limits win and the jerk rule stays broken. dt that is not finite and
// > 0 admits no change: the previous setpoint is repeated (kBadCycleTime).
// Pure logic: no allocation, no I/O.
#include <cstdint>

#include "execute/setpoint_streamer.hpp"
#include "parry/joints.hpp"

namespace parry::execute {

enum class SafetyRule : std::uint8_t {
    kNone = 0,
    kNotConfigured,     // limits invalid or reset() never succeeded: the previous setpoint is held
    kBadCycleTime,      // dt not finite or <= 0
    kNotFinite,         // a position or velocity component is NaN or inf
    kPositionLimit,     // q outside [lower, upper]
    kPositionStep,      // |q - q_prev| > v_max * dt
    kVelocityLimit,     // |v| > v_max
    kAccelerationStep,  // |v - v_prev| > a_max * dt
    kJerkStep,          // the implied acceleration changed faster than j_max
};
inline constexpr int kSafetyRuleCount = 9;
[[nodiscard]] const char* safety_rule_name(SafetyRule rule);

// What one filter() call found. `rule`/`joint` = the first violation (rules in the order above,
// then the lowest joint); `rule_mask` has bit r for every rule r violated, `joint_mask` bit j for
// every joint clamped (or left breaking the jerk rule where it cannot hold with the others).
// ok() iff the input met every rule; then the output equals it.
struct [[nodiscard]] SafetyFault {
    SafetyRule rule = SafetyRule::kNone;
    int joint = -1;  // -1 when not joint-specific (kNotConfigured, kBadCycleTime) or no fault
    std::uint32_t rule_mask = 0;
    std::uint32_t joint_mask = 0;
    [[nodiscard]] bool ok() const { return rule == SafetyRule::kNone; }
};

enum class SafetyInit : std::uint8_t {
    kOk = 0,
    kBadLimits,      // a limit not finite, lower > upper, or v_max / a_max / j_max not > 0
    kNotFinite,      // the initial position is not finite
    kOutsideLimits,  // the initial position is outside the joint limits
};
[[nodiscard]] const char* safety_init_name(SafetyInit status);

class SafetyFilter {
public:
    // Relative: a setpoint this close beyond a step or speed limit is the rounding of a
    // trajectory planned exactly at its limits, and passes unchanged.
    static constexpr double kRoundingSlack = 1e-9;

    explicit SafetyFilter(const JointLimits& limits);

    // The robot's actual position (zero velocity) becomes the previous setpoint. Must succeed
    // before filter() passes anything.
    [[nodiscard]] SafetyInit reset(const JointVector& position);

    // Filters `in`, sampled at `sample_time` (s, any clock, increasing), for a cycle of `dt` s into
    // `out` (may alias `in`), which becomes the previous setpoint. A sample time that does not
    // follow the previous one (the first after reset(), or not finite) is taken as dt after it.
    SafetyFault filter(const Setpoint& in, double sample_time, double dt, Setpoint& out);

    [[nodiscard]] const Setpoint& previous() const { return previous_; }
    [[nodiscard]] bool ready() const { return ready_; }
    [[nodiscard]] std::uint64_t fault_count() const { return fault_count_; }
    [[nodiscard]] const JointLimits& limits() const { return limits_; }

private:
    JointLimits limits_;
    bool limits_ok_ = false;
    bool ready_ = false;
    Setpoint previous_{};
    JointVector previous_acceleration_ = JointVector::Zero();  // (v - v_prev) / h of the last output
    double previous_interval_ = 0.0;                           // its h
    double previous_time_ = 0.0;                               // its sample time
    bool previous_time_known_ = false;
    std::uint64_t fault_count_ = 0;
};

}  // namespace parry::execute
