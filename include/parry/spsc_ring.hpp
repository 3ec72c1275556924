#pragma once
// A single-producer/single-consumer lock-free ring of fixed capacity: one thread calls try_push,
// one other thread calls try_pop; neither ever blocks nor allocates. Used for the hand-offs
// between the real-time threads and the logger (transition log, log lines, flight records).
//
// Free-running 64-bit indices: `tail_` is written only by the producer, `head_` only by the
// consumer. The producer publishes a slot with a release store of `tail_`, the consumer sees it
// with an acquire load; symmetrically for freeing a slot through `head_`. Capacity is a power of
// two so the slot is index & (Capacity - 1). Firmware-grade.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace parry {

template <typename T, std::size_t Capacity>
class SpscRing {
    static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two >= 2");
    static_assert(std::is_nothrow_copy_assignable_v<T> && std::is_nothrow_default_constructible_v<T>,
                  "elements are copied in and out of preallocated slots");

public:
    static constexpr std::size_t kCapacity = Capacity;

    // Producer only. False (and nothing stored) when the ring is full.
    [[nodiscard]] bool try_push(const T& value) noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
        if (tail - cached_head_ >= Capacity) {
            cached_head_ = head_.load(std::memory_order_acquire);
            if (tail - cached_head_ >= Capacity) return false;
        }
        slots_[tail & kMask] = value;
        tail_.store(tail + 1, std::memory_order_release);
        return true;
    }

    // Consumer only. False (and `out` untouched) when the ring is empty.
    [[nodiscard]] bool try_pop(T& out) noexcept {
        const std::uint64_t head = head_.load(std::memory_order_relaxed);
        if (head == cached_tail_) {
            cached_tail_ = tail_.load(std::memory_order_acquire);
            if (head == cached_tail_) return false;
        }
        out = slots_[head & kMask];
        head_.store(head + 1, std::memory_order_release);
        return true;
    }

    // Either side; a snapshot that may be stale by the time it is used.
    [[nodiscard]] std::size_t size_approx() const noexcept {
        const std::uint64_t tail = tail_.load(std::memory_order_acquire);
        const std::uint64_t head = head_.load(std::memory_order_acquire);
        return tail >= head ? static_cast<std::size_t>(tail - head) : 0;
    }
    [[nodiscard]] bool empty_approx() const noexcept { return size_approx() == 0; }
    [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

private:
    static constexpr std::uint64_t kMask = Capacity - 1;
    // Producer side and consumer side on separate cache lines (no false sharing).
    alignas(64) std::atomic<std::uint64_t> tail_{0};
    std::uint64_t cached_head_ = 0;  // producer's last view of head_
    alignas(64) std::atomic<std::uint64_t> head_{0};
    std::uint64_t cached_tail_ = 0;  // consumer's last view of tail_
    alignas(64) T slots_[Capacity]{};
};

}  // namespace parry
