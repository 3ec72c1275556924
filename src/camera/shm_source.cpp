#include "camera/shm_source.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "parry/monotonic_clock.hpp"

namespace parry::camera {
namespace {
constexpr double kIdentityCheckPeriod = 1.0;  // s without a frame between checks of the name
}  // namespace

CameraStatus ShmSource::open(const char* name) {
    close();
    std::snprintf(name_, sizeof name_, "%s", name);
    ErrorText e;
    const int fd = ::shm_open(name, O_RDWR, 0);
    if (fd < 0) {
        e.set("camera shm %s: cannot open: %s (is the simulated cell running? [camera] shm_name)", name_,
              std::strerror(errno));
        return fail(CameraStatus::kDeviceError, e);
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(kCameraShmDataOffset)) {
        ::close(fd);
        e.set("camera shm %s: %lld bytes, smaller than its header", name_, static_cast<long long>(st.st_size));
        return fail(CameraStatus::kCorrupt, e);
    }
    void* map = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (map == MAP_FAILED) {
        e.set("camera shm %s: mmap failed: %s", name_, std::strerror(errno));
        return fail(CameraStatus::kDeviceError, e);
    }
    header_ = static_cast<CameraShmHeader*>(map);
    mapped_bytes_ = static_cast<std::size_t>(st.st_size);
    device_ = static_cast<unsigned long long>(st.st_dev);
    inode_ = static_cast<unsigned long long>(st.st_ino);
    next_identity_check_ = monotonic_now() + kIdentityCheckPeriod;
    const CameraShmHeader& h = *header_;
    if (!read_camera_shm_layout(h, mapped_bytes_, layout_)) {
        e.set(
            "camera shm %s: not a parry camera segment of version %u (magic %08x, version %u, %u slots of %llu "
            "bytes at offset %llu in %zu)",
            name_, kCameraShmVersion, h.magic, h.version, h.slot_count,
            static_cast<unsigned long long>(h.slot_capacity), static_cast<unsigned long long>(h.data_offset),
            mapped_bytes_);
        close();
        return fail(CameraStatus::kCorrupt, e);
    }
    last_ = 0;
    return CameraStatus::kOk;
}

CameraStatus ShmSource::next(StereoFrameView& frame, double timeout) {
    ErrorText e;
    if (header_ == nullptr) {
        e.set("camera shm %s: next() before a successful open()", name_);
        return fail(CameraStatus::kNotOpen, e);
    }
    const double deadline = monotonic_now() + timeout;
    for (;;) {
        const std::uint64_t n = header_->published.load(std::memory_order_acquire);
        if (n > last_) {
            const std::uint64_t index = (n - 1) % layout_.slot_count;
            const CameraShmSlot& slot = header_->slots[index];
            if (slot.sequence.load(std::memory_order_acquire) == 2 * n) {
                const CameraShmFrameInfo info = read_camera_shm_frame(slot);
                std::atomic_thread_fence(std::memory_order_acquire);
                const bool copied_whole = slot.sequence.load(std::memory_order_relaxed) == 2 * n;
                if (copied_whole && !camera_shm_frame_valid(info, layout_.slot_capacity)) {
                    e.set("camera shm %s: frame %llu has format %u, %ux%u, stride %u, %llu bytes, time %g: damaged",
                          name_, static_cast<unsigned long long>(n), info.format, info.width, info.height, info.stride,
                          static_cast<unsigned long long>(info.bytes), info.capture_time);
                    return fail(CameraStatus::kCorrupt, e);
                }
                if (copied_whole) {
                    frame.data = reinterpret_cast<const std::uint8_t*>(header_) + layout_.data_offset +
                                 index * layout_.slot_capacity;
                    frame.width = static_cast<int>(info.width);
                    frame.height = static_cast<int>(info.height);
                    frame.stride = static_cast<int>(info.stride);
                    frame.format = static_cast<PixelFormat>(info.format);
                    frame.capture_time = info.capture_time;
                    frame.sequence = n;
                    last_ = n;
                    return CameraStatus::kOk;
                }
            }
            // Being written (or overwritten while its fields were copied): retry below, and a
            // writer that never finishes a slot ends in a timeout rather than a busy loop.
        }
        const double now = monotonic_now();
        if (now >= next_identity_check_) {
            next_identity_check_ = now + kIdentityCheckPeriod;
            if (!still_the_mapped_segment()) {
                char name[sizeof name_];
                std::snprintf(name, sizeof name, "%s", name_);
                const CameraStatus reopened = open(name);
                if (reopened != CameraStatus::kOk) return reopened;
                e.set("camera shm %s: its writer made a new segment: following that one", name_);
                return fail(CameraStatus::kReplaced, e);
            }
        }
        if (now >= deadline) return CameraStatus::kTimeout;
        timespec pause{0, 100000};
        nanosleep(&pause, nullptr);
    }
}

bool ShmSource::still_the_mapped_segment() const {
    const int fd = ::shm_open(name_, O_RDONLY, 0);
    if (fd < 0) return true;
    struct stat st {};
    const bool same = ::fstat(fd, &st) != 0 || (static_cast<unsigned long long>(st.st_dev) == device_ &&
                                                static_cast<unsigned long long>(st.st_ino) == inode_);
    ::close(fd);
    return same;
}

bool ShmSource::intact(const StereoFrameView& frame) const {
    if (header_ == nullptr || frame.sequence == 0) return false;
    std::atomic_thread_fence(std::memory_order_acquire);
    return header_->slots[(frame.sequence - 1) % layout_.slot_count].sequence.load(std::memory_order_relaxed) ==
           2 * frame.sequence;
}

void ShmSource::done(const StereoFrameView& frame) {
    if (header_ != nullptr) header_->acknowledged.store(frame.sequence, std::memory_order_release);
}

void ShmSource::close() {
    if (header_ != nullptr) ::munmap(header_, mapped_bytes_);
    header_ = nullptr;
    mapped_bytes_ = 0;
    layout_ = CameraShmLayout{};
}

}  // namespace parry::camera
