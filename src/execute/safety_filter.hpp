#pragma once
// The last gate before EGM: every outgoing setpoint, relative to the
// previously sent one, must be
//   finite                      position and velocity feed-forward
//   inside the joint limits     lower <= q <= upper, |v| <= v_max
//   within the velocity limit   |q - q_prev| <= v_max * dt
//   within the accel limit      |v - v_prev| <= a_max * dt
// A setpoint that breaks a rule is replaced by the nearest admissible one (per joint: the nearest
// point of the admissible interval; a non-finite position holds q_prev, a non-finite velocity is
// taken as 0 before clamping) and the fault names the first rule and joint broken. Because the
// previous setpoint is always admissible, the admissible set is never empty. dt that is not finite
// and > 0 admits no change: the previous setpoint is repeated (kBadCycleTime).
// Pure logic: no allocation, no I/O.
#include <cstdint>

#include "execute/setpoint_streamer.hpp"
#include "parry/joints.hpp"

namespace parry::execute {

enum class SafetyRule : std::uint8_t {
    kNone = 0,
    kNotConfigured,      // limits invalid or reset() never succeeded: the previous setpoint is held
    kBadCycleTime,       // dt not finite or <= 0
    kNotFinite,          // a position or velocity component is NaN or inf
    kPositionLimit,      // q outside [lower, upper]
    kPositionStep,       // |q - q_prev| > v_max * dt
    kVelocityLimit,      // |v| > v_max
    kAccelerationStep,   // |v - v_prev| > a_max * dt
};
inline constexpr int kSafetyRuleCount = 8;
[[nodiscard]] const char* safety_rule_name(SafetyRule rule);

// What one filter() call found. `rule`/`joint` = the first violation (rules in the order above,
// then the lowest joint); `rule_mask` has bit r for every rule r violated, `joint_mask` bit j for
// every joint clamped. ok() iff the output equals the input.
struct [[nodiscard]] SafetyFault {
    SafetyRule rule = SafetyRule::kNone;
    int joint = -1;  // -1 when not joint-specific (kNotConfigured, kBadCycleTime) or no fault
    std::uint32_t rule_mask = 0;
    std::uint32_t joint_mask = 0;
    [[nodiscard]] bool ok() const { return rule == SafetyRule::kNone; }
};

enum class SafetyInit : std::uint8_t {
    kOk = 0,
    kBadLimits,        // a limit not finite, lower > upper, or v_max / a_max not > 0
    kNotFinite,        // the initial position is not finite
    kOutsideLimits,    // the initial position is outside the joint limits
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

    // Filters `in` for a cycle of `dt` s into `out` (may alias `in`), which becomes the previous setpoint.
    SafetyFault filter(const Setpoint& in, double dt, Setpoint& out);

    [[nodiscard]] const Setpoint& previous() const { return previous_; }
    [[nodiscard]] bool ready() const { return ready_; }
    [[nodiscard]] std::uint64_t fault_count() const { return fault_count_; }
    [[nodiscard]] const JointLimits& limits() const { return limits_; }

private:
    JointLimits limits_;
    bool limits_ok_ = false;
    bool ready_ = false;
    Setpoint previous_{};
    std::uint64_t fault_count_ = 0;
};

}  // namespace parry::execute
