#pragma once
// The simulator's clock, shared through one POSIX shared-memory page, so that parryd can run on
// SIMULATED time when the simulated cell (build/parry-sim) runs lock-step: the simulator may run
// slower or faster than the wall clock, and parryd's own timing (EGM watchdog, streamed
// trajectory time, eq. (1) budget, perception ages) must follow the simulated world, not the wall.
//
// One writer (parry-sim), any number of readers (parryd's threads). The page holds the simulated
// time in seconds and a "sim running" flag behind a seqlock: the writer makes `sequence` odd,
// writes, makes it even again; a reader retries while it is odd or changed during its read. All
// shared fields are lock-free std::atomic, so there is no data race and no lock across processes.
//
// Semantics:
//   * time: s of simulated time since the simulation started (the time of the EgmRobot the
//     simulator is about to send / has just sent). Monotonic non-decreasing while running.
//   * running: true from the first published time until the simulator ends (then false, with
//     the final time). A reader that sees running == false must not trust time to advance.
//   * writes: once per EGM cycle (4 ms of simulated time), before the EgmRobot of that cycle is
//     sent, so the reply parryd computes for it is stamped with that cycle's time.
//
// Firmware-grade: header-only, no exceptions, no allocation, errors are values. Opening and
// mapping (shm_open, mmap) are init-time calls; read() and publish() are wait-free for the
// writer and lock-free (bounded retries) for readers, safe on real-time threads.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace parry {

inline constexpr std::uint32_t kSimClockMagic = 0x4b4c4353u;  // "SCLK" little-endian
inline constexpr std::uint32_t kSimClockVersion = 1;
// A POSIX shm name: "/" followed by up to 254 non-slash characters.
inline constexpr std::size_t kSimClockNameCapacity = 256;

struct SimClockPage {
    std::atomic<std::uint32_t> magic;      // kSimClockMagic once initialised
    std::atomic<std::uint32_t> version;    // kSimClockVersion
    std::atomic<std::uint32_t> sequence;   // seqlock: odd while the writer updates
    std::atomic<std::uint32_t> running;    // 1 while the simulator runs
    std::atomic<std::uint64_t> time_bits;  // double seconds, bit_cast
    std::atomic<std::uint64_t> cycle;      // EGM cycles published so far
};
static_assert(std::atomic<std::uint32_t>::is_always_lock_free && std::atomic<std::uint64_t>::is_always_lock_free,
              "the sim clock page needs lock-free atomics to be shared between processes");

struct SimClockReading {
    double time = 0.0;  // s, simulated
    bool running = false;
    std::uint64_t cycle = 0;
};

enum class SimClockStatus : std::uint8_t {
    kOk = 0,
    kBadName,       // not "/name" or too long
    kOpenFailed,    // shm_open failed (errno says why)
    kResizeFailed,  // ftruncate failed
    kMapFailed,     // mmap failed
    kTooSmall,      // the object is smaller than the page (not a sim clock)
    kNotAClock,     // wrong magic or version
    kBusy,          // read: the writer kept the seqlock busy for every retry
};

[[nodiscard]] constexpr const char* sim_clock_status_name(SimClockStatus status) {
    switch (status) {
        case SimClockStatus::kOk: return "ok";
        case SimClockStatus::kBadName: return "bad shm name (want /name)";
        case SimClockStatus::kOpenFailed: return "shm_open failed";
        case SimClockStatus::kResizeFailed: return "ftruncate failed";
        case SimClockStatus::kMapFailed: return "mmap failed";
        case SimClockStatus::kTooSmall: return "shared memory object too small for a sim clock";
        case SimClockStatus::kNotAClock: return "shared memory object is not a sim clock (magic/version)";
        case SimClockStatus::kBusy: return "sim clock busy (seqlock retries exhausted)";
    }
    return "unknown sim clock status";
}

namespace sim_clock_detail {
[[nodiscard]] inline bool valid_name(const char* name) {
    if (name == nullptr || name[0] != '/') return false;
    const std::size_t length = std::strlen(name);
    if (length < 2 || length >= kSimClockNameCapacity) return false;
    for (std::size_t i = 1; i < length; ++i) {
        if (name[i] == '/') return false;
    }
    return true;
}
}  // namespace sim_clock_detail

// The simulator's side: creates (or reuses) the page and publishes the time.
class SimClockWriter {
public:
    SimClockWriter() = default;
    ~SimClockWriter() { close(); }
    SimClockWriter(const SimClockWriter&) = delete;
    SimClockWriter& operator=(const SimClockWriter&) = delete;

