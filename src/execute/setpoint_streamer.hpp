#pragma once
// Turns one table trajectory into the per-cycle EGM setpoints.
//
// start() copies the trajectory's control points into the streamer (fixed capacity), so the
// table slot it came from may be remapped while the intercept runs. Each cycle at(now) gives
//   position = q(now - start), velocity = q'(now - start)
// (the velocity is the EGM speed feed-forward), clamped to [0, T]. No lookahead: a trajectory
// started at the commit cannot lead the controller's lag without skipping its own beginning,
// which would step the acceleration from zero; eq. (1) charges that lag (T_e = block time + EGM
// lag) instead. Once the time reaches T the streamer holds the goal with zero velocity. start_return(now) then plays
// the same path backwards, q(T - t): the reversed curve of a rest-to-rest trajectory is rest-to-rest, and |q^(k)| is
// unchanged for every k, so it stays within the limits the forward trajectory was planned for. Then it is at home.
//
// After a fault the arm stands wherever the controller stopped it: somewhere on the trajectory
// it was following (or just off it). start_recovery() finds the nearest point q(s*) of that path
// and goes home along it — the one motion known to be collision-free — slowly: the path is
// played from s* back to 0 with a quintic time scaling σ(t) (at rest at both ends) whose peak
// rate |σ'| is kRecoverySpeed, so every joint moves at most at that fraction of its planned
// peak speed. The arm's small offset from that path point fades out along the same scaling,
// so the first setpoint is where the arm stands. With no path to follow (the command was home
// already, the arm still settling there), an arm within kOffPathTolerance of home is brought
// there the same way, in kRecoveryMinTime.
//
// Pure logic: no allocation, no I/O; times in s, joints in rad.
#include <cstdint>

#include "parry/bspline.hpp"
#include "parry/joints.hpp"
#include "parry/table_format.hpp"

namespace parry::execute {

struct Setpoint {
    JointVector position = JointVector::Zero();  // rad
    JointVector velocity = JointVector::Zero();  // rad/s, feed-forward
};

enum class StreamPhase : std::uint8_t {
    kAtHome = 0,      // no intercept running: holds home, zero velocity
    kExecuting = 1,   // following the trajectory
    kHolding = 2,     // trajectory done: holds the goal
    kReturning = 3,   // going home along the reversed trajectory
    kRecovering = 4,  // after a fault: going home slowly along the last trajectory's path
};
[[nodiscard]] const char* stream_phase_name(StreamPhase phase);

enum class StreamError : std::uint8_t {
    kOk = 0,
    kInvalidTrajectory,  // degree/count/duration outside what BsplineView accepts
    kNotFinite,          // a control point or the start time is not finite
    kNotFromHome,        // the first control point is not home (within kHomeTolerance)
    kBusy,               // start() while a intercept is running (phase is not kAtHome)
    kNotHolding,         // start_return() while not holding the goal
    kBadTime,            // now is not finite
    kNoPath,             // start_recovery() without a trajectory to recover along, away from home
    kOffPath,            // start_recovery() from a configuration too far from that trajectory's path
};
[[nodiscard]] const char* stream_error_name(StreamError error);

class SetpointStreamer {
public:
    static constexpr double kHomeTolerance = 1e-6;     // rad, per joint
    static constexpr double kRecoverySpeed = 0.25;     // peak |σ'|: a quarter of the planned speeds
    static constexpr double kRecoveryMinTime = 0.5;    // s, however short the way back
    static constexpr double kOffPathTolerance = 0.02;  // rad, per joint, from the nearest path point

    // home: where every trajectory starts.
    explicit SetpointStreamer(const JointVector& home);

    // Starts `spline` (copied) at `start_time`; only from kAtHome.
    [[nodiscard]] StreamError start(const BsplineView& spline, double start_time);
    // Same from a table record and its control points (TableAnswer::trajectory / control_points).
    [[nodiscard]] StreamError start(const table::TrajectoryRecord& record, const table::ControlPoint* points,
                                    double start_time);
    // Starts going home along the reversed path; only from kHolding.
    [[nodiscard]] StreamError start_return(double now);

    // The setpoint for this cycle; advances the phase (kExecuting → kHolding, kReturning → kAtHome)
    // when the time passes the trajectory's end. A non-finite `now` holds the last setpoint.
    [[nodiscard]] Setpoint at(double now);

    // After a fault, from `measured` (any phase but kAtHome): home along the last trajectory's
    // path, from its point nearest `measured`. The first setpoint is that point.
    [[nodiscard]] StreamError start_recovery(const JointVector& measured, double now);

    // Abandons any intercept and declares the robot at home (it is: the caller checked).
    void reset_home();

    [[nodiscard]] StreamPhase phase() const { return phase_; }
    [[nodiscard]] double duration() const { return duration_; }
    [[nodiscard]] const JointVector& home() const { return home_; }
    [[nodiscard]] JointVector goal() const;
    // The stored copy (valid once started); points into this object.
    [[nodiscard]] BsplineView trajectory() const { return BsplineView{degree_, count_, points_, duration_}; }

private:
    [[nodiscard]] StreamError check_and_begin(double start_time);
    JointVector home_ = JointVector::Zero();
    StreamPhase phase_ = StreamPhase::kAtHome;
    int degree_ = 0;
    int count_ = 0;
    double duration_ = 0.0;
    double start_time_ = 0.0;
    double return_time_ = 0.0;
    bool recovery_along_path_ = false;                   // false: from next to home, no path (home by the command)
    double recovery_from_ = 0.0;                         // s*, the path time recovery starts at
    double recovery_duration_ = 0.0;                     // s
    JointVector recovery_offset_ = JointVector::Zero();  // measured - q(s*), faded out
    Setpoint last_{};
    double points_[kMaxSplineControlPoints][kJointCount] = {};
};

}  // namespace parry::execute
