#pragma once
// The robot side's check of every setpoint parryd sends, independent of parryd's own
// safety filter: each EgmSensor must carry six planned joints and six speed references that are
//   finite;
//   inside the joint limits (lower <= q <= upper, |v| <= v_max);
//   within the velocity limit since the previous reply: |q - q_prev| <= v_max * dt;
//   within the acceleration limit: |v - v_prev| <= a_max * dt;
//   and, while motion is not permitted (the robot reports motors off / MCI stopped, or the test
//   declared it forbidden, e.g. after an e-stop), the same position as the previous reply once
//   `grace` replies have passed (the ones already on their way when the cause appeared).
// One setpoint is exempt from the step limits: a stop — zero speed reference at the previous
// reply's position, or at a position the robot itself recently reported (note_feedback()).
// That is what parryd sends when a fault or a stopped robot ends motion: it commands no motion,
// so it is always safe, although it is a velocity step.
// dt is taken from the replies' header tm (parryd's ms clock) plus 1 ms for its truncation, so
// the bound is never tighter than parryd's own cycle time. Host code.
#include <cstdint>
#include <string>

#include "parry/egm_messages.hpp"
#include "parry/joints.hpp"

namespace parry::sim {

struct InvariantCounts {
    std::uint64_t checked = 0;
    std::uint64_t not_finite = 0;
    std::uint64_t outside_limits = 0;
    std::uint64_t too_fast = 0;         // position step beyond v_max * dt
    std::uint64_t too_hard = 0;         // velocity step beyond a_max * dt
    std::uint64_t moved_forbidden = 0;  // position changed while motion was not permitted
    std::uint64_t holds = 0;            // stop-where-the-robot-stands setpoints (exempt from the step limits)
    [[nodiscard]] std::uint64_t violations() const {
        return not_finite + outside_limits + too_fast + too_hard + moved_forbidden;
    }
};

class SetpointInvariants {
public:
    explicit SetpointInvariants(const JointLimits& limits, int grace = 3) : limits_(limits), grace_(grace) {}

    // Motion not permitted from the next reply on (grace replies exempt), or permitted again.
    void set_forbidden(bool forbidden);
    // The robot's measured joints (degrees, as on the wire) of a message on its way to parryd.
    void note_feedback(const EgmValues& joints_deg);
    // One reply, in the order parryd sent it.
    void check(const EgmSensor& reply);

    [[nodiscard]] const InvariantCounts& counts() const { return counts_; }
    [[nodiscard]] const std::string& first_violation() const { return first_; }

private:
    void violation(std::uint64_t& counter, const std::string& what);

    JointLimits limits_;
    int grace_;
    bool forbidden_ = false;
    int grace_left_ = 0;
    bool have_previous_ = false;
    double previous_q_[kJointCount] = {};  // rad
    double previous_v_[kJointCount] = {};  // rad/s
    std::uint32_t previous_tm_ = 0;
    static constexpr int kFeedbackHistory = 32;
    double feedback_deg_[kFeedbackHistory][kJointCount] = {};
    int feedback_count_ = 0;  // total noted (the ring holds the newest kFeedbackHistory)
    InvariantCounts counts_;
    std::string first_;
};

}  // namespace parry::sim
