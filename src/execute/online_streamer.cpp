#include "execute/online_streamer.hpp"

#include <cmath>

namespace parry::execute {

const char* reaim_result_name(ReaimResult result) {
    switch (result) {
        case ReaimResult::kTaken: return "taken";
        case ReaimResult::kNotExecuting: return "not-executing";
        case ReaimResult::kStale: return "stale";
        case ReaimResult::kLate: return "late";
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
    has_pending_ = false;
    goal_ = motion.end();
    phase_ = StreamPhase::kExecuting;
    return StreamError::kOk;
}

ReaimResult OnlineStreamer::reaim(const AimMotion& motion, double switch_time, std::uint32_t serial,
                                  std::uint32_t base, double now) {
    if (phase_ != StreamPhase::kExecuting && phase_ != StreamPhase::kHolding) return ReaimResult::kNotExecuting;
    if (base != newest_serial()) return ReaimResult::kStale;
    if (!(switch_time > now + lookahead_)) return ReaimResult::kLate;
    pending_ = motion;
    pending_start_ = switch_time;
    pending_serial_ = serial;
    has_pending_ = true;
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
    has_pending_ = false;
    goal_ = home_;
    phase_ = phase;
    return StreamError::kOk;
}

StreamError OnlineStreamer::start_return(double now, const MotionCertifier& certifier) {
    if (phase_ != StreamPhase::kHolding) return StreamError::kNotHolding;
    if (!std::isfinite(now)) return StreamError::kBadTime;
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
    if (has_pending_ && command_time >= pending_start_) {
        motion_ = pending_;
        start_ = pending_start_;
        serial_ = pending_serial_;
        has_pending_ = false;
        goal_ = motion_.end();
        phase_ = StreamPhase::kExecuting;
    }
    const double t = std::max(command_time - start_, 0.0);
    JointVector q, qd, qdd;
    if (t >= motion_.duration()) {
        last_ = Setpoint{goal_, JointVector::Zero()};
        if (phase_ == StreamPhase::kExecuting) phase_ = StreamPhase::kHolding;
        if (phase_ == StreamPhase::kReturning || phase_ == StreamPhase::kRecovering) phase_ = StreamPhase::kAtHome;
        return last_;
    }
    motion_.sample(t, q, qd, qdd);
    last_ = Setpoint{q, qd};
    return last_;
}

void OnlineStreamer::reset_home() {
    phase_ = StreamPhase::kAtHome;
    has_pending_ = false;
    goal_ = home_;
    last_ = Setpoint{home_, JointVector::Zero()};
}

}  // namespace parry::execute
