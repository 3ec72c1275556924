#pragma once
// CLOCK_MONOTONIC in seconds: the one clock of parryd's modules and of the capture times its
// camera sources report (a V4L2 timestamp, the simulator's real-time frames).
#include <time.h>

namespace parry {

[[nodiscard]] inline double monotonic_now() {
    timespec t{};
    ::clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

}  // namespace parry
