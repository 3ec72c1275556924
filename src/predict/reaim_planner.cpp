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
    }
    return "?";
}

ReaimPlanner::ReaimPlanner(const AimSearch& search, const JointVector& home, double reaim_threshold)
    : search_(search), home_(home), threshold_(reaim_threshold) {}

void ReaimPlanner::reset() {
    have_previous_ = false;
    for (Sent& s : history_) s.serial = 0;
}

const ReaimPlanner::Sent* ReaimPlanner::find(std::uint32_t serial) const {
    for (const Sent& s : history_) {
        if (s.serial == serial && serial != 0) return &s;
    }
    return nullptr;
}

void ReaimPlanner::remember(const AimUpdate& update) {
    Sent& s = history_[next_slot_];
    next_slot_ = (next_slot_ + 1) % kHistory;
    s.serial = update.serial;
    s.start_time = update.switch_time;
    s.motion = update.motion;
    s.moving = update.moving;
    for (int j = 0; j < kJointCount; ++j) s.target[j] = update.target[j];
}

AimDecision ReaimPlanner::on_fit(const fit::TrajectoryEstimate& estimate, double from, double until,
                                 const Eigen::Vector3d& crossing, double lateral_sigma, std::uint32_t taken,
                                 double switch_time, const TableCandidate& table, AimUpdate& out) {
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
    if (current != nullptr) {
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
        remember(out);
        return AimDecision::kFirst;
    }
    if (aim_.status != AimStatus::kFound) return AimDecision::kNoAim;
    if (aim_.slack < 0.0) return AimDecision::kTooLate;
    if (current != nullptr) {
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
    remember(out);
    return current == nullptr ? AimDecision::kFirst : AimDecision::kReaim;
}

}  // namespace parry::predict
