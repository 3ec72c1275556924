#pragma once
// The control module (PX4 style: one class, its counters, and Run() = one whole cycle), owned
// by the real-time control thread. Each Run():
//   1. waits for the newest EgmRobot (EgmLink::wait_newest, the one wait that paces the loop;
//      a timeout is a silent cycle and feeds the EGM watchdog);
//   2. takes a prediction from the perception hand-off ring, if one is there;
//   3. steps the StateMachine (robot status from EgmRobot, EGM silence, the intercept commit
//      with its eq. (1) budget — or the fastest feasible alternative when the tunnel's own
//      trajectory fails it —, CAN enable/e-stop, cycle overrun, table validity, perception
//      liveness, the clear-fault request of parryctl or the PLC);
//   4. in EXECUTING / HOLD / RETURNING with motion permitted, takes the SetpointStreamer's
//      setpoint; in FAULT it repeats the last position sent, at rest; otherwise it holds the
//      measured position (home before any feedback); every
//      setpoint goes through the SafetyFilter (a clamp raises a fault on the next step);
//   5. replies exactly once to the message it received (degrees, deg/s at the EGM boundary).
// In continuous mode (ControlConfig::continuous) the motions come from the perception thread's
// AimRing instead of the table: the first one is the commit (eq. (1) from its own timing), the
// re-aims switch in at their switch times (OnlineStreamer), the intercept ends once the motion is
// done and the ball is no longer tracked, and the way home and the recovery after a fault are
// certified motions of the same generator. Several balls: a new ball's first motion starts from
// the motion under way (an aim in EXECUTING / HOLD, the way home in RETURNING, which is published
// to the perception thread for that); it is committed like the first (next-ball) and ends the
// previous ball's intercept: one intercept, one ThrowResult per ball. The arm holds while a ball
// is tracked and goes home only when none is.
// No allocation, no file I/O: log records and setpoint samples go to SPSC rings.
#include <cstdarg>
#include <cstdint>

#include "control/state_machine.hpp"
#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "egm/egm_link.hpp"
#include "execute/motion_certifier.hpp"
#include "execute/online_streamer.hpp"
#include "execute/safety_filter.hpp"
#include "execute/setpoint_streamer.hpp"
#include "parry/cell_config.hpp"
#include "parry/table_loader.hpp"

namespace parry::daemon {

struct ControlConfig {
    JointVector home = JointVector::Zero();
    JointLimits limits;
    double lookahead = 0.020;         // s, [egm] lookahead
    double egm_lag = 0.020;           // s, part of T_e in eq. (1)
    int watchdog_cycles = 5;          // [egm] watchdog_cycles
    int cycle_ms = 4;                 // EGM period: the wait's timeout (one silent cycle)
    double hold_time = 0.5;           // s in HOLD
    double home_tolerance = 1e-3;     // rad per joint for "at home"
    double cycle_budget = 0.002;      // s, [realtime] cycle_budget: more work than this is an overrun
    double perception_timeout = 0.1;  // s, [realtime] perception_timeout
    double can_enable_timeout = 0.1;  // s, [can] enable_timeout
    bool continuous = false;          // [perception] mode = "continuous"
};

class ControlModule {
public:
    ControlModule(const ControlConfig& config, EgmLink& link, const TableView& table, CommitRing& commits,
                  AimRing& aims, const execute::MotionCertifier& certifier, ThrowResultRing& throw_results,
                  Handoffs& handoffs);

    // One control cycle.
    void Run();

    [[nodiscard]] control::StateMachine& state_machine() { return machine_; }
    [[nodiscard]] LogRing& log() { return log_; }
    [[nodiscard]] SampleRing& samples() { return samples_; }
    // Its counters and its EGM link's, published at the end of every cycle; its timings.
    [[nodiscard]] const CounterBoard<ctl::ControlCounters>& counters() const { return counters_board_; }
    [[nodiscard]] const CounterBoard<ctl::EgmCounters>& egm_counters() const { return egm_board_; }
    [[nodiscard]] const TimingStat& egm_latency() const { return egm_latency_; }
    [[nodiscard]] const TimingStat& egm_interval() const { return egm_interval_; }
    [[nodiscard]] const TimingStat& cycle_work() const { return cycle_work_; }
    [[nodiscard]] const TimingStat& handover() const { return handover_; }

private:
    // The steps of Run(), in order.
    void read_robot(double now);
    void take_prediction(double now);
    void step_state_machine(double now, bool received);
    [[nodiscard]] control::CycleInputs cycle_inputs(double now, bool received);
    [[nodiscard]] const control::ThrowCommit* offered_commit(double now);
    void reply(double now, double wall_start);
    [[nodiscard]] execute::Setpoint cycle_setpoint(double now, bool& clamped);
    void account_work(bool received, double wall_start);

