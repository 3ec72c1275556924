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
                     AimRing& aims, Handoffs& handoffs, LogRing& log)
    : cell_(cell),
      aims_(aims),
      handoffs_(handoffs),
      log_(log),
      search_(irb1600_6_12_geometry(), cell.robot.limits, aim_settings(cell, table), &certifier),
      planner_(search_, cell.robot.home, cell.perception.reaim_threshold) {}

predict::AimDecision AimSender::on_prediction(const AimPrediction& p) {
    const double started = monotonic_now();
    // aim_taken first: a way home it names was pushed before it.
    const std::uint32_t taken = handoffs_.aim_taken.load(std::memory_order_acquire);
    while (handoffs_.home_motions.try_pop(home_motion_)) planner_.add_motion(home_motion_);
    if (taken == kNoAimWanted) return predict::AimDecision::kNoAim;
    const double switch_time = started + cell_.egm.lookahead + kSwitchLead;
    const predict::AimDecision decision = planner_.on_fit(*p.estimate, p.from, p.until, p.crossing, p.lateral_sigma,
                                                          p.ball, taken, switch_time, p.table, update_);
    search_timing_.record(to_ns(monotonic_now() - started));
    if (planner_.last_aim().certify_seconds > 0.0) certify_timing_.record(to_ns(planner_.last_aim().certify_seconds));
    const int refused = planner_.last_aim().refused;
    if (refused > 0) counters_.refused_certification += static_cast<std::uint64_t>(refused);
    bool sends = false;
    switch (decision) {
        case predict::AimDecision::kOutlier: ++counters_.outliers_ignored; break;
        case predict::AimDecision::kTooLate: ++counters_.too_late; break;
        case predict::AimDecision::kReaim: ++counters_.reaim, sends = true; break;
        case predict::AimDecision::kFirst:
        case predict::AimDecision::kNextBall: ++counters_.first, sends = true; break;
        default: break;
    }
    board_.publish(counters_);
    if (!sends) return decision;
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
