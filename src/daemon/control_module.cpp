#include "daemon/control_module.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace parry::daemon {

namespace {
control::StateMachineConfig machine_config(const ControlConfig& c) {
    control::StateMachineConfig m;
    m.egm_silent_cycles = c.watchdog_cycles;
    m.hold_time = c.hold_time;
    m.perception_timeout = c.perception_timeout;
    return m;
}
}  // namespace

ControlModule::ControlModule(const ControlConfig& config, EgmLink& link, const TableView& table, CommitRing& commits,
                             AimRing& aims, const execute::MotionCertifier& certifier, ThrowResultRing& throw_results,
                             Handoffs& handoffs)
    : config_(config),
      link_(link),
      table_(table),
      commits_(commits),
      throw_results_(throw_results),
      handoffs_(handoffs),
      machine_(machine_config(config)),
      streamer_(config.home),
      aims_(aims),
      certifier_(certifier),
      online_(config.lookahead, config.home, config.limits),
      filter_(config.limits) {
    measured_ = config.home;
    (void)filter_.reset(config.home);
}

void ControlModule::push_log(const LogRecord& record) {
    if (!log_.try_push(record)) ++counters_.log_dropped;
}

void ControlModule::push_text(LogKind kind, LogLevel level, control::Cause cause, double now, const char* format,
                              va_list args) {
    LogRecord r;
    r.kind = kind;
    r.level = level;
    r.time = now;
    if (kind == LogKind::kFault) r.payload.fault = {cause};
    std::vsnprintf(r.text, sizeof r.text, format, args);
    push_log(r);
}

void ControlModule::push_fault(control::Cause cause, double now, const char* format, ...) {
    va_list args;
    va_start(args, format);
    push_text(LogKind::kFault, LogLevel::kError, cause, now, format, args);
    va_end(args);
}

void ControlModule::push_note(double now, const char* format, ...) {
    va_list args;
    va_start(args, format);
    push_text(LogKind::kText, LogLevel::kNotice, control::Cause::kBootComplete, now, format, args);
    va_end(args);
}

// When the tunnel's own trajectory cannot beat the ball (eq. (1) fails) or the table has none,
// the fastest neighbouring trajectory that also stops this ball in time, if perception found one
// (TableQuery::fastest_alternative); the choice is logged either way.
void ControlModule::take_alternative_if_needed(double now) {
    const bool own_ok = commit_.status == AnswerStatus::kTrajectory &&
                        control::check_time_budget(throw_commit_.budget) == control::BudgetCheck::kOk;
    if (own_ok || commit_.status == AnswerStatus::kNoTunnel) return;
    const Alternative& alt = commit_.alternative;
    control::TimeBudget budget = throw_commit_.budget;
    budget.T_t = alt.ball_at_shield_time;
    budget.T_e = alt.block_time + config_.egm_lag;
    const bool own = commit_.status == AnswerStatus::kTrajectory;
    char why[40];
    if (own)
        std::snprintf(why, sizeof why, "eq. (1) fails (slack %.3f s)", throw_commit_.budget.slack());
    else
        std::snprintf(why, sizeof why, "no trajectory in the tunnel");
    if (!alt.found || control::check_time_budget(budget) != control::BudgetCheck::kOk) {
        push_note(now, "%s, no alternative stops the ball in time: skip", why);
        return;
    }
    push_note(now, "%s: fastest feasible alternative %u, cells %d/%d, slack %.3f s", why, alt.trajectory_id,
              alt.outer_cell, alt.inner_cell, budget.slack());
    commit_.status = AnswerStatus::kTrajectory;
    commit_.trajectory_id = alt.trajectory_id;
    commit_.outer_cell = alt.outer_cell;
    commit_.inner_cell = alt.inner_cell;
    commit_.ball_at_shield = alt.ball_at_shield_time;
    throw_commit_.status = AnswerStatus::kTrajectory;
    throw_commit_.budget = budget;
    ++counters_.intercepts_by_alternative;
}

