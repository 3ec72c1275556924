#pragma once
// The local control protocol between `parryctl` and `parryd`: one fixed-size request datagram,
// one fixed-size response datagram, over a Unix datagram socket (default kDefaultCtlSocket).
// Both sides are the same machine and the same build, so the layout is the host's native one;
// magic + version reject a mismatched pair. parryd answers from its non-real-time thread to the
// client's (autobound) address; the control thread never touches the socket.
// Firmware-grade: plain data, no allocation.
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace parry::ctl {

inline constexpr std::uint32_t kMagic = 0x4c544350u;  // "PCTL"
inline constexpr std::uint32_t kVersion = 11;
inline constexpr const char* kDefaultCtlSocket = "/run/parryd/ctl.sock";

enum class Command : std::uint32_t { kStatus = 1, kStats = 2, kClearFault = 3 };

enum class Result : std::uint32_t {
    kOk = 0,
    kBadRequest = 1,    // wrong magic, version, size or command
    kClearRefused = 2,  // clear-fault: a fault condition still holds (see clear_blocker)
    kNotInFault = 3,    // clear-fault while not in FAULT: nothing to do
    kNoAnswer = 4,      // clear-fault: the control thread did not take the request in time
};
[[nodiscard]] const char* result_name(Result r);

struct Request {
    std::uint32_t magic = kMagic;
    std::uint32_t version = kVersion;
    Command command = Command::kStatus;
    std::uint32_t reserved = 0;
};

// One timing counter: min / median / max in ns and a log2 histogram (bin i counts samples with
// 2^i <= ns < 2^(i+1); bin 0 also takes 0 and 1 ns).
inline constexpr int kHistogramBins = 32;
struct TimingSummary {
    char name[24] = {};
    std::uint64_t count = 0;
    std::uint64_t min_ns = 0;
    std::uint64_t median_ns = 0;  // from the histogram, linear inside the median's bin, within [min, max]
    std::uint64_t max_ns = 0;
    std::uint64_t bins[kHistogramBins] = {};
};

inline constexpr int kMaxTimings = 10;
inline constexpr int kMaxLiveTracks = 4;  // parryd's track capacity (src/track/track_set.hpp checks it)

// Each parryd module's counters, counted by that module alone in its own copy and published once
// per cycle (src/daemon/counter_board.hpp); the status answer collects them as they are, and
// parryctl names them (tools/ctl/counter_names.hpp). All fields are 64-bit words: that is what
// lets a module publish them word by word.
struct ControlCounters {                         // the control thread
    std::uint64_t cycles = 0;                    // control cycles (messages + timeouts)
    std::uint64_t transitions = 0;               // state machine transitions
    std::uint64_t intercepts_committed = 0;
    std::uint64_t intercepts_completed = 0;
    std::uint64_t intercepts_skipped = 0;
    std::uint64_t intercepts_by_alternative = 0;  // committed with a neighbouring tunnel's trajectory
    std::uint64_t aims_refused = 0;               // continuous: aims it refused (stale base, past their switch)
    std::uint64_t faults = 0;
    std::uint64_t safety_clamps = 0;
    std::uint64_t log_dropped = 0;                // log records lost to a full ring
    std::uint64_t egm_timeouts = 0;               // cycles without an EgmRobot
    std::uint64_t cycle_overruns = 0;             // cycles whose work exceeded [realtime] cycle_budget
};
struct EgmCounters {                        // the EGM link, on the control thread
    std::uint64_t received = 0;             // valid EgmRobot datagrams from the robot (newest + stale)
    std::uint64_t replied = 0;              // EgmSensor datagrams sent
    std::uint64_t dropped_foreign = 0;      // from another source address
    std::uint64_t dropped_truncated = 0;    // larger than the receive buffer (MSG_TRUNC)
    std::uint64_t dropped_malformed = 0;    // the codec refused them
    std::uint64_t stale_drained = 0;        // valid, but superseded by a newer one in the same drain
    std::uint64_t dropped_old = 0;          // seqno not newer than the last taken (duplicate, reordered)
    std::uint64_t send_errors = 0;          // sendto() failures
    std::uint64_t receive_errors = 0;       // poll()/recvfrom() failures other than EAGAIN/EINTR
};
struct CanCounters {                  // the CAN thread
    std::uint64_t received = 0;
    std::uint64_t invalid = 0;        // frames failing the id/DLC/checksum checks
    std::uint64_t repeated = 0;       // PARRY_COMMAND with a repeated counter (stuck sender)
    std::uint64_t lost = 0;           // PARRY_COMMAND frames missing by the counter
    std::uint64_t sent = 0;
    std::uint64_t send_errors = 0;
};
struct PerceptionCounters {  // the perception thread on the camera path
    // Frames and FrameScreen's verdicts on them (src/camera/frame_screen.hpp).
    std::uint64_t camera_frames = 0;
    std::uint64_t camera_frames_dropped = 0;    // sequence numbers skipped
    std::uint64_t camera_frames_frozen = 0;     // the same image again: not fed to the fit
    std::uint64_t camera_frames_stale = 0;      // timestamp went backwards: rejected
    std::uint64_t camera_frames_off_clock = 0;  // capture time ahead of parryd's clock or > 2 s old: rejected
    std::uint64_t camera_time_jumps = 0;        // timestamps jumped forward: track reset
    std::uint64_t camera_clock_steps = 0;       // timestamps stepped back for good: new time base, track reset
    // Ball tracks: started, confirmed, detections that found no free track, balls beyond the
    // detector's per-frame capacity.
    std::uint64_t tracks_started = 0;
    std::uint64_t tracks_confirmed = 0;
    std::uint64_t tracks_overflow = 0;
    std::uint64_t detections_overflow = 0;
    // Commit-once: commits by the criterion that fired (predict::CommitReason), and those whose
    // trajectory's plate the refined prediction at the end of the track passes outside.
    std::uint64_t commits_confident = 0;
    std::uint64_t commits_covers = 0;
    std::uint64_t commits_deadline = 0;
    std::uint64_t commits_last_view = 0;
    std::uint64_t commits_would_miss = 0;
};
struct AimCounters {                          // continuous mode's aim search, on the perception thread
    std::uint64_t first = 0;                  // a ball's first motion (from home or not)
    std::uint64_t reaim = 0;
    std::uint64_t outliers_ignored = 0;       // fits whose new choice was held back as an outlier
    std::uint64_t refused_certification = 0;  // candidate motions certification refused
    std::uint64_t too_late = 0;               // fits whose best aim failed eq. (1)
};
struct RecorderCounters {             // parryd --record-frames: the recorder thread
    std::uint64_t frames = 0;         // frames written
    std::uint64_t tracks = 0;         // throws written
    std::uint64_t write_failures = 0;  // throws whose write failed
};
struct RecordIntakeCounters {      // ... and its intake on the perception thread
    std::uint64_t frames_lost = 0;    // frames the ring could not keep (full of throws not yet written)
    std::uint64_t tracks_missed = 0;  // tracks not recorded (too many waiting to be written)
};

// One live ball track of the camera path.
struct TrackStatus {
    std::uint32_t id = 0;
    std::uint32_t confirmed = 0;  // 0: tentative
    std::uint32_t aimed = 0;      // 1: the ball the arm goes for
    std::int32_t frames = 0;      // detections so far
    double inner_in_s = 0.0;      // s from the answer until its fit's D_i crossing; NaN: none predicted
};
inline constexpr int kNameCapacity = 24;

struct Response {
    std::uint32_t magic = kMagic;
    std::uint32_t version = kVersion;
    Result result = Result::kOk;
    std::uint32_t reserved = 0;
    // status
    char state[kNameCapacity] = {};          // "IDLE", "FAULT", ...
    char fault_cause[kNameCapacity] = {};    // valid in FAULT
    char clear_blocker[kNameCapacity] = {};  // clear-fault refused: the condition still present
    char stream_phase[kNameCapacity] = {};
    double uptime_s = 0.0;
    std::uint64_t allocations_after_init = 0;  // on the loop threads (must stay 0)
    std::uint64_t table_checks = 0;            // the logger's re-verifications of the mapped table
    std::uint32_t table_valid = 1;             // 0 once one failed
    std::uint32_t can_open = 0;                // 1: the CAN bus is up
    // The modules' counters; a module that does not run (no camera, no recorder) reads all 0.
    ControlCounters control;
    EgmCounters egm;
    CanCounters can;
    PerceptionCounters perception;
    AimCounters aims;
    RecorderCounters recorder;
    RecordIntakeCounters record_intake;
    std::int32_t live_track_count = 0;
    std::int32_t reserved4 = 0;
    TrackStatus live_tracks[kMaxLiveTracks];
    // The robot's measured joints of the newest EGM feedback (rad) and how old they are at the
    // answer (`parryctl pose`). The six are read one by one: exact while the arm stands still.
    std::uint32_t has_feedback = 0;
    std::uint32_t reserved3 = 0;
    double feedback_joints[6] = {};
    double feedback_age_s = 0.0;
    // stats
    std::int32_t timing_count = 0;
    std::int32_t reserved2 = 0;
    TimingSummary timings[kMaxTimings];
};

static_assert(std::is_trivially_copyable_v<Request> && std::is_trivially_copyable_v<Response>);

// parryd's reading of a received datagram (any bytes from any local client): kOk with `out` set
// only for a whole request of this version naming a known command; kBadRequest otherwise.
[[nodiscard]] Result parse_request(const void* bytes, std::size_t size, Request& out);
static_assert(sizeof(Response) < 8192, "one datagram");

}  // namespace parry::ctl