    void on_transition(const control::TransitionRecord& t);
    void end_intercept(InterceptEnd outcome, control::Cause cause, double now);
    void report_throw(can::Outcome outcome, std::uint8_t reason, double margin);
    void take_alternative_if_needed(double now);
    // Continuous mode: this cycle's aims (the first motion waits for the state machine, re-aims
    // go to the streamer), and the commit the first one makes.
    void take_aims(double now);
    [[nodiscard]] const control::ThrowCommit* aim_commit(const predict::AimUpdate& aim, double now);
    void skip_next_ball(double now, bool offered);
    void publish_aim_taken();
    void push_log(const LogRecord& record);
    void push_text(LogKind kind, LogLevel level, control::Cause cause, double now, const char* format, va_list args);
    void push_fault(control::Cause cause, double now, const char* format, ...) __attribute__((format(printf, 4, 5)));
    void push_note(double now, const char* format, ...) __attribute__((format(printf, 3, 4)));
    void publish();

    ControlConfig config_;
    EgmLink& link_;
    const TableView& table_;
    CommitRing& commits_;
    ThrowResultRing& throw_results_;
    Handoffs& handoffs_;
    control::StateMachine machine_;
    execute::SetpointStreamer streamer_;
    AimRing& aims_;
    const execute::MotionCertifier& certifier_;
    execute::OnlineStreamer online_;
    predict::AimUpdate incoming_;   // scratch for a popped aim
    predict::AimUpdate first_aim_;  // the first motion, until the state machine takes it
    bool first_aim_pending_ = false;
    predict::AimUpdate next_aim_;  // the next ball's first motion, until the state machine takes it (same cycle)
    bool next_aim_pending_ = false;
    predict::ControlMotion home_motion_;  // the way home being published
    execute::SafetyFilter filter_;
    LogRing log_;
    SampleRing samples_;

    EgmRobot robot_{};
    EgmSensor sensor_{};
    JointVector measured_ = JointVector::Zero();
    bool have_feedback_ = false;
    control::RobotStatus status_{};
    double last_receive_ = 0.0;
    double last_reply_ = 0.0;
    bool pending_ = false;  // a commit waits for the state machine (IDLE → TRACKING → commit)
    InterceptCommit commit_{};
    control::ThrowCommit throw_commit_{};
    double last_frame_time_ = -1e9;
    bool safety_fault_ = false;      // the filter clamped the previous cycle's setpoint
    bool motion_refused_ = false;    // the streamer refused the motion a transition started
    bool recovery_refused_ = false;  // logged once per BOOT away from home
    bool overran_ = false;           // the previous cycle's work exceeded config_.cycle_budget
    double overrun_work_ = 0.0;      // s, that cycle's work
    std::uint8_t throw_id_ = 0;      // PARRY_THROW_RESULT ThrowId
    std::uint32_t sensor_seqno_ = 0;
    std::uint64_t intercept_ = 0;  // number of the running intercept (0: none)
    double intercept_start_ = 0.0;
    double intercept_margin_ = 0.0;  // s, its eq. (1) slack (its ThrowResult's margin)
    std::uint64_t intercept_clamps_ = 0;
    std::uint32_t clear_seen_ = 0;
    ctl::ControlCounters counters_;  // this thread's own; publish() puts them on counters_board_
    CounterBoard<ctl::ControlCounters> counters_board_;
    CounterBoard<ctl::EgmCounters> egm_board_;
    TimingStat egm_latency_{"egm-receive-reply"};     // EgmRobot received → EgmSensor sent
    TimingStat egm_interval_{"egm-interval"};         // between two received EgmRobot (jitter around 4 ms)
    TimingStat cycle_work_{"cycle-work"};             // the cycle's computation (after the wait)
    TimingStat handover_{"perception-handover"};      // observation received → taken by this thread
};

}  // namespace parry::daemon
