#pragma once
// A module's counters as the other threads see them (PX4's way: a module owns its counters and
// nobody else writes them). The module counts in its own plain copy (ctl::ControlCounters, ...)
// and publishes it here at the end of its cycle; any thread reads, e.g. the status answer for
// parryctl. Every 64-bit word is a relaxed atomic, so a reader sees each counter whole, from the
// newest publication or the one before it, never torn; two counters may be a cycle apart.
// Firmware-grade: no allocation, no locks, one writer.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace parry::daemon {

template <typename Counters>
class CounterBoard {
    static_assert(std::is_trivially_copyable_v<Counters> && sizeof(Counters) % sizeof(std::uint64_t) == 0,
                  "counters are plain 64-bit words");
    static constexpr std::size_t kWords = sizeof(Counters) / sizeof(std::uint64_t);

public:
    // The owning module's thread only.
    void publish(const Counters& counters) {
        std::uint64_t words[kWords];
        std::memcpy(words, &counters, sizeof counters);
        for (std::size_t i = 0; i < kWords; ++i) words_[i].store(words[i], std::memory_order_relaxed);
    }

    [[nodiscard]] Counters read() const {
        std::uint64_t words[kWords];
        for (std::size_t i = 0; i < kWords; ++i) words[i] = words_[i].load(std::memory_order_relaxed);
        Counters counters;
        std::memcpy(&counters, words, sizeof counters);
        return counters;
    }

private:
    std::atomic<std::uint64_t> words_[kWords] = {};
};

}  // namespace parry::daemon
