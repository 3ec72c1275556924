// parryd's one clock, include/parry/monotonic_clock.hpp.
#include "parry/monotonic_clock.hpp"

#include <time.h>

#include <atomic>
#include <bit>
#include <cstdint>

#include "parry/sim_clock.hpp"

namespace parry {

namespace {
std::atomic<const SimClockReader*> sim_clock{nullptr};
// The newest simulated time read: a read the writer kept busy returns it, never the wall clock.
std::atomic<std::uint64_t> last_sim_time_bits{0};
}  // namespace

void use_sim_clock(const SimClockReader* reader) { sim_clock.store(reader, std::memory_order_release); }

bool on_sim_clock() { return sim_clock.load(std::memory_order_acquire) != nullptr; }

double wall_monotonic_now() {
    timespec t{};
    ::clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

double monotonic_now() {
    const SimClockReader* sim = sim_clock.load(std::memory_order_acquire);
    if (sim == nullptr) return wall_monotonic_now();
    SimClockReading reading;
    if (sim->read(reading) == SimClockStatus::kOk) {
        last_sim_time_bits.store(std::bit_cast<std::uint64_t>(reading.time), std::memory_order_relaxed);
        return reading.time;
    }
    return std::bit_cast<double>(last_sim_time_bits.load(std::memory_order_relaxed));
}

}  // namespace parry
