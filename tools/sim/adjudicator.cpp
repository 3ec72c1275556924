#include "sim/adjudicator.hpp"

namespace parry::sim {
namespace {

bool inside(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
    return ((p - centre).cwiseAbs() - half).maxCoeff() < 0.0;
}

}  // namespace

const char* outcome_name(Outcome outcome) {
    switch (outcome) {
        case Outcome::kPending: return "pending";
        case Outcome::kBlocked: return "blocked";
        case Outcome::kHit: return "hit";
        case Outcome::kDeflectedHit: return "deflected-but-hit";
    }
    return "?";
}

Outcome Adjudicator::step(const BallStep& s) {
    if (outcome_ != Outcome::kPending) return outcome_;
    const bool touched_before = shield_touched_ || arm_touched_;
    arm_touched_ = arm_touched_ || s.touches_arm;
    static_touched_ = static_touched_ || s.touches_static;
    if (s.touches_shield && !shield_touched_) shield_touched_at_ = s.time;
    shield_touched_ = shield_touched_ || s.touches_shield;
    const bool in_inner = inside(s.centre, domes_.center, domes_.inner_half);
    if (rule_ == RefereeRule::kFirstTouch) {
        // Inside D_i already: too late, even if the shield is touched in the same step.
        if (in_inner) {
            outcome_ = Outcome::kHit;
        } else if (s.touches_shield) {
            outcome_ = Outcome::kBlocked;
        }
    } else {
        if (!touched_before && (shield_touched_ || arm_touched_)) first_touch_ = s.time;
        if (in_inner) {
            outcome_ = shield_touched_ ? Outcome::kDeflectedHit : Outcome::kHit;
        } else if (physical_block_decided(s, inside(s.centre, domes_.center, domes_.outer_half))) {
            outcome_ = Outcome::kBlocked;
        }
    }
    if (outcome_ != Outcome::kPending) decided_at_ = s.time;
    return outcome_;
}

bool Adjudicator::physical_block_decided(const BallStep& s, bool in_outer) {
    const bool left_outer = reached_outer_ && !in_outer;
    reached_outer_ = reached_outer_ || in_outer;
    if (s.speed >= kRestSpeed) {
        slow_since_ = -1.0;
    } else if (slow_since_ < 0.0) {
        slow_since_ = s.time;
    }
    if (first_touch_ < 0.0) return false;
    const bool resting = slow_since_ >= 0.0 && s.time - slow_since_ >= kRestTime - 1e-9;
    return left_outer || resting || s.time - first_touch_ >= kBlockTimeout - 1e-9;
}

}  // namespace parry::sim
