#pragma once
// Real-time set-up: memory locking, SCHED_FIFO priorities and CPU affinity of parryd's threads,
// from the cell's [realtime] section (include/parry/cell_config.hpp RealtimeConfig).
#include <pthread.h>

#include <cstddef>

#include "parry/cell_config.hpp"

namespace parry::daemon {

struct ThreadSpec {
    const char* name = "parryd";
    int fifo_priority = 0;  // 0: SCHED_OTHER
    int cpu = -1;           // the CPU it is pinned to; -1: the last online CPU
    std::size_t stack_bytes = 256 * 1024;
};

// The control thread (EGM) and, one priority below it on the same CPU, the CAN thread (its
// 100 Hz heartbeat must not preempt an EGM reply); perception; the logger (SCHED_OTHER).
[[nodiscard]] inline ThreadSpec control_thread_spec(const RealtimeConfig& rt) {
    return {"parryd-control", rt.control_priority, rt.control_cpu};
}
[[nodiscard]] inline ThreadSpec can_thread_spec(const RealtimeConfig& rt) {
    return {"parryd-can", rt.control_priority > 1 ? rt.control_priority - 1 : 1, rt.control_cpu};
}
[[nodiscard]] inline ThreadSpec perception_thread_spec(const RealtimeConfig& rt) {
    return {"parryd-percept", rt.perception_priority, rt.perception_cpu};
}
[[nodiscard]] inline ThreadSpec logger_thread_spec(const RealtimeConfig& rt) {
    return {"parryd-logger", 0, rt.logger_cpu};
}

// The recorder (parryd --record-frames) writes files: SCHED_OTHER beside the logger.
[[nodiscard]] inline ThreadSpec recorder_thread_spec(const RealtimeConfig& rt) {
    return {"parryd-record", 0, rt.logger_cpu};
}

// mlockall(MCL_CURRENT | MCL_FUTURE). False with `why` on failure.
[[nodiscard]] bool lock_memory(char* why, std::size_t capacity);

// Starts a thread. Creation itself failing is fatal (false, `rt_ok` untouched); a priority or
// affinity that cannot be applied leaves the thread running as SCHED_OTHER and sets `rt_ok`
// false with `why` (the caller decides: warn in --dev, refuse otherwise).
[[nodiscard]] bool start_thread(pthread_t& thread, void* (*body)(void*), void* argument, const ThreadSpec& spec,
                                bool& rt_ok, char* why, std::size_t capacity);

}  // namespace parry::daemon
