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

namespace parry {

class SimClockReader;

// Makes monotonic_now() read `reader` (nullptr: back to CLOCK_MONOTONIC). The reader must stay
// open for as long as the clock is read.
void use_sim_clock(const SimClockReader* reader);

[[nodiscard]] bool on_sim_clock();

[[nodiscard]] double wall_monotonic_now();

[[nodiscard]] double monotonic_now();

}  // namespace parry
