#include "daemon/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace parry::daemon {

bool lock_memory(char* why, std::size_t capacity) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    // make test's sanitizer builds: their shadow memory is terabytes of reserved address space,
    // and locking it would fault all of it in. Reported like any other mlockall failure.
    std::snprintf(why, capacity, "mlockall: not done in a sanitizer build (its shadow memory cannot be locked)");
    return false;
#else
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
    std::snprintf(why, capacity, "mlockall: %s", std::strerror(errno));
    return false;
#endif
}

bool start_thread(pthread_t& thread, void* (*body)(void*), void* argument, const ThreadSpec& spec, bool& rt_ok,
                  char* why, std::size_t capacity) {
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, spec.stack_bytes);
    const int created = pthread_create(&thread, &attr, body, argument);
    pthread_attr_destroy(&attr);
    if (created != 0) {
        std::snprintf(why, capacity, "%s: pthread_create: %s", spec.name, std::strerror(created));
        return false;
    }
    pthread_setname_np(thread, spec.name);
    rt_ok = true;
    if (spec.fifo_priority > 0) {
        sched_param param{};
        param.sched_priority = spec.fifo_priority;
        const int e = pthread_setschedparam(thread, SCHED_FIFO, &param);
        if (e != 0) {
            std::snprintf(why, capacity, "%s: SCHED_FIFO %d: %s", spec.name, spec.fifo_priority, std::strerror(e));
            rt_ok = false;
        }
    }
    {
        const long cpus = ::sysconf(_SC_NPROCESSORS_ONLN);
        const int cpu = spec.cpu == -1 ? static_cast<int>(cpus > 0 ? cpus - 1 : 0) : spec.cpu;
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        const int e = pthread_setaffinity_np(thread, sizeof set, &set);
        if (e != 0 && rt_ok) {
            std::snprintf(why, capacity, "%s: CPU affinity %d: %s", spec.name, cpu, std::strerror(e));
            rt_ok = false;
        }
    }
    return true;
}

}  // namespace parry::daemon
