#include "sim/camera_shm_writer.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <new>
#include <thread>

namespace parry::sim {

std::unique_ptr<CameraShmWriter> CameraShmWriter::create(const std::string& name, int width, int height,
                                                         PixelFormat format, int slots, std::string& error) {
    if (width <= 0 || width % 2 != 0 || height <= 0 || slots < 1 || slots > kCameraShmMaxSlots) {
        error = "camera shm " + name + ": bad geometry (" + std::to_string(width) + "x" + std::to_string(height) +
                ", " + std::to_string(slots) + " slots)";
        return nullptr;
    }
    std::unique_ptr<CameraShmWriter> w(new CameraShmWriter());
    w->name_ = name;
    w->width_ = width;
    w->height_ = height;
    w->format_ = format;
    w->stride_ = width * bytes_per_pixel(format);
    const std::uint64_t slot_capacity = static_cast<std::uint64_t>(w->stride_) * static_cast<std::uint64_t>(height);
    w->bytes_ = camera_shm_bytes(kCameraShmDataOffset, static_cast<std::uint32_t>(slots), slot_capacity);
    ::shm_unlink(name.c_str());  // a stale segment of a crashed run
    const int fd = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
    if (fd < 0) {
        error = "camera shm " + name + ": cannot create: " + std::strerror(errno);
        return nullptr;
    }
    if (::ftruncate(fd, static_cast<off_t>(w->bytes_)) != 0) {
        error =
            "camera shm " + name + ": cannot size to " + std::to_string(w->bytes_) + " bytes: " + std::strerror(errno);
        ::close(fd);
        ::shm_unlink(name.c_str());
        return nullptr;
    }
    void* map = ::mmap(nullptr, w->bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (map == MAP_FAILED) {
        error = "camera shm " + name + ": mmap failed: " + std::strerror(errno);
        ::shm_unlink(name.c_str());
        return nullptr;
    }
    // The mapping is zero-filled; the atomics are constructed in place.
    auto* h = new (map) CameraShmHeader{};
    h->version = kCameraShmVersion;
    h->slot_count = static_cast<std::uint32_t>(slots);
    h->header_bytes = sizeof(CameraShmHeader);
    h->slot_capacity = slot_capacity;
    h->data_offset = kCameraShmDataOffset;
    std::atomic_thread_fence(std::memory_order_release);
    h->magic = kCameraShmMagic;  // last: a reader sees a complete header or none
    w->header_ = h;
    return w;
}

CameraShmWriter::~CameraShmWriter() {
    if (header_ != nullptr) ::munmap(header_, bytes_);
    ::shm_unlink(name_.c_str());
}

std::uint64_t CameraShmWriter::publish(const std::uint8_t* pixels, std::size_t bytes, double capture_time,
                                       std::uint64_t number) {
    if (bytes != static_cast<std::size_t>(stride_) * static_cast<std::size_t>(height_)) return 0;
    const std::uint64_t last = header_->published.load(std::memory_order_relaxed);
    const std::uint64_t n = number > last ? number : last + 1;
    const std::uint64_t index = (n - 1) % header_->slot_count;
    CameraShmSlot& slot = header_->slots[index];
    slot.sequence.store(2 * n - 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    slot.capture_time = capture_time;
    slot.width = static_cast<std::uint32_t>(width_);
    slot.height = static_cast<std::uint32_t>(height_);
    slot.stride = static_cast<std::uint32_t>(stride_);
    slot.format = static_cast<std::uint32_t>(format_);
    slot.bytes = bytes;
    std::memcpy(reinterpret_cast<std::uint8_t*>(header_) + header_->data_offset + index * header_->slot_capacity,
                pixels, bytes);
    slot.sequence.store(2 * n, std::memory_order_release);
    header_->published.store(n, std::memory_order_release);
    return n;
}

bool CameraShmWriter::wait_acknowledged(std::uint64_t frame, double timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (header_->acknowledged.load(std::memory_order_acquire) < frame) {
        if (std::chrono::steady_clock::now() >= deadline) return false;
        std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    return true;
}

std::uint64_t CameraShmWriter::published() const { return header_->published.load(std::memory_order_acquire); }
std::uint64_t CameraShmWriter::acknowledged() const { return header_->acknowledged.load(std::memory_order_acquire); }

}  // namespace parry::sim