void ControlModule::take_aims(double now) {
    using control::State;
    while (aims_.try_pop(incoming_)) {
        const predict::AimUpdate& a = incoming_;
        last_frame_time_ = std::max(last_frame_time_, a.received_at);
        if (a.new_ball) {
            // The next ball, from the motion under way: committed this cycle (step_state_machine).
            const State state = machine_.state();
            const bool busy = state == State::kExecuting || state == State::kHold || state == State::kReturning;
            const execute::ReaimResult r =
                busy ? online_.check_reaim(a.switch_time, a.base, now) : execute::ReaimResult::kNotExecuting;
            if (r == execute::ReaimResult::kTaken) {
                next_aim_ = a;
                next_aim_pending_ = true;
            } else {
                ++counters_.aims_refused;
                push_note(now, "ball %u's aim %u (from %u) refused: %s", a.ball, a.serial, a.base,
                          execute::reaim_result_name(r));
            }
            continue;
        }
        if (a.base == 0) {
            // A first motion must still be able to start on time from home.
            const bool waiting = machine_.state() == State::kIdle || machine_.state() == State::kTracking;
            if (waiting && a.switch_time > now + config_.lookahead) {
                first_aim_ = a;
                first_aim_pending_ = true;
            } else {
                ++counters_.aims_refused;
            }
            continue;
        }
        const execute::ReaimResult r = machine_.state() == State::kExecuting
                                           ? online_.reaim(a.motion, a.switch_time, a.serial, a.base, now)
                                           : execute::ReaimResult::kNotExecuting;
        if (r != execute::ReaimResult::kTaken) {
            ++counters_.aims_refused;
            push_note(now, "re-aim %u (from %u) refused: %s", a.serial, a.base, execute::reaim_result_name(r));
        }
    }
}

// eq. (1) for a ball's first motion: T_t until the ball is at the plate, T_d the detection delay,
// T_p everything since, T_e from now until the plate is in place (the motion starts at its switch
// time on the command clock, which the controller reaches lookahead - egm_lag after sending).
const control::ThrowCommit* ControlModule::aim_commit(const predict::AimUpdate& a, double now) {
    throw_commit_.status = AnswerStatus::kTrajectory;
    throw_commit_.budget.T_t = a.ball_time - a.observed_at;
    throw_commit_.budget.T_d = a.received_at - a.observed_at;
    throw_commit_.budget.T_p = now - a.received_at;
    throw_commit_.budget.T_e = a.switch_time - config_.lookahead + a.motion.arrival() + config_.egm_lag - now;
    commit_ = InterceptCommit{};
    commit_.status = AnswerStatus::kTrajectory;
    commit_.received_at = a.received_at;
    handover_.record(to_ns(now - a.received_at));
    return &throw_commit_;
}

void ControlModule::publish_aim_taken() {
    using control::State;
    const State state = machine_.state();
    // Aims build on the motion under way: an aim (EXECUTING, HOLD) or the way home (RETURNING, not
    // the slow recovery after a fault); at home at rest on none.
    const bool on_motion = state == State::kExecuting || state == State::kHold ||
                           (state == State::kReturning && online_.phase() == execute::StreamPhase::kReturning);
    const std::uint32_t taken = on_motion                                            ? online_.newest_serial()
                                : state == State::kIdle || state == State::kTracking ? 0u
                                                                                     : kNoAimWanted;
    handoffs_.aim_taken.store(taken, std::memory_order_release);
}

void ControlModule::report_throw(can::Outcome outcome, std::uint8_t reason, double margin) {
    can::ThrowResult r;
    r.throw_id = ++throw_id_;
    r.outcome = outcome;
    r.reason = outcome == can::Outcome::kUnreachable ? reason : 0;
    r.tunnel_index = commit_.outer_cell >= 0 && commit_.inner_cell >= 0
                         ? static_cast<std::uint32_t>(
                               tunnel_index(commit_.outer_cell, commit_.inner_cell, table_.dome().inner.cell_count)) &
                               can::kNoTunnelIndex
                         : can::kNoTunnelIndex;
    r.time_margin_ms = std::isfinite(margin) ? can::saturate_margin_ms(std::llround(margin * 1e3)) : std::int16_t{0};
    (void)throw_results_.try_push(r);  // full: the PLC misses a result, never the control cycle
}

