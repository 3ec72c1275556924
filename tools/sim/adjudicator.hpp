#pragma once
// The referee of one throw, by one of two rules (the ball model decides which):
//
//   kFirstTouch  (the kinematic ball, which flies through everything) BLOCKED when the ball
//                touches the shield before its centre enters D_i, HIT when its centre enters D_i
//                first; decided at that step.
//   kPhysical    (the ball as a MuJoCo body, which bounces) judged on where the ball goes:
//                HIT               its centre entered D_i without touching the shield;
//                DEFLECTED-BUT-HIT it touched the shield and its centre still entered D_i;
//                BLOCKED           the arm (shield or any link) touched it and its centre never
//                                  entered D_i: decided at the first of these after the first
//                                  touch: the centre leaves D_o (having been inside it), the ball
//                                  rests (slower than kRestSpeed for kRestTime), or
//                                  kBlockTimeout passes.
//                Both hits are decided at the step the centre enters D_i (a touch in that same
//                step counts as a touch before). A ball the arm never touches and that never
//                enters D_i (the launcher missed) stays pending; the runner ends it.
// In both, a touch of the arm (not the shield) is recorded, and one of the static cell (the
// floor, the pedestal, an obstacle such as the pole, which stops the physical ball too).
#include <Eigen/Core>
#include <cstdint>

#include "parry/cell_config.hpp"

namespace parry::sim {

enum class Outcome : std::uint8_t { kPending = 0, kBlocked = 1, kHit = 2, kDeflectedHit = 3 };
[[nodiscard]] const char* outcome_name(Outcome outcome);

enum class RefereeRule : std::uint8_t { kFirstTouch = 0, kPhysical = 1 };

inline constexpr double kRestSpeed = 0.05;    // m/s
inline constexpr double kRestTime = 0.2;      // s
inline constexpr double kBlockTimeout = 1.0;  // s after the first touch

// What the referee sees of one physics step.
struct BallStep {
    double time = 0.0;                                 // s
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // m, world
    double speed = 0.0;                                // m/s
    bool touches_shield = false;
    bool touches_arm = false;     // a link other than the shield
    bool touches_static = false;  // the floor, the pedestal or an obstacle
};

class Adjudicator {
public:
    Adjudicator(const DomeConfig& domes, RefereeRule rule) : domes_(domes), rule_(rule) {}

    void reset() { *this = Adjudicator(domes_, rule_); }

    // One physics step, after contacts were detected.
    Outcome step(const BallStep& s);

    [[nodiscard]] Outcome outcome() const { return outcome_; }
    [[nodiscard]] double decided_at() const { return decided_at_; }
    [[nodiscard]] bool arm_touched() const { return arm_touched_; }
    [[nodiscard]] bool shield_touched() const { return shield_touched_; }
    [[nodiscard]] bool static_touched() const { return static_touched_; }
    [[nodiscard]] double shield_touched_at() const { return shield_touched_at_; }  // s, the first shield touch
    [[nodiscard]] RefereeRule rule() const { return rule_; }

private:
    [[nodiscard]] bool physical_block_decided(const BallStep& s, bool in_outer);

    DomeConfig domes_;
    RefereeRule rule_;
    Outcome outcome_ = Outcome::kPending;
    double decided_at_ = 0.0;
    bool arm_touched_ = false;
    bool shield_touched_ = false;
    bool static_touched_ = false;
    double shield_touched_at_ = -1.0;
    bool reached_outer_ = false;
    double first_touch_ = -1.0;  // s
    double slow_since_ = -1.0;   // s
};

}  // namespace parry::sim
