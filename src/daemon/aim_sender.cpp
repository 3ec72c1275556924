#include "daemon/aim_sender.hpp"

#include "parry/table_query.hpp"

namespace parry::daemon {

namespace {

predict::AimSettings aim_settings(const CellConfig& cell, const TableView& table) {
    predict::AimSettings s;
    s.shield_offset = cell.shield.offset;
    s.plate_reach = plate_reach(table.dome());
    s.home = cell.robot.home;
    return s;
}

}  // namespace

AimSender::AimSender(const CellConfig& cell, const TableView& table, const execute::MotionCertifier& certifier,
                     AimRing& aims, SharedStatus& shared, LogRing& log)
    : cell_(cell),
      aims_(aims),
      shared_(shared),
      log_(log),
      search_(irb1600_6_12_geometry(), cell.robot.limits, aim_settings(cell, table), &certifier),
      planner_(search_, cell.robot.home, cell.perception.reaim_threshold) {}

predict::AimDecision AimSender::on_prediction(const AimPrediction& p) {
    const double started = monotonic_now();
    // aim_taken first: a way home it names was pushed before it.
    const std::uint32_t taken = shared_.aim_taken.load(std::memory_order_acquire);
    while (shared_.home_motions.try_pop(home_motion_)) planner_.add_motion(home_motion_);
    if (taken == kNoAimWanted) return predict::AimDecision::kNoAim;
    const double switch_time = started + cell_.egm.lookahead + kSwitchLead;
    const predict::AimDecision decision = planner_.on_fit(*p.estimate, p.from, p.until, p.crossing, p.lateral_sigma,
                                                          p.ball, taken, switch_time, p.table, update_);
    shared_.aim_search.record(to_ns(monotonic_now() - started));
    if (planner_.last_aim().certify_seconds > 0.0)
        shared_.aim_certify.record(to_ns(planner_.last_aim().certify_seconds));
    constexpr auto r = std::memory_order_relaxed;
    const int refused = planner_.last_aim().refused;
    if (refused > 0) shared_.aims_refused_certification.fetch_add(static_cast<std::uint64_t>(refused), r);
    switch (decision) {
        case predict::AimDecision::kOutlier: shared_.aims_outliers.fetch_add(1, r); return decision;
        case predict::AimDecision::kTooLate: shared_.aims_too_late.fetch_add(1, r); return decision;
        case predict::AimDecision::kFirst:
        case predict::AimDecision::kNextBall:
        case predict::AimDecision::kReaim: break;
        default: return decision;
    }
    (decision == predict::AimDecision::kReaim ? shared_.aims_reaim : shared_.aims_first).fetch_add(1, r);
    update_.observed_at = p.observed_at;
    update_.received_at = p.received_at;
    log_text(log_, LogLevel::kInfo, p.received_at,
             "aim %u (%s, ball %u, from %u): %d frames, slack %.3f s, arrives %s in %.3f s", update_.serial,
             predict::aim_decision_name(decision), p.ball, update_.base, p.frames, update_.slack,
             update_.motion.from_table ? "by the table"
             : update_.moving          ? "moving"
                                       : "at rest",
             update_.motion.arrival());
    if (!aims_.try_push(update_))
        log_text(log_, LogLevel::kWarning, p.received_at, "perception: aim ring full, aim dropped");
    return decision;
}

}  // namespace parry::daemon