void ControlModule::end_intercept(InterceptEnd outcome, control::Cause cause, double now) {
    if (intercept_ == 0) return;
    report_throw(outcome == InterceptEnd::kCompleted ? can::Outcome::kIntercepted : can::Outcome::kAborted, 0,
                 intercept_margin_);
    LogRecord r;
    r.kind = LogKind::kInterceptEnd;
    r.level = outcome == InterceptEnd::kCompleted ? LogLevel::kNotice : LogLevel::kWarning;
    r.time = now;
    r.payload.end = {intercept_, outcome, cause, now - intercept_start_, static_cast<std::uint32_t>(intercept_clamps_)};
    push_log(r);
    if (outcome == InterceptEnd::kCompleted) ++counters_.intercepts_completed;
    intercept_ = 0;
}

void ControlModule::on_transition(const control::TransitionRecord& t) {
    using control::State;
    if (t.to == State::kExecuting) {
        const bool next_ball = t.cause == control::Cause::kNextBall;
        const predict::AimUpdate& aim = next_ball ? next_aim_ : first_aim_;
        const table::TrajectoryRecord* record = config_.continuous ? nullptr : table_.trajectory(commit_.trajectory_id);
        const char* refusal = nullptr;
        if (next_ball) {
            // The previous ball's intercept ends here: completed once its plate was at its aim.
            end_intercept(online_.arrived(t.time) ? InterceptEnd::kCompleted : InterceptEnd::kAborted, t.cause, t.time);
            // Checked this cycle (take_aims), so taken; anything else must not leave EXECUTING on the old motion.
            const execute::ReaimResult r = online_.reaim(aim.motion, aim.switch_time, aim.serial, aim.base, t.time);
            if (r != execute::ReaimResult::kTaken) refusal = execute::reaim_result_name(r);
            next_aim_pending_ = false;
        } else {
            execute::StreamError e = execute::StreamError::kInvalidTrajectory;
            if (config_.continuous) {
                e = online_.start(first_aim_.motion, first_aim_.switch_time, first_aim_.serial);
                first_aim_pending_ = false;
            } else if (record != nullptr) {
                e = streamer_.start(*record, table_.control_points(*record), t.time);
            }
            if (e != execute::StreamError::kOk) refusal = execute::stream_error_name(e);
        }
        ++counters_.intercepts_committed;
        intercept_ = counters_.intercepts_committed;
        intercept_start_ = t.time;
        intercept_clamps_ = 0;
        intercept_margin_ = throw_commit_.budget.slack();
        LogRecord r;
        r.kind = LogKind::kInterceptStart;
        r.level = LogLevel::kNotice;
        r.time = t.time;
        r.payload.start = {intercept_, t.detail, throw_commit_.budget.T_t, throw_commit_.budget.T_e};
        if (config_.continuous) {
            std::snprintf(r.text, sizeof r.text,
                          "trajectory aim-%u (online, ball %u, from %u) starts_in=%.4f T_d %.4f T_p %.4f", aim.serial,
                          aim.ball, aim.base, aim.switch_time - config_.lookahead - t.time, throw_commit_.budget.T_d,
                          throw_commit_.budget.T_p);
        } else {
            std::snprintf(r.text, sizeof r.text, "trajectory %u cells %d/%d T_d %.4f T_p %.4f", commit_.trajectory_id,
                          commit_.outer_cell, commit_.inner_cell, throw_commit_.budget.T_d, throw_commit_.budget.T_p);
        }
        push_log(r);
        if (refusal != nullptr) {
            LogRecord f;
            f.kind = LogKind::kText;
            f.level = LogLevel::kError;
            f.time = t.time;
            std::snprintf(f.text, sizeof f.text, "streamer refused the trajectory: %s", refusal);
            push_log(f);
            motion_refused_ = true;  // trips FAULT (safety-filter) on the next step: nothing moves
        }
    } else if (t.to == State::kReturning && t.cause != control::Cause::kRecoverHome) {
        if (!config_.continuous) {
            (void)streamer_.start_return(t.time);
        } else if (const execute::StreamError e = online_.start_return(t.time, certifier_);
                   e != execute::StreamError::kOk) {
            push_note(t.time, "no certified way home from the aim (%s): the arm stays", execute::stream_error_name(e));
            motion_refused_ = true;  // FAULT on the next step; BOOT then tries the slow recovery
        } else {
            // A ball seen on the way is aimed from it (publish_aim_taken names it after this push).
            home_motion_.serial = online_.newest_serial();
            home_motion_.start_time = online_.motion_start();
            home_motion_.motion = online_.motion();
            if (!handoffs_.home_motions.try_push(home_motion_))
                push_note(t.time, "way home %u not published (ring full): a ball seen on it waits for home",
                          home_motion_.serial);
        }
    } else if (t.to == State::kFault) {
        ++counters_.faults;
        end_intercept(InterceptEnd::kFault, t.cause, t.time);
    } else if (t.to == State::kIdle && t.from == State::kReturning) {
        end_intercept(InterceptEnd::kCompleted, t.cause, t.time);
    } else if (t.to == State::kIdle && t.from == State::kTracking && control::is_skip_cause(t.cause)) {
        ++counters_.intercepts_skipped;
        const double margin = throw_commit_.budget.slack();
        switch (t.cause) {
            case control::Cause::kSkipNoTunnel: report_throw(can::Outcome::kNoTunnel, 0, margin); break;
            case control::Cause::kSkipUnreachable:
                report_throw(can::Outcome::kUnreachable, static_cast<std::uint8_t>(commit_.reason), margin);
                break;
            case control::Cause::kSkipRobotNotReady: report_throw(can::Outcome::kNotEnabled, 0, margin); break;
            default: report_throw(can::Outcome::kTooLate, 0, margin); break;
        }
    } else if (t.to == State::kIdle && t.from == State::kBoot) {
        streamer_.reset_home();  // at home (checked): whatever the streamer held is over
        online_.reset_home();
        recovery_refused_ = false;
    }
}

