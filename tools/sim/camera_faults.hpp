#pragma once
// Camera faults `parry-sim camera --faults` injects between its renderer and what parryd reads
// (the shared memory and/or the recording), by seeded schedule. Frames are numbered from 1 as the
// camera's own sequence numbers; a dropped frame leaves a gap in them, as a V4L2 camera's do.
//   drop:P          each frame lost with probability P (seeded by --seed)
//   burst:K:N       frames K..K+N-1 lost
//   freeze:K:N      frames K+1..K+N carry frame K's image again (new numbers and timestamps)
//   freeze-time:K:N the same, with frame K's timestamp too
//   back:K:S[:N]    frames K..K+N-1 stamped S s earlier (N omitted or 0: every frame from K on)
//   fwd:K:S[:N]     the same, S s later
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace parry::sim {

struct CameraFault {
    enum class Kind { kDrop, kBurst, kFreeze, kFreezeTime, kBack, kForward };
    Kind kind = Kind::kDrop;
    double probability = 0.0;  // kDrop
    std::uint64_t first = 0;   // first frame affected (kFreeze: the frame whose image repeats)
    std::uint64_t count = 0;   // frames affected, 0 = every frame from `first` on (kBack, kForward)
    double shift = 0.0;        // s, kBack / kForward
};

// What happens to one frame.
struct FrameFate {
    bool dropped = false;
    bool frozen = false;      // publish the held image instead of this frame's
    bool hold_image = false;  // keep this frame's image (and time) for the frozen frames after it
    bool held_time = false;   // with `frozen`: the held frame's timestamp too
    double time_shift = 0.0;  // s added to the capture time
};

class CameraFaultSchedule {
public:
    // Parses "drop:0.1,burst:3:5,..."; false with `error` naming the bad item.
    [[nodiscard]] bool parse(const std::string& spec, std::uint64_t seed, std::string& error);
    [[nodiscard]] FrameFate fate(std::uint64_t frame);
    [[nodiscard]] bool empty() const { return faults_.empty(); }
    // One line: what was injected (frames dropped, frozen, time-shifted).
    [[nodiscard]] std::string summary() const;

private:
    std::vector<CameraFault> faults_;
    std::mt19937_64 rng_;
    std::uint64_t dropped_ = 0, frozen_ = 0, shifted_ = 0;
    std::string dropped_list_;
};

}  // namespace parry::sim
