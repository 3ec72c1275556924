#pragma once
// What parryd's threads share, all preallocated before the loop starts:
//   * the commit hand-off perception → control (SPSC ring of InterceptCommit),
//   * the log hand-offs control → logger and perception → logger (SPSC rings of LogRecord),
//     plus the setpoint samples control → logger for the flight record,
//   * SharedStatus: counters and timing statistics written by one thread each (relaxed atomics)
//     and read by the logger thread when it answers parryctl; the clear-fault handshake.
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
    void record(std::uint64_t ns);
    void summarize(const char* name, ctl::TimingSummary& out) const;

private:
    std::atomic<std::uint64_t> count_{0};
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
// SharedStatus::aim_taken while no aim is wanted (after a fault, the arm at rest or recovering).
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
    std::atomic<std::uint64_t> received{0}, invalid{0}, repeated{0}, lost{0}, sent{0}, send_errors{0};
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

struct SharedStatus {
    double start_time = 0.0;
    std::atomic<std::uint8_t> state{0};
    std::atomic<std::uint8_t> fault_cause{0};
    std::atomic<std::uint8_t> clear_blocker{0};
    std::atomic<std::uint8_t> stream_phase{0};
    std::atomic<std::uint64_t> cycles{0}, transitions{0}, committed{0}, skipped{0}, completed{0}, faults{0};
    std::atomic<std::uint64_t> clamps{0}, log_dropped{0}, timeouts{0};
    std::atomic<std::uint64_t> egm_received{0}, egm_replied{0}, egm_foreign{0}, egm_truncated{0};
    std::atomic<std::uint64_t> egm_malformed{0}, egm_stale{0}, egm_send_errors{0}, egm_old{0};
    // clear-fault handshake: the ctl side bumps clear_request; the control thread, on its next
    // cycle, feeds clear_fault to the state machine and publishes clear_result then clear_ack.
    std::atomic<std::uint32_t> clear_request{0};
    std::atomic<std::uint32_t> clear_ack{0};
    std::atomic<std::uint32_t> clear_result{0};  // ctl::Result
    TimingStat egm_latency;                      // control: EgmRobot received → EgmSensor sent
    TimingStat egm_interval;                     // control: between two received EgmRobot (jitter around 4 ms)
    TimingStat cycle_work;                       // control: the cycle's computation (after the wait)
    TimingStat query;                            // perception: one table query
    TimingStat handover;                         // observation received → committed by the control thread
    TimingStat frame_processing;                 // perception: a stereo frame's detection
    TimingStat fit;                              // perception: fit, crossings and commit rule of one observation
    CanInputs can;
    // The logger thread's periodic re-verification of the mapped table (checksums of every
    // section): false once a check failed; the control thread faults on it.
    std::atomic<bool> table_valid{true};
    std::atomic<std::uint64_t> table_checks{0};
    std::atomic<std::uint64_t> overruns{0};
    std::atomic<std::uint64_t> alternatives{0};  // intercepts that took a neighbouring tunnel's trajectory
    // Perception's commits by criterion (confident, covers, deadline, last view), and those whose
    // trajectory's plate the refined prediction at the track's end passes outside.
    std::atomic<std::uint64_t> commits_confident{0};
    std::atomic<std::uint64_t> commits_covers{0};
    std::atomic<std::uint64_t> commits_deadline{0};
    std::atomic<std::uint64_t> commits_last_view{0};
    std::atomic<std::uint64_t> commits_would_miss{0};
    // Continuous interception. Perception: motions sent (first, re-aims), fits whose new choice
    // was held back (outliers), aims refused certification, fits with no aim in time; the search
    // and the certification it includes (a ball's first motion counts as first, from home or not).
    // Control: the newest motion it took (0: none, the arm at home; the way home while returning),
    // re-aims it refused (stale base or past their switch time), and each way home it starts, pushed
    // before aim_taken names it.
    std::atomic<std::uint64_t> aims_first{0}, aims_reaim{0}, aims_outliers{0}, aims_refused_certification{0};
    std::atomic<std::uint64_t> aims_too_late{0}, aims_refused_by_control{0};
    std::atomic<std::uint32_t> aim_taken{0};
    ControlMotionRing home_motions;
    TimingStat aim_search;
    TimingStat aim_certify;  // the part of aim_search that plans and certifies motions
    // Perception's liveness for the stall watchdog: the newest frame (monotonic s) and whether a
    // confirmed ball track is live (commit-once: and not yet committed).
    std::atomic<double> perception_frame_time{-1e9};
    std::atomic<bool> ball_tracked{false};
    // Perception's ball tracks (track/track_set.hpp): started, confirmed, detections that found
    // no free track, balls a frame held beyond the detector's capacity; and the live tracks.
    std::atomic<std::uint64_t> tracks_started{0}, tracks_confirmed{0}, tracks_overflow{0}, detections_overflow{0};
    LiveTracks live_tracks;
    // Perception's camera frames and FrameScreen's verdicts on them (src/camera/frame_screen.hpp).
    std::atomic<std::uint64_t> camera_frames{0}, camera_dropped{0}, camera_frozen{0}, camera_stale{0};
    std::atomic<std::uint64_t> camera_off_clock{0}, camera_jumps{0}, camera_clock_steps{0};
    // parryd --record-frames (daemon/frame_recorder.hpp). Recorder thread: frames and tracks
    // written, tracks whose write failed. Perception: frames the ring could not keep, tracks not
    // recorded (too many tracks waiting to be written).
    std::atomic<std::uint64_t> record_frames{0}, record_tracks{0}, record_failures{0};
    std::atomic<std::uint64_t> record_frames_lost{0}, record_tracks_missed{0};
    // Control: the newest EGM feedback's joints (rad) and when it came (monotonic s; < 0: none yet).
    std::atomic<double> feedback_joints[6] = {};
    std::atomic<double> feedback_time{-1.0};
    // µs, the longest EgmRobot → EgmSensor latency since the CAN thread last reported it.
    std::atomic<std::uint32_t> latency_peak_us{0};
    std::atomic<bool> stop{false};
    // Allocations on the loop threads after init (parryd's malloc interposer); nullptr: not counted.
    std::uint64_t (*allocations_after_init)() = nullptr;
};

}  // namespace parry::daemon