void ControlModule::Run() {
    const EgmWaitStatus wait = link_.wait_newest(config_.cycle_ms, robot_);
    const bool received = wait == EgmWaitStatus::kMessage;
    // On a lock-step simulator's clock (parryd --sim-clock) a wall-clock wait without an EgmRobot
    // is no cycle: simulated time stood still, and only the simulator's cycles may step parryd.
    if (!received && on_sim_clock()) return;
    const double now = monotonic_now();
    const double wall_start = wall_monotonic_now();  // latency and work are wall time on either clock
    ++counters_.cycles;
    if (received) {
        read_robot(now);
    } else {
        ++counters_.egm_timeouts;
    }
    take_prediction(now);
    step_state_machine(now, received);
    safety_fault_ = false;
    if (received) reply(now, wall_start);
    account_work(received, wall_start);
    publish();
}

void ControlModule::read_robot(double now) {
    if (robot_.has_feedback && robot_.feedback.has_joints) {
        if (egm_joints_to_radians(robot_.feedback.joints, measured_)) {
            have_feedback_ = true;
            for (int j = 0; j < kJointCount; ++j)
                handoffs_.feedback_joints[j].store(measured_[j], std::memory_order_relaxed);
            handoffs_.feedback_time.store(now, std::memory_order_relaxed);
        }
    }
    status_.motors_on = robot_.has_motor_state && robot_.motor_state == EgmMotorState::kOn;
    status_.mci_running = robot_.has_mci_state && robot_.mci_state == EgmMciState::kRunning;
    status_.rapid_running = robot_.has_rapid_exec_state && robot_.rapid_exec_state == EgmRapidExecState::kRunning;
    if (last_receive_ > 0.0) egm_interval_.record(to_ns(now - last_receive_));
    last_receive_ = now;
}

// The perception hand-off: one prediction at a time (continuous mode: every aim sent).
void ControlModule::take_prediction(double now) {
    if (config_.continuous) {
        take_aims(now);
    } else if (!pending_) {
        if (commits_.try_pop(commit_)) {
            pending_ = true;
            last_frame_time_ = commit_.received_at;
        }
    }
}

