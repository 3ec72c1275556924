#pragma once
// Continuous interception's setpoints: follows the online trajectory generator's motions
// (include/parry/online_trajectory.hpp) the aim search sends, and switches to a re-aimed one at
// its switch time without a jump: a re-aim starts from the state the motion it replaces has at
// that time, so position, velocity and acceleration carry on.
//
// Times: a motion's start and switch times are on the command clock, now + lookahead, the
// time whose position the setpoint of `now` commands (the lookahead compensates the
// controller's lag, egm.md §2.2). Each motion carries a serial; a re-aim names the serial it
// starts from (its base) and is taken only while that is the newest motion taken and its switch
// time still lies ahead, so the control thread never waits for one and never jumps. Re-aims
// taken wait in order (up to kMaxPending) until their switch times: a re-aim built on one that
// has not switched in yet must find it in place at its own switch.
//
// The way home (after the hold) and the way back after a fault are motions of the same
// generator, at rest at both ends, certified collision-free (motion_certifier.hpp) before they
// start; the recovery runs at kRecoverySpeed of the planned speeds, like the table path's.
// The way home is a motion a re-aim may start from too (the next ball, seen while the arm
// returns): it carries a serial of its own (kHomeSerialBit set, never one the aim search sends),
// published with motion() and motion_start().
// Pure logic: no allocation, no I/O; times in s, joints in rad.
#include <cstdint>

#include "execute/aim_motion.hpp"
#include "execute/motion_certifier.hpp"
#include "execute/setpoint_streamer.hpp"
#include "parry/online_trajectory.hpp"

namespace parry::execute {

enum class ReaimResult : std::uint8_t {
    kTaken = 0,
    kNotExecuting,  // no intercept running, nor the way home after one
    kStale,         // its base is not the newest motion taken
    kLate,          // its switch time has passed on the command clock
    kQueueFull,     // kMaxPending re-aims wait for their switch times already
};
[[nodiscard]] const char* reaim_result_name(ReaimResult result);

class OnlineStreamer {
public:
    static constexpr int kMaxPending = 2;
    static constexpr std::uint32_t kHomeSerialBit = 0x80000000u;  // the serials of the ways home

    // lookahead: s, >= 0. home: where the arm rests between intercepts.
    OnlineStreamer(double lookahead, const JointVector& home, const JointLimits& limits);

    // The first motion of an intercept, from home at rest, starting at `start_time` (command
    // clock); only from kAtHome.
    [[nodiscard]] StreamError start(const AimMotion& motion, double start_time, std::uint32_t serial);
    // A re-aim: `motion` from the state of motion `base` at `switch_time` (command clock); from
    // an aim (kExecuting, kHolding) or the way home after one (kReturning).
    [[nodiscard]] ReaimResult reaim(const AimMotion& motion, double switch_time, std::uint32_t serial,
                                    std::uint32_t base, double now);
    // What reaim() would answer now, without taking it.
    [[nodiscard]] ReaimResult check_reaim(double switch_time, std::uint32_t base, double now) const;
    // From kHolding: home at rest — back along a table trajectory, else a generated motion
    // certified first (kNoPath when it is not).
    [[nodiscard]] StreamError start_return(double now, const MotionCertifier& certifier);
    // After a fault, from the arm at rest at `measured`: home slowly, certified first.
    [[nodiscard]] StreamError start_recovery(const JointVector& measured, double now, const MotionCertifier& certifier);

    // The setpoint for this cycle; switches to a due re-aim and advances the phase (kExecuting
    // -> kHolding at the motion's end, kReturning/kRecovering -> kAtHome).
    [[nodiscard]] Setpoint at(double now);
    void reset_home();

    [[nodiscard]] StreamPhase phase() const { return phase_; }
    [[nodiscard]] std::uint32_t newest_serial() const {
        return pending_count_ > 0 ? pending_[pending_count_ - 1].serial : serial_;
    }
    [[nodiscard]] const JointVector& goal() const { return goal_; }
    // Re-aims taken that have not switched in yet.
    [[nodiscard]] bool reaim_pending() const { return pending_count_ > 0; }
    // The motion being played (serial newest_serial() when nothing is pending) and its start
    // on the command clock.
    [[nodiscard]] const AimMotion& motion() const { return motion_; }
    [[nodiscard]] double motion_start() const { return start_; }
    // Whether the motion being played has brought its plate to its aim by `now` (or is over).
    [[nodiscard]] bool arrived(double now) const {
        return phase_ != StreamPhase::kExecuting || now + lookahead_ >= start_ + motion_.arrival();
    }

private:
    [[nodiscard]] StreamError start_home_motion(const JointVector& from, const JointLimits& limits, double now,
                                                const MotionCertifier& certifier, StreamPhase phase);
    double lookahead_ = 0.0;
    JointVector home_ = JointVector::Zero();
    JointLimits limits_;
    StreamPhase phase_ = StreamPhase::kAtHome;
    AimMotion motion_;
    double start_ = 0.0;
    std::uint32_t serial_ = 0;
    std::uint32_t home_serial_ = 0;  // ways home started (their serials: kHomeSerialBit | this)
    struct Pending {
        AimMotion motion;
        double start = 0.0;
        std::uint32_t serial = 0;
    };
    Pending pending_[kMaxPending];  // in switch-time order
    int pending_count_ = 0;
    AimMotion home_motion_;  // the way home being planned and certified
    JointVector goal_ = JointVector::Zero();
    Setpoint last_{};
};

}  // namespace parry::execute
