#pragma once
// Real-time set-up: memory locking, SCHED_FIFO priorities and CPU affinity of parryd's threads.
// TODO(issue 3): take priorities and CPUs from the cell config (a [realtime] section); until
// then the defaults below: control thread FIFO 80 on the last CPU, perception FIFO 70 on CPU 0,
// logger SCHED_OTHER on CPU 0.
#include <pthread.h>

#include <cstddef>

namespace parry::daemon {

struct ThreadSpec {
    const char* name = "parryd";
    int fifo_priority = 0;  // 0: SCHED_OTHER
    int cpu = -1;           // -1: any; -2: the last online CPU
    std::size_t stack_bytes = 256 * 1024;
};

inline constexpr ThreadSpec kControlThread{"parryd-control", 80, -2, 256 * 1024};
inline constexpr ThreadSpec kPerceptionThread{"parryd-percept", 70, 0, 256 * 1024};
inline constexpr ThreadSpec kLoggerThread{"parryd-logger", 0, 0, 256 * 1024};

// mlockall(MCL_CURRENT | MCL_FUTURE). False with `why` on failure.
[[nodiscard]] bool lock_memory(char* why, std::size_t capacity);

// Starts a thread. Creation itself failing is fatal (false, `rt_ok` untouched); a priority or
// affinity that cannot be applied leaves the thread running as SCHED_OTHER and sets `rt_ok`
// false with `why` (the caller decides: warn in --dev, refuse otherwise).
[[nodiscard]] bool start_thread(pthread_t& thread, void* (*body)(void*), void* argument, const ThreadSpec& spec,
                                bool& rt_ok, char* why, std::size_t capacity);

}  // namespace parry::daemon
