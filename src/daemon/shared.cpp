#include "daemon/shared.hpp"

#include <bit>
#include <cstdarg>
#include <cstdio>

namespace parry::daemon {

bool log_text(LogRing& ring, LogLevel level, double time, const char* format, ...) {
    LogRecord r;
    r.kind = LogKind::kText;
    r.level = level;
    r.time = time;
    va_list args;
    va_start(args, format);
    std::vsnprintf(r.text, sizeof r.text, format, args);
    va_end(args);
    return ring.try_push(r);
}

void TimingStat::record(std::uint64_t ns) {
    // Single writer: plain read-modify-write through relaxed loads and stores.
    if (ns < min_.load(std::memory_order_relaxed)) min_.store(ns, std::memory_order_relaxed);
    if (ns > max_.load(std::memory_order_relaxed)) max_.store(ns, std::memory_order_relaxed);
    int bin = ns <= 1 ? 0 : 63 - std::countl_zero(ns);
    if (bin >= ctl::kHistogramBins) bin = ctl::kHistogramBins - 1;
    bins_[bin].store(bins_[bin].load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

void LiveTracks::publish(const LiveTrack* tracks, int count) {
    constexpr auto r = std::memory_order_relaxed;
    if (count > kCapacity) count = kCapacity;
    const std::uint32_t begin = sequence_.load(r) + 1;
    sequence_.store(begin, r);
    std::atomic_thread_fence(std::memory_order_release);
    count_.store(count, r);
    for (int i = 0; i < count; ++i) {
        slots_[i].id.store(tracks[i].id, r);
        slots_[i].confirmed.store(tracks[i].confirmed, r);
        slots_[i].aimed.store(tracks[i].aimed, r);
        slots_[i].frames.store(tracks[i].frames, r);
        slots_[i].reaches_inner.store(tracks[i].reaches_inner, r);
    }
    sequence_.store(begin + 1, std::memory_order_release);
}

bool LiveTracks::read(LiveTrack* tracks, int& count) const {
    constexpr auto r = std::memory_order_relaxed;
    for (int attempt = 0; attempt < 100; ++attempt) {
        const std::uint32_t begin = sequence_.load(std::memory_order_acquire);
        if ((begin & 1u) != 0) continue;
        count = count_.load(r);
        for (int i = 0; i < count; ++i) {
            tracks[i].id = slots_[i].id.load(r);
            tracks[i].confirmed = slots_[i].confirmed.load(r);
            tracks[i].aimed = slots_[i].aimed.load(r);
            tracks[i].frames = slots_[i].frames.load(r);
            tracks[i].reaches_inner = slots_[i].reaches_inner.load(r);
        }
        std::atomic_thread_fence(std::memory_order_acquire);
        if (sequence_.load(r) == begin) return true;
    }
    count = 0;
    return false;
}

void TimingStat::summarize(ctl::TimingSummary& out) const {
    std::snprintf(out.name, sizeof out.name, "%s", name_);
    std::uint64_t total = 0;
    for (int i = 0; i < ctl::kHistogramBins; ++i) {
        out.bins[i] = bins_[i].load(std::memory_order_relaxed);
        total += out.bins[i];
    }
    out.count = total;
    out.min_ns = total > 0 ? min_.load(std::memory_order_relaxed) : 0;
    out.max_ns = max_.load(std::memory_order_relaxed);
    out.median_ns = 0;
    std::uint64_t seen = 0;
    for (int i = 0; i < ctl::kHistogramBins && total > 0; ++i) {
        if (2 * (seen + out.bins[i]) >= total) {
            // Linear inside the median's bin [2^i, 2^(i+1)).
            const double low = i == 0 ? 0.0 : static_cast<double>(1ull << i);
            const double width = i == 0 ? 2.0 : low;
            const double into =
                (0.5 * static_cast<double>(total) - static_cast<double>(seen)) / static_cast<double>(out.bins[i]);
            out.median_ns = static_cast<std::uint64_t>(low + width * into);
            if (out.median_ns < out.min_ns) out.median_ns = out.min_ns;
            if (out.median_ns > out.max_ns) out.median_ns = out.max_ns;
            break;
        }
        seen += out.bins[i];
    }
}

const char* log_level_name(LogLevel level) {
    switch (level) {
        case LogLevel::kInfo: return "info";
        case LogLevel::kNotice: return "notice";
        case LogLevel::kWarning: return "warning";
        case LogLevel::kError: return "error";
    }
    return "info";
}

}  // namespace parry::daemon