control::CycleInputs ControlModule::cycle_inputs(double now, bool received) {
    using control::State;
    control::CycleInputs in;
    in.now = now;
    in.robot = status_;
    in.egm_received = received;
    in.cycle_overrun = overran_;
    if (overran_) {
        push_fault(control::Cause::kCycleOverrun, now, "control cycle overrun: %.3f ms of work, budget %.3f ms",
                   overrun_work_ * 1e3, config_.cycle_budget * 1e3);
        overran_ = false;
    }
    in.table_valid = table_.is_open() && handoffs_.table_valid.load(std::memory_order_acquire);
    // Without a bus (optional CAN, absent) the enable is taken as present; with one, only a fresh
    // PARRY_COMMAND with Enable set and EStop clear enables, judged on this thread's clock.
    const CanInputs& can = handoffs_.can;
    if (can.open.load(std::memory_order_acquire)) {
        const double command_time = can.command_time.load(std::memory_order_acquire);
        const bool fresh = command_time >= 0.0 && now - command_time <= config_.can_enable_timeout;
        in.estop = can.estop.load(std::memory_order_acquire);
        in.can_enabled = fresh && can.enable.load(std::memory_order_acquire) && !in.estop;
    } else {
        in.estop = false;
        in.can_enabled = true;
    }
    in.at_home = have_feedback_ && ((measured_ - config_.home).cwiseAbs().maxCoeff() <= config_.home_tolerance);
    // Perception's liveness: its newest frame, and whether it holds a track not yet committed.
    const double frame_time = handoffs_.perception_frame_time.load(std::memory_order_acquire);
    if (frame_time > last_frame_time_) last_frame_time_ = frame_time;
    const bool tracked = handoffs_.ball_tracked.load(std::memory_order_acquire);
    in.ball_tracked = pending_ || first_aim_pending_ || next_aim_pending_ || tracked;
    in.hold_for_ball = config_.continuous && in.ball_tracked;
    in.last_frame_time = last_frame_time_;
    in.safety_fault = safety_fault_ || motion_refused_;
    motion_refused_ = false;
    const execute::StreamPhase phase = config_.continuous ? online_.phase() : streamer_.phase();
    // Continuous: the intercept goes on, ready for re-aims (and the next ball), while a ball is
    // tracked or a re-aim waits for its switch time.
    in.trajectory_done = phase == execute::StreamPhase::kHolding &&
                         !(config_.continuous && (tracked || online_.reaim_pending() || next_aim_pending_));
    in.returned_home = machine_.state() == State::kReturning && phase == execute::StreamPhase::kAtHome;
    if (machine_.state() == State::kBoot && have_feedback_ && !in.at_home && status_.ready() && received) {
        const execute::StreamError e = config_.continuous ? online_.start_recovery(measured_, now, certifier_)
                                                          : streamer_.start_recovery(measured_, now);
        in.recovery_started = e == execute::StreamError::kOk;
        // The filter's last setpoint may still be the motion before the fault: the cycle that
        // cleared it may have had no EgmRobot to hold the arm with (and reset the filter). The
        // recovery starts where the arm stands, at rest.
        if (in.recovery_started) (void)filter_.reset(measured_);
        if (!in.recovery_started && !recovery_refused_) {
            recovery_refused_ = true;
            push_note(now, "away from home and no way back along the last trajectory (%s): jog the arm home",
                      execute::stream_error_name(e));
        }
    }
    return in;
}

