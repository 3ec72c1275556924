#pragma once
// parryd --record-frames DIR: the camera frames of each ball parryd tracked, written after the
// track to DIR/track-NNNN.rec in the recording format [camera] source = "replay" plays
// (include/parry/camera_frame.hpp).
//
// A ring of the last `seconds` of frames, allocated by init() (its capacity is fixed), is filled
// by the perception thread: capture() copies each frame the camera hands out into the next slot
// and never waits. track_started() marks a track's first detection, track_ended() its end. Its frames run from kPreRoll
// before the first detection (the scene without the ball, which parry-calib hsv needs for its false-blob count) to the
// track's end, and never overlap the previous track's. The frames of tracks not yet written are kept: while they fill
// the ring, further frames are not recorded (frames-lost) and perception goes on. Up to kMaxPending tracks wait at
// once; a track starting beyond that, or of which the full ring kept no frame, is not recorded (tracks-missed).
//
// The recorder thread (Run(), not real-time) writes a track once the arm is done with it (the
// control state out of TRACKING, EXECUTING, HOLD and RETURNING), or kMaxWait after the track
// ended: DIR/track-NNNN.rec.part, fsync'ed, renamed to track-NNNN.rec, the directory fsync'ed.
// A failure (an unwritable DIR, a full disk) removes the part file and is a log line and a count
// (write-failures); the track's frames are freed all the same, so nothing ever waits on a disk.
// Numbers continue after the highest track-N.rec in DIR. A recording has one frame shape: a
// frame of another shape than the track's first ends its file there.
// No allocation after init(); file I/O is plain syscalls, on the recorder thread only.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "camera/camera_source.hpp"
#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "parry/cell_config.hpp"

namespace parry::daemon {

namespace frame_recorder_detail {
struct Slot {
    std::uint64_t sequence = 0;
    double capture_time = 0.0;
    std::uint32_t width = 0, height = 0, stride = 0, bytes = 0;
    PixelFormat format = PixelFormat::kBgr24;
};
struct Span {
    std::uint64_t start = 0;  // first frame (ring count)
    std::uint64_t end = 0;    // one past the last
    bool open = true;         // the track goes on
    double ended_at = 0.0;    // monotonic s
};
}  // namespace frame_recorder_detail

class FrameRecorder {
public:
    static constexpr double kPreRoll = 0.25;  // s of frames before the ball was first seen
    static constexpr double kMaxWait = 3.0;   // s after the track ended, at the latest
    static constexpr std::size_t kMaxPending = 4;
    static constexpr double kMaxSeconds = 60.0;

    explicit FrameRecorder(Handoffs& handoffs) : handoffs_(handoffs) {}
    FrameRecorder(const FrameRecorder&) = delete;
    FrameRecorder& operator=(const FrameRecorder&) = delete;

    enum class Setup : std::uint8_t {
        kReady,        // `why` sums the ring up
        kDirUnusable,  // DIR is not a writable directory now (`why`): every write fails, counted
        kFailed,       // `seconds` out of range or no memory for the ring (`why`): no recording
    };
    // Init time: the ring for `seconds` (0 < seconds <= kMaxSeconds) of `camera`'s frames (its
    // fps, 2 x width by height pixels of up to 3 bytes).
    [[nodiscard]] Setup init(const char* dir, double seconds, const CameraConfig& camera, char* why,
                             std::size_t why_capacity);

    // ---- the perception thread ----
    // Keeps a copy of `frame`, unless the tracks not yet written fill the ring, the frame is
    // larger than a slot, or `source` says its pixels changed while they were copied.
    void capture(const StereoFrameView& frame, const camera::CameraSource& source);
    void track_started();  // after capture() of the frame with the first detection
    void track_ended();

    // ---- the recorder thread ----
    void Run();

    [[nodiscard]] LogRing& log() { return log_; }
    [[nodiscard]] std::size_t capacity() const { return capacity_; }
    // What the recorder thread wrote, and what its intake on the perception thread could not keep.
    [[nodiscard]] const CounterBoard<ctl::RecorderCounters>& counters() const { return written_board_; }
    [[nodiscard]] const CounterBoard<ctl::RecordIntakeCounters>& intake_counters() const { return intake_board_; }

private:
    using Slot = frame_recorder_detail::Slot;
    using Span = frame_recorder_detail::Span;

    [[nodiscard]] bool arm_done() const;
    void write_track(const Span& span);
    [[nodiscard]] const std::uint8_t* pixels(std::uint64_t index) const {
        return pixels_.get() + (index % capacity_) * slot_bytes_;
    }

    Handoffs& handoffs_;
    LogRing log_;
    char dir_[kPathCapacity] = {};
    double fps_ = 0.0;
    double exposure_ = 0.0;
    std::size_t capacity_ = 0;  // frames
    std::size_t slot_bytes_ = 0;
    std::unique_ptr<Slot[]> slots_;
    std::unique_ptr<std::uint8_t[]> pixels_;
    // Everything below `released_` the recorder thread has done with (written or given up).
    std::atomic<std::uint64_t> released_{0};
    SpscRing<Span, kMaxPending> ended_;  // perception → recorder: tracks whose track ended
    // Perception thread only.
    std::uint64_t head_ = 0;     // frames kept so far; frame i is in slot i % capacity_
    Span pending_[kMaxPending];  // tracks not yet written, oldest first
    std::size_t pending_count_ = 0;
    std::uint64_t last_track_end_ = 0;
    bool missing_track_ = false;  // the track under way is not recorded
    bool losing_ = false;         // a run of frames not kept, logged once
    ctl::RecordIntakeCounters intake_;
    CounterBoard<ctl::RecordIntakeCounters> intake_board_;
    // Recorder thread only.
    Span writing_{};
    bool have_track_ = false;
    std::uint64_t next_number_ = 1;
    ctl::RecorderCounters written_;
    CounterBoard<ctl::RecorderCounters> written_board_;
};

}  // namespace parry::daemon
