#pragma once
// What parryd's threads share, all preallocated before the loop starts:
//   * the commit hand-off perception → control (SPSC ring of InterceptCommit),
//   * the log hand-offs control → logger and perception → logger (SPSC rings of LogRecord),
//     plus the setpoint samples control → logger for the flight record,
//   * Handoffs: the values one thread publishes for the others (the control state, the CAN
//     inputs, perception's liveness and tracks, ...) and the clear-fault handshake.
// The counters and timings are not here: each module owns its own (daemon/counter_board.hpp)
// and the status answer collects them (daemon/status_sources.hpp).
// Firmware-grade: no allocation, no I/O.
#include <atomic>
#include <cstdint>

#include "parry/can_frames.hpp"
#include "parry/ctl_protocol.hpp"
#include "parry/monotonic_clock.hpp"
#include "parry/spsc_ring.hpp"
#include "control/state_machine.hpp"
#include "parry/table_query.hpp"
#include "predict/reaim_planner.hpp"

namespace parry::daemon {

// The one clock of every module, in s: CLOCK_MONOTONIC, or a lock-step simulator's clock page
// under parryd --sim-clock (include/parry/monotonic_clock.hpp).
using parry::monotonic_now;
using parry::on_sim_clock;
using parry::wall_monotonic_now;

// Seconds as the whole nanoseconds a TimingStat records (negative: 0).
[[nodiscard]] inline std::uint64_t to_ns(double s) { return s > 0.0 ? static_cast<std::uint64_t>(s * 1e9) : 0; }

// One timing counter: a single writer thread records, any thread reads (relaxed atomics: a
// reader may see a sample half-counted, never a torn value).
class TimingStat {
public:
    // `name` is how `parryctl stats` shows it (a literal: it is kept, not copied).
    explicit TimingStat(const char* name) : name_(name) {}
    void record(std::uint64_t ns);
    void summarize(ctl::TimingSummary& out) const;

private:
    const char* name_;
    std::atomic<std::uint64_t> min_{~0ull};
    std::atomic<std::uint64_t> max_{0};
    std::atomic<std::uint64_t> bins_[ctl::kHistogramBins] = {};
};

// What the perception side hands the control thread when it has a prediction to act on.
struct InterceptCommit {
    std::uint32_t serial = 0;  // 1, 2, ... per prediction
    AnswerStatus status = AnswerStatus::kNoTunnel;
    std::uint32_t trajectory_id = 0;  // valid with kTrajectory
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    table::Unreachable reason = table::Unreachable::kPinched;  // with kUnreachable
    double observed_at = 0.0;                                  // monotonic s: when the ball was at the observed point
    double received_at = 0.0;                                  // monotonic s: when perception had the observation
    double ball_at_shield = 0.0;  // path time (s after observed_at) the ball reaches the shield plane
    double T_d = 0.0;             // s, detection: observed_at → received_at
    double query_s = 0.0;         // s, the table query alone
    Alternative alternative;      // for when the tunnel's own trajectory cannot be used
};
using CommitRing = SpscRing<InterceptCommit, 8>;
// Continuous interception: the perception thread's certified motions (predict/reaim_planner.hpp).
using AimRing = SpscRing<predict::AimUpdate, 4>;
// The motions the control thread starts itself (the ways home), for the perception thread's planner.
using ControlMotionRing = SpscRing<predict::ControlMotion, 4>;
// Handoffs::aim_taken while no aim is wanted (after a fault, the arm at rest or recovering).
inline constexpr std::uint32_t kNoAimWanted = 0xFFFFFFFFu;

enum class LogLevel : std::uint8_t { kInfo, kNotice, kWarning, kError };
[[nodiscard]] const char* log_level_name(LogLevel level);

// (State transitions travel in the state machine's own TransitionLog ring.)
enum class LogKind : std::uint8_t {
    kText,            // text only
    kPrediction,      // perception: LogRecord::Payload::prediction, the text describes it
    kInterceptStart,  // control: Payload::start, the text names the trajectory
    kInterceptEnd,    // control: Payload::end
    kFault,           // control: Payload::fault, the text says what happened
};

// Each kind's own fields (trivial types: a LogRecord is copied through a ring).
struct PredictionLog {
    std::uint64_t serial;  // 1, 2, ... per prediction
    AnswerStatus status;
    double ball_at_shield;  // s after the observation
    double work;            // s: the table query (observation input) or the frame's whole work (camera)
};
struct InterceptStartLog {
    std::uint64_t intercept;  // 1, 2, ... per intercept
    double slack, T_t, T_e;   // s, eq. (1)
};
enum class InterceptEnd : std::uint8_t { kCompleted = 0, kFault = 1, kAborted = 2 };
struct InterceptEndLog {
    std::uint64_t intercept;
    InterceptEnd outcome;
    control::Cause cause;
    double duration;       // s
    std::uint32_t clamps;  // setpoints the safety filter clamped
};
struct FaultLog {
    control::Cause cause;
};

struct LogRecord {
    LogKind kind = LogKind::kText;
    LogLevel level = LogLevel::kInfo;
    double time = 0.0;  // monotonic s
    union Payload {
        PredictionLog prediction;
        InterceptStartLog start;
        InterceptEndLog end;
        FaultLog fault;
    } payload = {};  // the member `kind` names; none for kText
    char text[96] = {};
};
using LogRing = SpscRing<LogRecord, 256>;

// Pushes a text record (printf-style, cut to LogRecord::text); false if the ring was full.
bool log_text(LogRing& ring, LogLevel level, double time, const char* format, ...)
    __attribute__((format(printf, 4, 5)));

// One streamed setpoint, for the flight record.
struct SetpointSample {
    std::uint64_t intercept = 0;
    double time = 0.0;
    double position[6] = {};
    double velocity[6] = {};
    double measured[6] = {};
    bool clamped = false;
};
using SampleRing = SpscRing<SetpointSample, 1024>;

// One PARRY_THROW_RESULT per intercept decision, control → CAN thread.
using ThrowResultRing = SpscRing<can::ThrowResult, 16>;

// What the CAN thread publishes from the PLC's PARRY_COMMAND frames. The control thread judges
// freshness itself against its own clock, so a stalled CAN thread reads as a lost enable.
struct CanInputs {
    std::atomic<bool> open{false};           // the bus is up; false: run without it (optional)
    std::atomic<double> command_time{-1.0};  // monotonic s of the newest valid command; < 0: none yet
    std::atomic<bool> enable{false};         // its Enable bit
    std::atomic<bool> estop{false};          // its EStop bit
};

// The perception thread's live tracks for `parryctl status`: written by it alone under a
// sequence lock (odd while it writes), so a reader retries until it copied one whole frame's set.
struct LiveTrack {
    std::uint32_t id = 0;
    bool confirmed = false;  // else tentative
    bool aimed = false;      // the ball the arm goes for (continuous) / whose commit it executes
    std::int32_t frames = 0;
    double reaches_inner = 0.0;  // monotonic s, its fit's D_i crossing; NaN: none predicted
};
struct LiveTracks {
    static constexpr int kCapacity = ctl::kMaxLiveTracks;
    void publish(const LiveTrack* tracks, int count);
    // False when the writer kept writing through every attempt.
    [[nodiscard]] bool read(LiveTrack* tracks, int& count) const;

private:
    std::atomic<std::uint32_t> sequence_{0};
    std::atomic<std::int32_t> count_{0};
    struct Slot {
        std::atomic<std::uint32_t> id{0};
        std::atomic<bool> confirmed{false};
        std::atomic<bool> aimed{false};
        std::atomic<std::int32_t> frames{0};
        std::atomic<double> reaches_inner{0.0};
    };
    Slot slots_[kCapacity];
};

// One writer each, named per group; relaxed atomics unless a field says otherwise.
struct Handoffs {
    double start_time = 0.0;  // main, before the threads start
    // Control: its state for the status answer, the CAN heartbeat and the recorder.
    std::atomic<std::uint8_t> state{0};
    std::atomic<std::uint8_t> fault_cause{0};
    std::atomic<std::uint8_t> clear_blocker{0};
    std::atomic<std::uint8_t> stream_phase{0};
    // Clear-fault handshake: the ctl side (or the CAN thread's FaultReset) bumps clear_request;
    // the control thread, on its next cycle, feeds clear_fault to the state machine and publishes
    // clear_result then clear_ack.
    std::atomic<std::uint32_t> clear_request{0};
    std::atomic<std::uint32_t> clear_ack{0};
    std::atomic<std::uint32_t> clear_result{0};  // ctl::Result
    CanInputs can;                               // the CAN thread
    // The logger thread's periodic re-verification of the mapped table (checksums of every
    // section): false once a check failed; the control thread faults on it.
    std::atomic<bool> table_valid{true};
    // Continuous interception. Control: the newest motion it took (0: none, the arm at home; the
    // way home while returning), and each way home it starts, pushed before aim_taken names it.
    std::atomic<std::uint32_t> aim_taken{0};
    ControlMotionRing home_motions;
    // Perception's liveness for the stall watchdog: the newest frame (monotonic s) and whether a
    // confirmed ball track is live (commit-once: and not yet committed); its live tracks.
    std::atomic<double> perception_frame_time{-1e9};
    std::atomic<bool> ball_tracked{false};
    LiveTracks live_tracks;
    // Control: the newest EGM feedback's joints (rad) and when it came (monotonic s; < 0: none yet);
    // µs, the longest EgmRobot → EgmSensor latency since the CAN thread last took it (exchange).
    std::atomic<double> feedback_joints[6] = {};
    std::atomic<double> feedback_time{-1.0};
    std::atomic<std::uint32_t> latency_peak_us{0};
    std::atomic<bool> stop{false};  // main, at deactivation
    // Allocations on the loop threads after init (parryd's malloc interposer); nullptr: not counted.
    std::uint64_t (*allocations_after_init)() = nullptr;
};

}  // namespace parry::daemon
