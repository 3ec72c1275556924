#pragma once
// The one clock of parryd's modules and of the capture times its camera sources report (a V4L2
// timestamp, the simulator's real-time frames), in seconds: CLOCK_MONOTONIC, or, in development
// mode against a lock-step simulator (parryd --sim-clock), the simulated time of the simulator's
// clock page (sim_clock.hpp), so that parryd's EGM watchdog, streamed trajectory time, eq. (1)
// budget and perception ages follow the simulated world and a run is deterministic end to end.
//
// use_sim_clock() is an init-time switch (before the loop threads start). Reading stays
// lock-free and allocation-free either way. Waits (poll, nanosleep timeouts) are wall time and do
// not go through this clock.
#include <time.h>

#include <atomic>
#include <bit>
#include <cstdint>

#include "parry/sim_clock.hpp"

namespace parry {

namespace monotonic_clock_detail {
inline std::atomic<const SimClockReader*> sim_clock{nullptr};
// The newest simulated time read: a read the writer kept busy returns it, never the wall clock.
inline std::atomic<std::uint64_t> last_sim_time_bits{0};
}  // namespace monotonic_clock_detail

// Makes monotonic_now() read `reader` (nullptr: back to CLOCK_MONOTONIC). The reader must stay
// open for as long as the clock is read.
inline void use_sim_clock(const SimClockReader* reader) {
    monotonic_clock_detail::sim_clock.store(reader, std::memory_order_release);
}

[[nodiscard]] inline bool on_sim_clock() {
    return monotonic_clock_detail::sim_clock.load(std::memory_order_acquire) != nullptr;
}

[[nodiscard]] inline double wall_monotonic_now() {
    timespec t{};
    ::clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

[[nodiscard]] inline double monotonic_now() {
    const SimClockReader* sim = monotonic_clock_detail::sim_clock.load(std::memory_order_acquire);
    if (sim == nullptr) return wall_monotonic_now();
    SimClockReading reading;
    if (sim->read(reading) == SimClockStatus::kOk) {
        monotonic_clock_detail::last_sim_time_bits.store(std::bit_cast<std::uint64_t>(reading.time),
                                                         std::memory_order_relaxed);
        return reading.time;
    }
    return std::bit_cast<double>(monotonic_clock_detail::last_sim_time_bits.load(std::memory_order_relaxed));
}

}  // namespace parry