// The commit the state machine is offered this cycle, if any: continuous mode's first aim, or
// the table's prediction with its eq. (1) budget.
const control::ThrowCommit* ControlModule::offered_commit(double now) {
    using control::State;
    if (first_aim_pending_ && !(first_aim_.switch_time > now + config_.lookahead)) {
        first_aim_pending_ = false;  // its start has passed: perception sends the next from home again
        ++counters_.aims_refused;
    }
    if (first_aim_pending_ && machine_.state() == State::kTracking) return aim_commit(first_aim_, now);
    if (next_aim_pending_) return aim_commit(next_aim_, now);  // take_aims checked the state
    if (!pending_ || machine_.state() != State::kTracking) return nullptr;
    throw_commit_.status = commit_.status;
    // eq. (1) from the observation: T_t until the ball is at the shield plane, T_d the
    // detection delay, T_p everything since (query + hand-over), T_e block time + EGM lag.
    const table::TrajectoryRecord* record =
        commit_.status == AnswerStatus::kTrajectory ? table_.trajectory(commit_.trajectory_id) : nullptr;
    throw_commit_.budget.T_t = commit_.ball_at_shield;
    throw_commit_.budget.T_d = commit_.T_d;
    throw_commit_.budget.T_p = now - commit_.received_at;
    throw_commit_.budget.T_e = record != nullptr ? record->block_time + config_.egm_lag : std::nan("");
    take_alternative_if_needed(now);
    handover_.record(to_ns(now - commit_.received_at));
    return &throw_commit_;
}

// The next ball's commit that the state machine did not take (its transition takes it): the ball
// is skipped, one result of its own; after a fault, its intercept never was.
void ControlModule::skip_next_ball(double now, bool offered) {
    next_aim_pending_ = false;
    if (!offered || machine_.state() == control::State::kFault) return;
    ++counters_.intercepts_skipped;
    const bool late = control::check_time_budget(throw_commit_.budget) != control::BudgetCheck::kOk;
    report_throw(late ? can::Outcome::kTooLate : can::Outcome::kNotEnabled, 0, throw_commit_.budget.slack());
    push_note(now, "ball %u skipped: %s (slack %.3f s)", next_aim_.ball, late ? "eq. (1) fails" : "robot not ready",
              throw_commit_.budget.slack());
}

void ControlModule::step_state_machine(double now, bool received) {
    using control::State;
    control::CycleInputs in = cycle_inputs(now, received);
    const std::uint32_t clear_request = handoffs_.clear_request.load(std::memory_order_acquire);
    const bool clearing = clear_request != clear_seen_;
    in.clear_fault = clearing;
    in.commit = offered_commit(now);
    const State before = machine_.state();
    const bool next_offered = next_aim_pending_ && in.commit != nullptr;
    if (machine_.step(in)) {
        if (in.commit != nullptr && before == State::kTracking) pending_ = first_aim_pending_ = false;
        on_transition(machine_.last_transition());
    } else if (in.commit != nullptr && !next_offered) {
        pending_ = first_aim_pending_ = false;  // not taken (cannot happen: TRACKING with a commit always moves)
    }
    if (next_aim_pending_) skip_next_ball(now, next_offered);
    if (machine_.state() != State::kIdle && machine_.state() != State::kTracking) pending_ = first_aim_pending_ = false;
    if (config_.continuous) publish_aim_taken();
    if (clearing) {
        clear_seen_ = clear_request;
        ctl::Result result = ctl::Result::kOk;
        if (before != State::kFault)
            result = ctl::Result::kNotInFault;
        else if (machine_.state() == State::kFault)
            result = ctl::Result::kClearRefused;
        handoffs_.clear_blocker.store(static_cast<std::uint8_t>(machine_.clear_blocker()), std::memory_order_relaxed);
        handoffs_.clear_result.store(static_cast<std::uint32_t>(result), std::memory_order_relaxed);
        handoffs_.clear_ack.store(clear_request, std::memory_order_release);
    }
}

