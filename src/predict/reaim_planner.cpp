#include "predict/reaim_planner.hpp"

#include <cmath>

namespace parry::predict {

const char* aim_decision_name(AimDecision decision) {
    switch (decision) {
        case AimDecision::kNoAim: return "no-aim";
        case AimDecision::kFirst: return "first";
        case AimDecision::kReaim: return "re-aim";
        case AimDecision::kKeep: return "keep";
        case AimDecision::kOutlier: return "outlier";
        case AimDecision::kTooLate: return "too-late";
        case AimDecision::kUnknownBase: return "unknown-base";
        case AimDecision::kNextBall: return "next-ball";
    }
    return "?";
}

ReaimPlanner::ReaimPlanner(const AimSearch& search, const JointVector& home, double reaim_threshold)
    : search_(search), home_(home), threshold_(reaim_threshold) {}

void ReaimPlanner::reset() {
    have_ball_ = false;
    have_previous_ = false;
    for (Sent& s : history_) s.serial = 0;
}

const ReaimPlanner::Sent* ReaimPlanner::find(std::uint32_t serial) const {
    for (const Sent& s : history_) {
        if (s.serial == serial && serial != 0) return &s;
    }
    return nullptr;
}

ReaimPlanner::Sent& ReaimPlanner::remember(std::uint32_t serial, double start_time, const execute::AimMotion& motion) {
    Sent& s = history_[next_slot_];
    next_slot_ = (next_slot_ + 1) % kHistory;
    s.serial = serial;
    s.start_time = start_time;
    s.motion = motion;
    s.moving = false;
    s.target = motion.end();
    s.aims_ball = false;
    return s;
}

void ReaimPlanner::add_motion(const ControlMotion& m) { (void)remember(m.serial, m.start_time, m.motion); }

AimDecision ReaimPlanner::on_fit(const fit::TrajectoryEstimate& estimate, double from, double until,
                                 const Eigen::Vector3d& crossing, double lateral_sigma, std::uint32_t ball,
                                 std::uint32_t taken, double switch_time, const TableCandidate& table, AimUpdate& out) {
    if (!have_ball_ || ball != ball_) {
        have_ball_ = true;
        ball_ = ball;
        have_previous_ = false;
    }
    const bool agrees =
        have_previous_ && (crossing - previous_crossing_).norm() <= kAgreementSigmas * lateral_sigma + kAgreementSlack;
    previous_crossing_ = crossing;
    have_previous_ = true;
    JointVector q = home_, qd = JointVector::Zero(), qdd = JointVector::Zero();
    const Sent* current = nullptr;
    if (taken != 0) {
        current = find(taken);
        if (current == nullptr) return AimDecision::kUnknownBase;
        current->motion.sample(switch_time - current->start_time, q, qd, qdd);
    }
    search_.search(estimate, from, until, lateral_sigma, q, qd, qdd, switch_time, aim_);
    // The motion under way aims at this ball, or at another (or is the way home).
    const bool own_aim = current != nullptr && current->aims_ball && current->ball == ball;
    if (own_aim) {
        // The current aim stands while its plate stops the newest prediction after it arrives.
        const PlateCheck check = search_.check_plate(estimate, from, until, current->target);
        const double arrival = current->start_time + current->motion.arrival();
        const bool in_time = current->moving
                                 ? std::abs(check.ball_time - arrival) <= kTimingTolerance + AimSearch::kArrivalLead
                                 : check.ball_time >= arrival;
        if (check.stops && in_time) return AimDecision::kKeep;
    }
    // The first motion: the table's trajectory when it arrives with more slack.
    const double table_slack =
        table.record != nullptr ? table.ball_time - (switch_time + table.record->block_time) : -1e9;
    if (current == nullptr && table_slack >= 0.0 && (aim_.status != AimStatus::kFound || table_slack > aim_.slack) &&
        out.motion.set_table(*table.record, table.points)) {
        out.serial = ++serial_;
        out.base = 0;
        out.switch_time = switch_time;
        out.moving = false;
        for (int j = 0; j < kJointCount; ++j) out.target[j] = table.record->goal[j];
        out.ball_time = table.ball_time;
        out.slack = table_slack;
        return sent(out, ball, AimDecision::kFirst);
    }
    if (aim_.status != AimStatus::kFound) return AimDecision::kNoAim;
    if (aim_.slack < 0.0) return AimDecision::kTooLate;
    if (own_aim) {
        if ((aim_.target - current->target).cwiseAbs().maxCoeff() <= threshold_) return AimDecision::kKeep;
        if (!agrees) return AimDecision::kOutlier;
    }
    out.serial = ++serial_;
    out.base = taken;
    out.switch_time = switch_time;
    out.motion = aim_.motion;
    out.moving = aim_.moving;
    for (int j = 0; j < kJointCount; ++j) out.target[j] = aim_.target[j];
    out.ball_time = aim_.ball_time;
    out.slack = aim_.slack;
    return sent(out, ball,
                current == nullptr ? AimDecision::kFirst
                : own_aim          ? AimDecision::kReaim
                                   : AimDecision::kNextBall);
}

AimDecision ReaimPlanner::sent(AimUpdate& out, std::uint32_t ball, AimDecision decision) {
    out.ball = ball;
    out.new_ball = decision == AimDecision::kNextBall;
    Sent& s = remember(out.serial, out.switch_time, out.motion);
    s.moving = out.moving;
    for (int j = 0; j < kJointCount; ++j) s.target[j] = out.target[j];
    s.aims_ball = true;
    s.ball = ball;
    return decision;
}

}  // namespace parry::predict