    // Creates the shm object `name` (mode 0644), sizes it and initialises it: time 0, not running.
    [[nodiscard]] SimClockStatus create(const char* name) {
        close();
        if (!sim_clock_detail::valid_name(name)) return SimClockStatus::kBadName;
        const int fd = ::shm_open(name, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) return SimClockStatus::kOpenFailed;
        if (::ftruncate(fd, static_cast<off_t>(sizeof(SimClockPage))) != 0) {
            ::close(fd);
            return SimClockStatus::kResizeFailed;
        }
        void* map = ::mmap(nullptr, sizeof(SimClockPage), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
        ::close(fd);
        if (map == MAP_FAILED) return SimClockStatus::kMapFailed;
        page_ = static_cast<SimClockPage*>(map);
        std::strncpy(name_, name, sizeof name_ - 1);
        const std::uint32_t s = page_->sequence.load(std::memory_order_relaxed);
        page_->sequence.store((s | 1u) + 2u, std::memory_order_relaxed);  // odd: being written
        std::atomic_thread_fence(std::memory_order_release);
        page_->version.store(kSimClockVersion, std::memory_order_relaxed);
        page_->running.store(0, std::memory_order_relaxed);
        page_->time_bits.store(std::bit_cast<std::uint64_t>(0.0), std::memory_order_relaxed);
        page_->cycle.store(0, std::memory_order_relaxed);
        page_->magic.store(kSimClockMagic, std::memory_order_relaxed);
        page_->sequence.store((s | 1u) + 3u, std::memory_order_release);  // even: stable
        return SimClockStatus::kOk;
    }

    // Publishes the simulated time of the cycle about to run.
    void publish(double time, bool running, std::uint64_t cycle) {
        if (page_ == nullptr) return;
        const std::uint32_t s = page_->sequence.load(std::memory_order_relaxed);
        page_->sequence.store(s + 1u, std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_release);
        page_->time_bits.store(std::bit_cast<std::uint64_t>(time), std::memory_order_relaxed);
        page_->running.store(running ? 1u : 0u, std::memory_order_relaxed);
        page_->cycle.store(cycle, std::memory_order_relaxed);
        page_->sequence.store(s + 2u, std::memory_order_release);
    }

    [[nodiscard]] bool is_open() const { return page_ != nullptr; }

    // Unmaps; with `unlink` also removes the name (the simulator does so when it ends).
    void close(bool unlink = false) {
        if (page_ == nullptr) return;
        ::munmap(page_, sizeof(SimClockPage));
        page_ = nullptr;
        if (unlink) ::shm_unlink(name_);
        name_[0] = '\0';
    }

private:
    SimClockPage* page_ = nullptr;
    char name_[kSimClockNameCapacity] = {};
};

// parryd's side: maps the page read-only and reads consistent snapshots.
class SimClockReader {
public:
    SimClockReader() = default;
    ~SimClockReader() { close(); }
    SimClockReader(const SimClockReader&) = delete;
    SimClockReader& operator=(const SimClockReader&) = delete;

    [[nodiscard]] SimClockStatus open(const char* name) {
        close();
        if (!sim_clock_detail::valid_name(name)) return SimClockStatus::kBadName;
        const int fd = ::shm_open(name, O_RDONLY | O_CLOEXEC, 0);
        if (fd < 0) return SimClockStatus::kOpenFailed;
        struct stat st {};
        if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(sizeof(SimClockPage))) {
            ::close(fd);
            return SimClockStatus::kTooSmall;
        }
        void* map = ::mmap(nullptr, sizeof(SimClockPage), PROT_READ, MAP_SHARED, fd, 0);
        ::close(fd);
        if (map == MAP_FAILED) return SimClockStatus::kMapFailed;
        page_ = static_cast<const SimClockPage*>(map);
        if (page_->magic.load(std::memory_order_acquire) != kSimClockMagic ||
            page_->version.load(std::memory_order_relaxed) != kSimClockVersion) {
            close();
            return SimClockStatus::kNotAClock;
        }
        return SimClockStatus::kOk;
    }

    // A consistent snapshot. kBusy only if the writer was mid-update on every one of
    // `max_retries` attempts (it updates a few words once per 4 ms, so this means it died
    // mid-write or the reader was preempted in every attempt).
    [[nodiscard]] SimClockStatus read(SimClockReading& out, int max_retries = 1000) const {
        if (page_ == nullptr) return SimClockStatus::kNotAClock;
        for (int attempt = 0; attempt < max_retries; ++attempt) {
            const std::uint32_t before = page_->sequence.load(std::memory_order_acquire);
            if ((before & 1u) != 0) continue;
            const std::uint64_t bits = page_->time_bits.load(std::memory_order_relaxed);
            const std::uint32_t running = page_->running.load(std::memory_order_relaxed);
            const std::uint64_t cycle = page_->cycle.load(std::memory_order_relaxed);
            std::atomic_thread_fence(std::memory_order_acquire);
            if (page_->sequence.load(std::memory_order_relaxed) != before) continue;
            out.time = std::bit_cast<double>(bits);
            out.running = running != 0;
            out.cycle = cycle;
            return SimClockStatus::kOk;
        }
        return SimClockStatus::kBusy;
    }

    [[nodiscard]] bool is_open() const { return page_ != nullptr; }

    void close() {
        if (page_ == nullptr) return;
        ::munmap(const_cast<SimClockPage*>(page_), sizeof(SimClockPage));
        page_ = nullptr;
    }

private:
    const SimClockPage* page_ = nullptr;
};

}  // namespace parry
