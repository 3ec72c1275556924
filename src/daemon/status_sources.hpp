#pragma once
// What the status answer collects for parryctl: each module's published counters and timings,
// registered by main as it builds the modules. A module that does not run (no camera, no CAN,
// no recorder) is never registered and its counters read 0. The modules own and write them; this
// only reads (from the logger thread).
// Firmware-grade: fixed capacity, no allocation.
#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "parry/ctl_protocol.hpp"

namespace parry::daemon {

struct StatusSources {
    const CounterBoard<ctl::ControlCounters>* control = nullptr;
    const CounterBoard<ctl::EgmCounters>* egm = nullptr;
    const CounterBoard<ctl::CanCounters>* can = nullptr;
    const CounterBoard<ctl::PerceptionCounters>* perception = nullptr;
    const CounterBoard<ctl::AimCounters>* aims = nullptr;
    const CounterBoard<ctl::RecorderCounters>* recorder = nullptr;
    const CounterBoard<ctl::RecordIntakeCounters>* record_intake = nullptr;

    // In the order `parryctl stats` lists them; false when all ctl::kMaxTimings are taken.
    [[nodiscard]] bool add_timing(const TimingStat& timing);
    // The counters and timings into `out` (its other fields untouched).
    void collect(ctl::Response& out) const;

private:
    const TimingStat* timings_[ctl::kMaxTimings] = {};
    int timing_count_ = 0;
};

}  // namespace parry::daemon
