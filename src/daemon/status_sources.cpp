#include "daemon/status_sources.hpp"

namespace parry::daemon {

namespace {

template <typename Counters>
Counters read_or_zero(const CounterBoard<Counters>* board) {
    return board != nullptr ? board->read() : Counters{};
}

}  // namespace

bool StatusSources::add_timing(const TimingStat& timing) {
    if (timing_count_ >= ctl::kMaxTimings) return false;
    timings_[timing_count_++] = &timing;
    return true;
}

void StatusSources::collect(ctl::Response& out) const {
    out.control = read_or_zero(control);
    out.egm = read_or_zero(egm);
    out.can = read_or_zero(can);
    out.perception = read_or_zero(perception);
    out.aims = read_or_zero(aims);
    out.recorder = read_or_zero(recorder);
    out.record_intake = read_or_zero(record_intake);
    out.timing_count = timing_count_;
    for (int i = 0; i < timing_count_; ++i) timings_[i]->summarize(out.timings[i]);
}

}  // namespace parry::daemon
