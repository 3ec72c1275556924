#include "execute/online_streamer.hpp"

#include <cmath>

namespace parry::execute {

const char* reaim_result_name(ReaimResult result) {
    switch (result) {
        case ReaimResult::kTaken: return "taken";
        case ReaimResult::kNotExecuting: return "not-executing";
        case ReaimResult::kStale: return "stale";
        case ReaimResult::kLate: return "late";
        case ReaimResult::kQueueFull: return "queue-full";
    }
    return "?";
}

OnlineStreamer::OnlineStreamer(double lookahead, const JointVector& home, const JointLimits& limits)
    : lookahead_(std::isfinite(lookahead) && lookahead > 0.0 ? lookahead : 0.0), home_(home), limits_(limits) {
    last_.position = home;
    goal_ = home;
}

StreamError OnlineStreamer::start(const AimMotion& motion, double start_time, std::uint32_t serial) {
    if (phase_ != StreamPhase::kAtHome) return StreamError::kBusy;
    if (!std::isfinite(start_time) || !(motion.duration() >= 0.0)) return StreamError::kNotFinite;
    JointVector q, qd, qdd;
    motion.sample(0.0, q, qd, qdd);
    if ((q - home_).cwiseAbs().maxCoeff() > SetpointStreamer::kHomeTolerance || qd.cwiseAbs().maxCoeff() > 0.0) {
        return StreamError::kNotFromHome;
    }
    motion_ = motion;
    start_ = start_time;
    serial_ = serial;
    pending_count_ = 0;
    goal_ = motion.end();
    phase_ = StreamPhase::kExecuting;
    return StreamError::kOk;
}

ReaimResult OnlineStreamer::check_reaim(double switch_time, std::uint32_t base, double now) const {
    if (phase_ != StreamPhase::kExecuting && phase_ != StreamPhase::kHolding && phase_ != StreamPhase::kReturning)
        return ReaimResult::kNotExecuting;
    if (base != newest_serial()) return ReaimResult::kStale;
    if (!(switch_time > now + lookahead_) ||
        (pending_count_ > 0 && !(switch_time > pending_[pending_count_ - 1].start))) {
        return ReaimResult::kLate;
    }
    if (pending_count_ == kMaxPending) return ReaimResult::kQueueFull;
    return ReaimResult::kTaken;
}

ReaimResult OnlineStreamer::reaim(const AimMotion& motion, double switch_time, std::uint32_t serial, std::uint32_t base,
                                  double now) {
    const ReaimResult check = check_reaim(switch_time, base, now);
    if (check != ReaimResult::kTaken) return check;
    Pending& p = pending_[pending_count_++];
    p.motion = motion;
    p.start = switch_time;
    p.serial = serial;
    return ReaimResult::kTaken;
}

StreamError OnlineStreamer::start_home_motion(const JointVector& from, const JointLimits& limits, double now,
                                              const MotionCertifier& certifier, StreamPhase phase) {
    const JointVector rest = JointVector::Zero();
    home_motion_.from_table = false;
    home_motion_.has_brake = false;
    if (otg::plan(from, rest, rest, home_, rest, limits, home_motion_.approach) != otg::OtgResult::kOk ||
        certifier.certify(home_motion_) != Certification::kCertified) {
        return StreamError::kNoPath;  // the motion under way stands
    }
    motion_ = home_motion_;
    start_ = now + lookahead_;
    serial_ = kHomeSerialBit | ++home_serial_;
    pending_count_ = 0;
    goal_ = home_;
    phase_ = phase;
    return StreamError::kOk;
}

StreamError OnlineStreamer::start_return(double now, const MotionCertifier& certifier) {
    if (phase_ != StreamPhase::kHolding) return StreamError::kNotHolding;
    if (!std::isfinite(now)) return StreamError::kBadTime;
    if (motion_.from_table && !motion_.reversed) {
        // Still on the table's trajectory: back along it, the way certified offline.
        motion_.reversed = true;
        start_ = now + lookahead_;
        serial_ = kHomeSerialBit | ++home_serial_;
        goal_ = home_;
        phase_ = StreamPhase::kReturning;
        return StreamError::kOk;
    }
    return start_home_motion(goal_, limits_, now, certifier, StreamPhase::kReturning);
}

StreamError OnlineStreamer::start_recovery(const JointVector& measured, double now, const MotionCertifier& certifier) {
    if (!std::isfinite(now) || !measured.allFinite()) return StreamError::kBadTime;
    // The generator's motion under limits scaled for a time scaling by kRecoverySpeed: every
    // derivative of order k shrinks by kRecoverySpeed^k.
    constexpr double s = SetpointStreamer::kRecoverySpeed;
    JointLimits slow = limits_;
    slow.velocity *= s;
    slow.acceleration *= s * s;
    slow.jerk *= s * s * s;
    return start_home_motion(measured, slow, now, certifier, StreamPhase::kRecovering);
}

Setpoint OnlineStreamer::at(double now) {
    if (!std::isfinite(now)) return last_;
    if (phase_ == StreamPhase::kAtHome) {
        last_ = Setpoint{home_, JointVector::Zero()};
        return last_;
    }
    const double command_time = now + lookahead_;
    int due = 0;
    while (due < pending_count_ && command_time >= pending_[due].start) ++due;
    if (due > 0) {
        const Pending& p = pending_[due - 1];  // the newest due: those before it are over
        motion_ = p.motion;
        start_ = p.start;
        serial_ = p.serial;
        goal_ = motion_.end();
        phase_ = StreamPhase::kExecuting;
        for (int i = due; i < pending_count_; ++i) pending_[i - due] = pending_[i];
        pending_count_ -= due;
    }
    const double t = std::max(command_time - start_, 0.0);
    JointVector q, qd, qdd;
    if (t >= motion_.duration()) {
        last_ = Setpoint{goal_, JointVector::Zero()};
        if (phase_ == StreamPhase::kExecuting) phase_ = StreamPhase::kHolding;
        // Home; unless a re-aim taken on the way waits for its switch time (at rest at home till then).
        if ((phase_ == StreamPhase::kReturning && pending_count_ == 0) || phase_ == StreamPhase::kRecovering)
            phase_ = StreamPhase::kAtHome;
        return last_;
    }
    motion_.sample(t, q, qd, qdd);
    last_ = Setpoint{q, qd};
    return last_;
}

void OnlineStreamer::reset_home() {
    phase_ = StreamPhase::kAtHome;
    pending_count_ = 0;
    goal_ = home_;
    last_ = Setpoint{home_, JointVector::Zero()};
}

}  // namespace parry::execute
