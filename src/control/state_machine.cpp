#include "control/state_machine.hpp"

#include <cmath>

namespace parry::control {

const char* state_name(State state) {
    switch (state) {
        case State::kBoot: return "BOOT";
        case State::kIdle: return "IDLE";
        case State::kTracking: return "TRACKING";
        case State::kExecuting: return "EXECUTING";
        case State::kHold: return "HOLD";
        case State::kReturning: return "RETURNING";
        case State::kFault: return "FAULT";
    }
    return "UNKNOWN";
}

const char* cause_name(Cause cause) {
    switch (cause) {
        case Cause::kBootComplete: return "boot-complete";
        case Cause::kBallTracked: return "ball-tracked";
        case Cause::kTrackLost: return "track-lost";
        case Cause::kInterceptCommitted: return "intercept-committed";
        case Cause::kTrajectoryDone: return "trajectory-done";
        case Cause::kHoldElapsed: return "hold-elapsed";
        case Cause::kReturnedHome: return "returned-home";
        case Cause::kFaultCleared: return "fault-cleared";
        case Cause::kRecoverHome: return "recover-home";
        case Cause::kNextBall: return "next-ball";
        case Cause::kSkipNoTunnel: return "skip-no-tunnel";
        case Cause::kSkipUnreachable: return "skip-unreachable";
        case Cause::kSkipNoDeadline: return "skip-no-deadline";
        case Cause::kSkipBudget: return "skip-budget";
        case Cause::kSkipRobotNotReady: return "skip-robot-not-ready";
        case Cause::kEstop: return "estop";
        case Cause::kCanEnableLost: return "can-enable-lost";
        case Cause::kTableInvalid: return "table-invalid";
        case Cause::kRobotNotReady: return "robot-not-ready";
        case Cause::kEgmWatchdog: return "egm-watchdog";
        case Cause::kCycleOverrun: return "cycle-overrun";
        case Cause::kSafetyFilter: return "safety-filter";
        case Cause::kPerceptionStalled: return "perception-stalled";
    }
    return "unknown";
}

const char* budget_check_name(BudgetCheck check) {
    switch (check) {
        case BudgetCheck::kOk: return "ok";
        case BudgetCheck::kNotFinite: return "not-finite";
        case BudgetCheck::kTooLate: return "too-late";
    }
    return "unknown";
}

BudgetCheck check_time_budget(const TimeBudget& b) {
    if (!std::isfinite(b.T_t) || !std::isfinite(b.T_d) || !std::isfinite(b.T_p) || !std::isfinite(b.T_e))
        return BudgetCheck::kNotFinite;
    return b.T_t >= b.T_d + b.T_p + b.T_e ? BudgetCheck::kOk : BudgetCheck::kTooLate;
}

TimeBudget answer_budget(const TableAnswer& answer, double path_time_now, double T_d, double T_p, double egm_lag) {
    TimeBudget b;
    const double nan = std::nan("");
    b.T_t = answer.status == AnswerStatus::kTrajectory ? answer.ball_at_shield_time - path_time_now : nan;
    b.T_d = T_d;
    b.T_p = T_p;
    b.T_e = answer.trajectory != nullptr ? answer.trajectory->block_time + egm_lag : nan;
    return b;
}

StateMachine::StateMachine(const StateMachineConfig& config) : config_(config) {
    if (config_.egm_silent_cycles < 1) config_.egm_silent_cycles = 1;
}

bool StateMachine::motion_permitted() const {
    // IDLE and TRACKING hold home (the arm is there, or still settling after a return: holding
    // the measured position there would leave it stopped short of home); BOOT and FAULT hold
    // wherever the arm is.
    const bool moving = state_ == State::kExecuting || state_ == State::kHold || state_ == State::kReturning ||
                        state_ == State::kIdle || state_ == State::kTracking;
    const bool egm_alive = egm_armed_ && egm_silent_ < config_.egm_silent_cycles;
    return moving && robot_ready_ && egm_alive;
}

bool StateMachine::fault_condition(const CycleInputs& in, Cause& cause) const {
    const bool moving = state_ == State::kExecuting || state_ == State::kHold || state_ == State::kReturning;
    const bool in_fault = state_ == State::kFault;
    auto was = [&](Cause c) { return in_fault && fault_cause_ == c; };
    if (in.estop) {
        cause = Cause::kEstop;
        return true;
    }
    // Before the first enable (BOOT) its absence only keeps parryd in BOOT; once running, losing it is a fault.
    if (!in.can_enabled && (state_ != State::kBoot || was(Cause::kCanEnableLost))) {
        cause = Cause::kCanEnableLost;
        return true;
    }
    if (!in.table_valid) {
        cause = Cause::kTableInvalid;
        return true;
    }
    if ((moving || was(Cause::kRobotNotReady)) && !in.robot.ready()) {
        cause = Cause::kRobotNotReady;
        return true;
    }
    if (egm_armed_ && egm_silent_ >= config_.egm_silent_cycles) {
        cause = Cause::kEgmWatchdog;
        return true;
    }
    if (in.cycle_overrun) {
        cause = Cause::kCycleOverrun;
        return true;
    }
    if (in.safety_fault) {
        cause = Cause::kSafetyFilter;
        return true;
    }
    if ((state_ == State::kTracking || was(Cause::kPerceptionStalled)) &&
        !(in.now - in.last_frame_time <= config_.perception_timeout)) {
        cause = Cause::kPerceptionStalled;
        return true;
    }
    return false;
}

void StateMachine::transition(State to, Cause cause, double now, double detail) {
    last_ = TransitionRecord{state_, to, cause, now, detail};
    state_ = to;
    ++transitions_;
    if (!log_.try_push(last_)) ++dropped_;
}

bool StateMachine::take_next_ball(const CycleInputs& in) {
    const ThrowCommit* c = in.commit;
    if (c == nullptr || c->status != AnswerStatus::kTrajectory || check_time_budget(c->budget) != BudgetCheck::kOk ||
        !in.robot.ready() || !(egm_armed_ && egm_silent_ < config_.egm_silent_cycles)) {
        return false;
    }
    transition(State::kExecuting, Cause::kNextBall, in.now, c->budget.slack());
    return true;
}

bool StateMachine::step(const CycleInputs& in) {
    if (in.egm_received) {
        egm_armed_ = true;
        egm_silent_ = 0;
    } else if (egm_silent_ < config_.egm_silent_cycles) {
        ++egm_silent_;
    }
    robot_ready_ = in.robot.ready();

    Cause cause = Cause::kBootComplete;
    if (state_ == State::kFault) {
        if (!in.clear_fault) return false;
        if (fault_condition(in, cause)) {
            clear_blocker_ = cause;
            return false;
        }
        transition(State::kBoot, Cause::kFaultCleared, in.now);
        return true;
    }
    if (fault_condition(in, cause)) {
        fault_cause_ = cause;
        transition(State::kFault, cause, in.now);
        return true;
    }

    switch (state_) {
        case State::kBoot:
            if (!in.table_valid || !in.can_enabled) return false;
            if (in.at_home) {
                transition(State::kIdle, Cause::kBootComplete, in.now);
                return true;
            }
            if (in.recovery_started && in.robot.ready() && egm_armed_ && egm_silent_ < config_.egm_silent_cycles) {
                transition(State::kReturning, Cause::kRecoverHome, in.now);
                return true;
            }
            return false;
        case State::kIdle:
            if (in.ball_tracked) {
                transition(State::kTracking, Cause::kBallTracked, in.now);
                return true;
            }
            return false;
        case State::kTracking: {
            if (in.commit != nullptr) {
                const ThrowCommit& c = *in.commit;
                if (c.status == AnswerStatus::kNoTunnel) {
                    transition(State::kIdle, Cause::kSkipNoTunnel, in.now);
                } else if (c.status != AnswerStatus::kTrajectory) {
                    transition(State::kIdle, Cause::kSkipUnreachable, in.now);
                } else {
                    const BudgetCheck check = check_time_budget(c.budget);
                    if (check == BudgetCheck::kNotFinite) {
                        transition(State::kIdle, Cause::kSkipNoDeadline, in.now);
                    } else if (check == BudgetCheck::kTooLate) {
                        transition(State::kIdle, Cause::kSkipBudget, in.now, c.budget.slack());
                    } else if (!in.robot.ready() || !(egm_armed_ && egm_silent_ < config_.egm_silent_cycles)) {
                        transition(State::kIdle, Cause::kSkipRobotNotReady, in.now);
                    } else {
                        transition(State::kExecuting, Cause::kInterceptCommitted, in.now, c.budget.slack());
                    }
                }
                return true;
            }
            if (!in.ball_tracked) {
                transition(State::kIdle, Cause::kTrackLost, in.now);
                return true;
            }
            return false;
        }
        case State::kExecuting:
            if (take_next_ball(in)) return true;
            if (in.trajectory_done) {
                hold_since_ = in.now;
                transition(State::kHold, Cause::kTrajectoryDone, in.now);
                return true;
            }
            return false;
        case State::kHold:
            if (take_next_ball(in)) return true;
            if (in.now - hold_since_ >= config_.hold_time && !in.hold_for_ball) {
                transition(State::kReturning, Cause::kHoldElapsed, in.now);
                return true;
            }
            return false;
        case State::kReturning:
            if (take_next_ball(in)) return true;
            if (in.returned_home) {
                transition(State::kIdle, Cause::kReturnedHome, in.now);
                return true;
            }
            return false;
        case State::kFault: return false;
    }
    return false;
}

}  // namespace parry::control
