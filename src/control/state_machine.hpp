#pragma once
// parryd's supervisory state machine:
//
//   BOOT ──boot-complete──► IDLE ──ball-tracked──► TRACKING ──intercept-committed──► EXECUTING ◄──┐
//     ▲                      ▲ ▲                      │ track-lost / skip-*           │  ▲  ▲    │ next-ball
//     │                      │ └──────────────────────┘              trajectory-done ▼  │  │  ──┘
//     │                      │                                                      HOLD ─┘  │  next-ball
//     │ fault-cleared        │                               hold-elapsed (no ball   │       │
//     │                      │                                tracked any more)      ▼       │
//     │                      └──────────returned-home─────────────────────────── RETURNING ─┘
//   FAULT ◄── any watchdog or fault condition, from every state (latched)
//
// Several balls in a row (continuous interception): the next ball's first motion starts from the
// motion under way — the aim of the previous ball (EXECUTING, HOLD) or the way home (RETURNING) —
// and is committed like the first (eq. (1) on its budget) as next-ball, to EXECUTING: a new
// intercept. HOLD returns home only when nothing is tracked any more (CycleInputs::hold_for_ball).
//
// step() is called once per control cycle with plain values; it makes at most one transition per
// call and pushes a TransitionRecord for it into a lock-free SPSC ring the logger thread drains.
// A fault latches until clear_fault is requested while no fault condition holds any more; it then
// goes to BOOT, which reaches IDLE again only at home with a valid table and the enable — or,
// away from home (stopped mid-trajectory), first goes home slowly along the last trajectory's
// path (RETURNING, cause recover-home) when the control module could start that motion.
// Before committing a intercept it checks the paper's eq. (1), T_t >= T_d + T_p + T_e; a failing
// check skips the intercept (TRACKING → IDLE, cause kSkipBudget with the slack in the record).
// Pure logic: no allocation, no I/O.
#include <cstdint>

#include "parry/spsc_ring.hpp"
#include "parry/table_query.hpp"

namespace parry::control {

enum class State : std::uint8_t { kBoot, kIdle, kTracking, kExecuting, kHold, kReturning, kFault };
[[nodiscard]] const char* state_name(State state);

enum class Cause : std::uint8_t {
    // normal flow
    kBootComplete,
    kBallTracked,
    kTrackLost,
    kInterceptCommitted,
    kTrajectoryDone,
    kHoldElapsed,
    kReturnedHome,
    kFaultCleared,
    kRecoverHome,  // BOOT away from home: back along the last trajectory's path
    kNextBall,     // EXECUTING / HOLD / RETURNING: a new ball's motion from the one under way
    // skipped intercepts (TRACKING → IDLE)
    kSkipNoTunnel,       // the path flies through no tunnel
    kSkipUnreachable,    // the tunnel has no trajectory in the table
    kSkipNoDeadline,     // a term of eq. (1) is not finite (e.g. the ball never crosses the shield plane)
    kSkipBudget,         // eq. (1) T_t >= T_d + T_p + T_e fails
    kSkipRobotNotReady,  // motors off, RAPID stopped or MCI not running at commit time
    // faults (→ FAULT)
    kEstop,
    kCanEnableLost,
    kTableInvalid,
    kRobotNotReady,  // motors/RAPID/MCI dropped while the robot was being commanded
    kEgmWatchdog,    // no EgmRobot for config.egm_silent_cycles cycles
    kCycleOverrun,
    kSafetyFilter,       // the safety filter clamped a setpoint
    kPerceptionStalled,  // no camera frame for config.perception_timeout while TRACKING
};
[[nodiscard]] const char* cause_name(Cause cause);
[[nodiscard]] constexpr bool is_fault_cause(Cause c) { return c >= Cause::kEstop; }
[[nodiscard]] constexpr bool is_skip_cause(Cause c) { return c >= Cause::kSkipNoTunnel && c < Cause::kEstop; }

struct TransitionRecord {
    State from = State::kBoot;
    State to = State::kBoot;
    Cause cause = Cause::kBootComplete;
    double time = 0.0;    // s, the cycle's `now`
    double detail = 0.0;  // kSkipBudget / kInterceptCommitted / kNextBall: the eq. (1) slack (s); else 0
};

inline constexpr std::size_t kTransitionLogCapacity = 64;
using TransitionLog = SpscRing<TransitionRecord, kTransitionLogCapacity>;

struct RobotStatus {
    bool motors_on = false;
    bool rapid_running = false;
    bool mci_running = false;  // EGM's motion control state is "running"
    [[nodiscard]] bool ready() const { return motors_on && rapid_running && mci_running; }
};

// The paper's eq. (1): time until the ball reaches the shield plane T_t must cover detection T_d,
// processing (fit, query) T_p and execution T_e (the trajectory's block time plus the EGM lag).
struct TimeBudget {
    double T_t = 0.0;
    double T_d = 0.0;
    double T_p = 0.0;
    double T_e = 0.0;
    [[nodiscard]] double slack() const { return T_t - (T_d + T_p + T_e); }
};
enum class BudgetCheck : std::uint8_t { kOk, kNotFinite, kTooLate };
[[nodiscard]] const char* budget_check_name(BudgetCheck check);
[[nodiscard]] BudgetCheck check_time_budget(const TimeBudget& budget);

// Budget of a table answer. `path_time_now`: the ballistic path's time (the clock of
// TableAnswer::ball_at_shield_time) at the moment the trajectory would start; T_t is what is
// left until the ball reaches the shield plane from then. T_d, T_p: s already spent on detection
// and processing of the newest observation; egm_lag: the controller's lag (s).
[[nodiscard]] TimeBudget answer_budget(const TableAnswer& answer, double path_time_now, double T_d, double T_p,
                                       double egm_lag);

// A intercept the perception thread wants executed this cycle.
struct ThrowCommit {
    AnswerStatus status = AnswerStatus::kNoTunnel;
    TimeBudget budget;
};

struct CycleInputs {
    double now = 0.0;  // s, monotonic
    RobotStatus robot;
    bool egm_received = false;   // an EgmRobot arrived this cycle
    bool cycle_overrun = false;  // the previous cycle missed its deadline
    bool table_valid = false;
    bool can_enabled = false;  // enable present and fresh (or no bus, CAN optional); BOOT waits for it
    bool estop = false;
    bool at_home = false;          // measured joints are at home
    bool ball_tracked = false;     // perception holds a ball track
    double last_frame_time = 0.0;  // s, newest camera frame (same clock as now)
    // Non-null: commit this intercept — in TRACKING the first, in EXECUTING / HOLD / RETURNING the
    // next ball's (from the motion under way; a failing eq. (1) leaves the state as it is).
    const ThrowCommit* commit = nullptr;
    bool hold_for_ball = false;     // a ball is tracked whose aim may still come: HOLD waits for it
    bool trajectory_done = false;   // streamer reached the goal (StreamPhase::kHolding)
    bool returned_home = false;     // streamer back home (StreamPhase::kAtHome after returning)
    bool recovery_started = false;  // BOOT away from home: the streamer started the way back
    bool safety_fault = false;      // the safety filter clamped this cycle's setpoint
    bool clear_fault = false;       // operator request (parryctl clear-fault)
};

struct StateMachineConfig {
    int egm_silent_cycles = 3;        // watchdog: this many cycles in a row without EgmRobot
    double perception_timeout = 0.1;  // s without a frame while TRACKING
    double hold_time = 0.5;           // s in HOLD before returning
};

class StateMachine {
public:
    explicit StateMachine(const StateMachineConfig& config = {});

