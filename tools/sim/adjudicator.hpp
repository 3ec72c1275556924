#pragma once
// The referee of one throw: BLOCKED when the ball touches the shield before its centre enters
// D_i (the inner dome, [domes] of the cell), HIT when its centre enters D_i first. A touch of the
// arm (not the shield) is recorded but decides nothing: the ball flies on in the simulation
// (the kinematic ball is not deflected), and whether it then reaches D_i decides.
#include <Eigen/Core>
#include <cstdint>

#include "parry/cell_config.hpp"

namespace parry::sim {

enum class Outcome : std::uint8_t { kPending = 0, kBlocked = 1, kHit = 2 };
[[nodiscard]] const char* outcome_name(Outcome outcome);

class Adjudicator {
public:
    explicit Adjudicator(const DomeConfig& domes) : domes_(domes) {}

    void reset() { *this = Adjudicator(domes_); }

    // One physics step at `time` (s), after contacts were detected.
    Outcome step(double time, const Eigen::Vector3d& ball_centre, bool touches_shield, bool touches_arm);

    [[nodiscard]] Outcome outcome() const { return outcome_; }
    [[nodiscard]] double decided_at() const { return decided_at_; }
    [[nodiscard]] bool arm_touched() const { return arm_touched_; }

private:
    DomeConfig domes_;
    Outcome outcome_ = Outcome::kPending;
    double decided_at_ = 0.0;
    bool arm_touched_ = false;
};

}  // namespace parry::sim
