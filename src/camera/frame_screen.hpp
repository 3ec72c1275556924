#pragma once
// The perception thread's check of each camera frame before the detector sees it: is it a new
// image, and does its timestamp agree with its sequence number and with the frames before it?
// A camera (or its driver, or the simulator behind the shared memory) can drop frames, hand the
// same image out again (frozen), or step its timestamps backwards or forwards. The ballistic fit
// trusts every observation's time, so a frame whose time cannot be trusted must never reach it.
//
// Verdicts, judged against the last ACCEPTED frame (sequence s0, source time t0) with the
// nominal frame period P and the tolerance P/2:
//   kFrozen      the image's fingerprint equals the previous frame's: the same pixels again
//                (with new or with old timestamps and sequence numbers). Not fed to the fit.
//   kStale       sequence <= s0, or time before s0's time plus (sequence - s0) periods (less the
//                tolerance): a timestamp that went backwards. Rejected. kStepsToRebase stale
//                frames in a row are a camera clock that was stepped back for good: kClockStep.
//   kClockStep   accepted as the new time base; the track across the step is reset.
//   kJump        time after the expected one by more than the tolerance: the timestamps jumped
//                forward (or frames were lost without a gap in the numbers). Accepted; the
//                track across the jump is reset (the fit must not bridge a gap it cannot time).
//   kOffClock    (sources on parryd's own clock: V4L2, real-time shm) a capture time ahead of
//                now or more than kMaxAge old: no step of ours can make it right. Rejected.
//   kAccept      none of these. `dropped` says how many sequence numbers were skipped since
//                the previous frame (frames the camera or the reader lost).
// No allocation, no I/O: a few comparisons and a fingerprint of ~4000 sampled 8-byte words.
#include <cstdint>

#include "parry/camera_frame.hpp"

namespace parry::camera {

enum class FrameVerdict : std::uint8_t { kAccept, kFrozen, kStale, kClockStep, kJump, kOffClock };
[[nodiscard]] const char* frame_verdict_name(FrameVerdict v);

struct FrameCheck {
    FrameVerdict verdict = FrameVerdict::kAccept;
    std::uint64_t dropped = 0;        // sequence numbers skipped before this frame
    double time_error = 0.0;          // s, the frame's time minus the expected one (kStale, kClockStep, kJump)
    [[nodiscard]] bool fed() const {  // the frame may go on to the detector and the fit
        return verdict == FrameVerdict::kAccept || verdict == FrameVerdict::kClockStep ||
               verdict == FrameVerdict::kJump;
    }
    [[nodiscard]] bool resets_track() const {
        return verdict == FrameVerdict::kClockStep || verdict == FrameVerdict::kJump;
    }
};

// A fingerprint of the frame's pixels: sampled words spread over the whole image. Two frames of
// a real (or simulated) sensor differ in their noise; the same buffer handed out again does not.
[[nodiscard]] std::uint64_t frame_fingerprint(const StereoFrameView& frame);

class FrameScreen {
public:
    static constexpr int kStepsToRebase = 5;
    static constexpr double kMaxAge = 2.0;        // s, own clock: no camera delivers frames this old
    static constexpr double kAheadSlack = 0.002;  // s, own clock: capture times up to this ahead of now

    // `period`: the camera's nominal frame period (s); `own_clock`: frame times are parryd's
    // CLOCK_MONOTONIC (kOffClock applies).
    void configure(double period, bool own_clock);
    void reset();
    // `now`: parryd's clock when the frame arrived; `fingerprint` from frame_fingerprint().
    [[nodiscard]] FrameCheck check(std::uint64_t sequence, double time, double now, std::uint64_t fingerprint);

private:
    double period_ = 0.01;
    bool own_clock_ = false;
    bool seen_ = false;      // any frame yet (for the fingerprint and the drop count)
    bool accepted_ = false;  // an accepted frame yet (for the time checks)
    std::uint64_t last_fingerprint_ = 0;
    std::uint64_t last_sequence_ = 0;  // the newest sequence number seen
    std::uint64_t accepted_sequence_ = 0;
    double accepted_time_ = 0.0;
    int stale_run_ = 0;
};

}  // namespace parry::camera