    // One control cycle. Returns true if a transition happened (then last_transition() has it).
    bool step(const CycleInputs& in);

    [[nodiscard]] State state() const { return state_; }
    // Whether the streamer may command motion this cycle: a streaming state (IDLE and TRACKING
    // hold home; EXECUTING, HOLD, RETURNING move), the robot ready (motors on, RAPID running, MCI
    // running) and EGM alive.
    [[nodiscard]] bool motion_permitted() const;
    [[nodiscard]] Cause fault_cause() const { return fault_cause_; }  // valid in FAULT
    // Why the last clear request was refused (the first fault condition still present).
    [[nodiscard]] Cause clear_blocker() const { return clear_blocker_; }
    [[nodiscard]] const TransitionRecord& last_transition() const { return last_; }
    [[nodiscard]] std::uint64_t transition_count() const { return transitions_; }
    [[nodiscard]] std::uint64_t dropped_records() const { return dropped_; }  // ring was full
    [[nodiscard]] int egm_silent() const { return egm_silent_; }
    // The consumer side (logger thread) pops from here; step() is the only producer.
    [[nodiscard]] TransitionLog& log() { return log_; }

private:
    // The first fault condition present in `in` (for the current state), or false.
    [[nodiscard]] bool fault_condition(const CycleInputs& in, Cause& cause) const;
    void transition(State to, Cause cause, double now, double detail = 0.0);
    // EXECUTING / HOLD / RETURNING: the next ball's commit, when it is a trajectory, eq. (1) holds and
    // the robot is ready with EGM alive (anything else leaves the state as it is: the caller skips it).
    bool take_next_ball(const CycleInputs& in);

    StateMachineConfig config_;
    State state_ = State::kBoot;
    Cause fault_cause_ = Cause::kBootComplete;
    Cause clear_blocker_ = Cause::kBootComplete;
    bool egm_armed_ = false;  // an EgmRobot was seen since boot
    int egm_silent_ = 0;
    bool robot_ready_ = false;
    double hold_since_ = 0.0;
    TransitionRecord last_{};
    std::uint64_t transitions_ = 0;
    std::uint64_t dropped_ = 0;
    TransitionLog log_;
};

}  // namespace parry::control
