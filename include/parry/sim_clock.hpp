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
// Firmware-grade: no exceptions, no allocation, errors are values. Opening and
// mapping (shm_open, mmap) are init-time calls; read() and publish() are wait-free for the
// writer and lock-free (bounded retries) for readers, safe on real-time threads.
#include <atomic>
#include <cstddef>
#include <cstdint>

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

[[nodiscard]] const char* sim_clock_status_name(SimClockStatus status);

// The simulator's side: creates (or reuses) the page and publishes the time.
class SimClockWriter {
public:
    SimClockWriter() = default;
    ~SimClockWriter() { close(); }
    SimClockWriter(const SimClockWriter&) = delete;
    SimClockWriter& operator=(const SimClockWriter&) = delete;

    // Creates the shm object `name` (mode 0644), sizes it and initialises it: time 0, not running.
    [[nodiscard]] SimClockStatus create(const char* name);

    // Publishes the simulated time of the cycle about to run.
    void publish(double time, bool running, std::uint64_t cycle);

    [[nodiscard]] bool is_open() const { return page_ != nullptr; }

    // Unmaps; with `unlink` also removes the name (the simulator does so when it ends).
    void close(bool unlink = false);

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

    [[nodiscard]] SimClockStatus open(const char* name);

    // A consistent snapshot. kBusy only if the writer was mid-update on every one of
    // `max_retries` attempts (it updates a few words once per 4 ms, so this means it died
    // mid-write or the reader was preempted in every attempt).
    [[nodiscard]] SimClockStatus read(SimClockReading& out, int max_retries = 1000) const;

    [[nodiscard]] bool is_open() const { return page_ != nullptr; }

    void close();

private:
    const SimClockPage* page_ = nullptr;
};

}  // namespace parry
