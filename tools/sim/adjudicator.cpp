#include "sim/adjudicator.hpp"

namespace parry::sim {

const char* outcome_name(Outcome outcome) {
    switch (outcome) {
        case Outcome::kPending: return "pending";
        case Outcome::kBlocked: return "blocked";
        case Outcome::kHit: return "hit";
    }
    return "?";
}

Outcome Adjudicator::step(double time, const Eigen::Vector3d& ball_centre, bool touches_shield, bool touches_arm) {
    if (outcome_ != Outcome::kPending) return outcome_;
    arm_touched_ = arm_touched_ || touches_arm;
    const bool in_inner = ((ball_centre - domes_.center).cwiseAbs() - domes_.inner_half).maxCoeff() < 0.0;
    // Inside D_i already: too late, even if the shield is touched in the same step.
    if (in_inner) {
        outcome_ = Outcome::kHit;
    } else if (touches_shield) {
        outcome_ = Outcome::kBlocked;
    }
    if (outcome_ != Outcome::kPending) decided_at_ = time;
    return outcome_;
}

}  // namespace parry::sim