// The setpoint of this cycle: the motion through the safety filter, the last one sent at rest
// in FAULT, else the measured position held.
execute::Setpoint ControlModule::cycle_setpoint(double now, bool& clamped) {
    using control::State;
    execute::Setpoint out;
    clamped = false;
    if (machine_.motion_permitted()) {
        const execute::Setpoint wanted = config_.continuous ? online_.at(now) : streamer_.at(now);
        // The robot applies one setpoint per controller cycle: a reply that arrives early
        // (jitter after a late one) still takes effect a whole cycle after the previous one.
        const double cycle = 0.001 * config_.cycle_ms;
        double dt = now - last_reply_;
        dt = dt > 0.0 && dt < 0.1 ? std::max(dt, cycle) : cycle;
        const execute::SafetyFault fault = filter_.filter(wanted, now, dt, out);
        if (!fault.ok()) {
            clamped = true;
            safety_fault_ = true;
            ++counters_.safety_clamps;
            ++intercept_clamps_;
            push_fault(control::Cause::kSafetyFilter, now, "safety filter clamped: %s joint %d",
                       execute::safety_rule_name(fault.rule), fault.joint + 1);
        }
    } else if (machine_.state() == State::kFault) {
        // Latched: the last position sent, at rest. Not the measured one: a fault may come
        // from the link itself, and a damaged datagram's joints must never become a command.
        out.position = filter_.previous().position;
        out.velocity.setZero();
    } else {
        // Not moving: hold where the robot is (home before any feedback).
        out.position = measured_;
        out.velocity.setZero();
        if (filter_.reset(measured_) != execute::SafetyInit::kOk) out = filter_.previous();
    }
    return out;
}

// Exactly one EgmSensor for the EgmRobot received (degrees, deg/s at the EGM boundary), timed,
// and the setpoint kept for the flight record.
void ControlModule::reply(double now, double wall_start) {
    bool clamped = false;
    const execute::Setpoint out = cycle_setpoint(now, clamped);
    sensor_ = EgmSensor{};
    sensor_.has_header = true;
    sensor_.header.has_seqno = true;
    sensor_.header.seqno = ++sensor_seqno_;
    sensor_.header.has_tm = true;
    sensor_.header.tm = static_cast<std::uint32_t>((now - handoffs_.start_time) * 1000.0);
    sensor_.header.has_mtype = true;
    sensor_.header.mtype = EgmMessageType::kCorrection;
    sensor_.has_planned = true;
    sensor_.planned.has_joints = true;
    sensor_.planned.joints = egm_joints_to_degrees(out.position);
    sensor_.has_speed_ref = true;
    sensor_.speed_ref.has_joints = true;
    sensor_.speed_ref.joints = egm_joints_to_degrees(out.velocity);
    (void)link_.reply(sensor_);
    const double sent = wall_monotonic_now();
    egm_latency_.record(to_ns(sent - wall_start));
    const auto latency_us = static_cast<std::uint32_t>(std::min(1e9, (sent - wall_start) * 1e6));
    std::uint32_t peak = handoffs_.latency_peak_us.load(std::memory_order_relaxed);
    while (latency_us > peak &&
           !handoffs_.latency_peak_us.compare_exchange_weak(peak, latency_us, std::memory_order_relaxed)) {
    }
    last_reply_ = now;
    if (intercept_ != 0) {
        SetpointSample s;
        s.intercept = intercept_;
        s.time = now;
        s.clamped = clamped;
        for (int j = 0; j < kJointCount; ++j) {
            s.position[j] = out.position[j];
            s.velocity[j] = out.velocity[j];
            s.measured[j] = measured_[j];
        }
        (void)samples_.try_push(s);
    }
}

void ControlModule::account_work(bool received, double wall_start) {
    const double work = wall_monotonic_now() - wall_start;
    cycle_work_.record(to_ns(work));
    // On the sim clock the simulator waits for every reply: wall-clock work cannot make parryd late
    // in simulated time, and the check would only make a lock-step run depend on the host's load.
    if (received && work > config_.cycle_budget && !on_sim_clock()) {
        overran_ = true;
        overrun_work_ = work;
        ++counters_.cycle_overruns;
    }
}

void ControlModule::publish() {
    const auto r = std::memory_order_relaxed;
    handoffs_.state.store(static_cast<std::uint8_t>(machine_.state()), r);
    handoffs_.fault_cause.store(static_cast<std::uint8_t>(machine_.fault_cause()), r);
    handoffs_.stream_phase.store(static_cast<std::uint8_t>(config_.continuous ? online_.phase() : streamer_.phase()), r);
    ctl::ControlCounters published = counters_;
    published.transitions = machine_.transition_count();
    published.log_dropped += machine_.dropped_records();
    counters_board_.publish(published);
    egm_board_.publish(link_.counters());
}

}  // namespace parry::daemon
