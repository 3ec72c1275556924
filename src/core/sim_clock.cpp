// The simulator's clock page of include/parry/sim_clock.hpp: creating, mapping, the seqlock.
#include "parry/sim_clock.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cstring>

namespace parry {

namespace {
bool valid_name(const char* name) {
    if (name == nullptr || name[0] != '/') return false;
    const std::size_t length = std::strlen(name);
    if (length < 2 || length >= kSimClockNameCapacity) return false;
    for (std::size_t i = 1; i < length; ++i) {
        if (name[i] == '/') return false;
    }
    return true;
}
}  // namespace

const char* sim_clock_status_name(SimClockStatus status) {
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

SimClockStatus SimClockWriter::create(const char* name) {
    close();
    if (!valid_name(name)) return SimClockStatus::kBadName;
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

void SimClockWriter::publish(double time, bool running, std::uint64_t cycle) {
    if (page_ == nullptr) return;
    const std::uint32_t s = page_->sequence.load(std::memory_order_relaxed);
    page_->sequence.store(s + 1u, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    page_->time_bits.store(std::bit_cast<std::uint64_t>(time), std::memory_order_relaxed);
    page_->running.store(running ? 1u : 0u, std::memory_order_relaxed);
    page_->cycle.store(cycle, std::memory_order_relaxed);
    page_->sequence.store(s + 2u, std::memory_order_release);
}

void SimClockWriter::close(bool unlink) {
    if (page_ == nullptr) return;
    ::munmap(page_, sizeof(SimClockPage));
    page_ = nullptr;
    if (unlink) ::shm_unlink(name_);
    name_[0] = '\0';
}

SimClockStatus SimClockReader::open(const char* name) {
    close();
    if (!valid_name(name)) return SimClockStatus::kBadName;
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

SimClockStatus SimClockReader::read(SimClockReading& out, int max_retries) const {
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

void SimClockReader::close() {
    if (page_ == nullptr) return;
    ::munmap(const_cast<SimClockPage*>(page_), sizeof(SimClockPage));
    page_ = nullptr;
}

}  // namespace parry
