#pragma once
// The robot controller's joint motion under EGM position guidance, as ABB documents it
// (egm.md §2.5, §2.6; manual 3HAC073318 §2.3):
//
//   speed = k · (reference − position) + speedRef,   low-pass filtered, then to the servo
//
// with k = "Default Proportional Position Gain" (0..20, default 5 /s) × \PosCorrGain (0..1,
// default 1), the low-pass bandwidth "Default Low Pass Filter Bandwidth" / \LpFilter (default
// 20 Hz), and the control lag: a reference takes effect `lag` after the EgmRobot it answers
// ("10–20 ms depending on the robot type"). Joint speeds are clamped to the joint velocity
// limits, as the servo cannot go faster.
//
// Modelling choices (documented assumptions, not ABB facts):
//   * the law runs at the physics step (1 ms), the references arrive every EGM cycle (4 ms) and
//     are held in between;
//   * Level "filtering" (ABB's default, level 1): first-order low-pass at `bandwidth` on the
//     speed; level "raw" (level 0): no low-pass (ABB warns the real robot then vibrates);
//   * position() is the motor reference, the integral of the commanded speed: what the servo
//     below the EGM layer tracks. The kinematic arm IS that reference; the physical arm follows
//     it within its drives' torque (joint_servo.hpp, sim_cell.hpp).
#include <cstdint>
#include <deque>

#include "parry/joints.hpp"

namespace parry::sim {

enum class EgmFilterLevel : std::uint8_t { kRaw = 0, kFiltering = 1 };

struct EgmMotionConfig {
    double position_gain = 5.0;  // 1/s: Default Proportional Position Gain
    double pos_corr_gain = 1.0;  // \PosCorrGain, 0..1 (0: pure speed control)
    double bandwidth = 20.0;     // Hz: low-pass on the speed (level kFiltering)
    EgmFilterLevel level = EgmFilterLevel::kFiltering;
    double lag = 0.016;  // s: reference effective this long after the EgmRobot it answers
    JointVector velocity_limit = JointVector::Constant(1e9);  // rad/s
    bool position_only = false;  // the sensor's speedRef is dropped: a position-only sensor
};

class EgmMotion {
public:
    EgmMotion(const EgmMotionConfig& config, const JointVector& start);

    // A reference from the sensor: position (rad) and speed feed-forward (rad/s, zero when the
    // sensor sent none), answering the EgmRobot sent at `answered_time`. It takes effect at
    // answered_time + lag; references must arrive in order of answered_time.
    void add_reference(double answered_time, const JointVector& position, const JointVector& speed);

    // Advances from `time` to time + dt: applies the references due by `time`, runs the law,
    // integrates the joints.
    void step(double time, double dt);

    [[nodiscard]] const JointVector& position() const { return q_; }
    [[nodiscard]] const JointVector& velocity() const { return qd_; }
    [[nodiscard]] const JointVector& acceleration() const { return qdd_; }
    // The reference in force (EgmRobot.planned).
    [[nodiscard]] const JointVector& reference() const { return reference_; }
    // % of the velocity capability the unclamped law asked for in the last step (the largest
    // joint): EgmRobot.utilizationRate.
    [[nodiscard]] double utilization() const { return utilization_; }
    [[nodiscard]] const EgmMotionConfig& config() const { return config_; }

private:
    struct Pending {
        double effective;
        JointVector position;
        JointVector speed;
    };
    EgmMotionConfig config_;
    JointVector q_;
    JointVector qd_ = JointVector::Zero();
    JointVector qdd_ = JointVector::Zero();
    JointVector filtered_ = JointVector::Zero();
    JointVector reference_;
    JointVector speed_ref_ = JointVector::Zero();
    double utilization_ = 0.0;
    std::deque<Pending> pending_;
};

}  // namespace parry::sim
