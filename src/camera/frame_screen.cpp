#include "camera/frame_screen.hpp"

#include <cstring>

namespace parry::camera {

const char* frame_verdict_name(FrameVerdict v) {
    switch (v) {
        case FrameVerdict::kAccept: return "accept";
        case FrameVerdict::kFrozen: return "frozen";
        case FrameVerdict::kStale: return "stale";
        case FrameVerdict::kClockStep: return "clock-step";
        case FrameVerdict::kJump: return "time-jump";
        case FrameVerdict::kOffClock: return "off-clock";
    }
    return "?";
}

std::uint64_t frame_fingerprint(const StereoFrameView& frame) {
    constexpr std::uint64_t kSamples = 4096;
    constexpr std::uint64_t kFnvPrime = 0x100000001b3ull;
    std::uint64_t hash = 0xcbf29ce484222325ull ^ (static_cast<std::uint64_t>(frame.width) << 32) ^
                         static_cast<std::uint64_t>(frame.height);
    if (frame.data == nullptr || frame.width <= 0 || frame.height <= 0 || frame.stride <= 0) return hash;
    // The last byte of the image: rows are `stride` apart, the last one `width` pixels long.
    const std::uint64_t bytes =
        static_cast<std::uint64_t>(frame.height - 1) * static_cast<std::uint64_t>(frame.stride) +
        static_cast<std::uint64_t>(frame.width) * static_cast<std::uint64_t>(bytes_per_pixel(frame.format));
    if (bytes < 8) return hash;
    for (std::uint64_t i = 0; i < kSamples; ++i) {
        std::uint64_t word = 0;
        std::memcpy(&word, frame.data + i * (bytes - 8) / (kSamples - 1), sizeof word);
        hash = (hash ^ word) * kFnvPrime;
    }
    return hash;
}

void FrameScreen::configure(double period, bool own_clock) {
    period_ = period > 0.0 ? period : 0.01;
    own_clock_ = own_clock;
    reset();
}

void FrameScreen::reset() {
    seen_ = accepted_ = false;
    last_fingerprint_ = last_sequence_ = accepted_sequence_ = 0;
    accepted_time_ = 0.0;
    stale_run_ = 0;
}

FrameCheck FrameScreen::check(std::uint64_t sequence, double time, double now, std::uint64_t fingerprint) {
    FrameCheck c;
    const bool frozen = seen_ && fingerprint == last_fingerprint_;
    if (seen_ && sequence > last_sequence_ + 1) c.dropped = sequence - last_sequence_ - 1;
    if (!seen_ || sequence > last_sequence_) last_sequence_ = sequence;
    seen_ = true;
    last_fingerprint_ = fingerprint;
    if (frozen) {
        c.verdict = FrameVerdict::kFrozen;
        return c;
    }
    if (own_clock_ && (time > now + kAheadSlack || time < now - kMaxAge)) {
        c.verdict = FrameVerdict::kOffClock;
        c.time_error = time - now;
        return c;
    }
    if (accepted_) {
        const double tolerance = 0.5 * period_;
        const double expected =
            accepted_time_ +
            (sequence > accepted_sequence_ ? static_cast<double>(sequence - accepted_sequence_) : 0.0) * period_;
        c.time_error = time - expected;
        if (sequence <= accepted_sequence_ || c.time_error < -tolerance) {
            if (++stale_run_ < kStepsToRebase) {
                c.verdict = FrameVerdict::kStale;
                return c;
            }
            c.verdict = FrameVerdict::kClockStep;
        } else if (c.time_error > tolerance) {
            c.verdict = FrameVerdict::kJump;
        }
    }
    stale_run_ = 0;
    accepted_ = true;
    accepted_sequence_ = sequence;
    accepted_time_ = time;
    return c;
}

}  // namespace parry::camera
