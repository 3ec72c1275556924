#pragma once
// The names `parryctl status` prints for parryd's counters (include/parry/ctl_protocol.hpp),
// one table per module, in the order it prints them. The integration tests and the e2e bench
// read these names.
#include <cstddef>
#include <cstdint>

#include "parry/ctl_protocol.hpp"

namespace parry::ctl {

template <typename Counters>
struct CounterName {
    const char* name;
    std::uint64_t Counters::*field;
};
inline constexpr CounterName<ControlCounters> kControlCounterNames[] = {
    {"cycles", &ControlCounters::cycles},
    {"transitions", &ControlCounters::transitions},
    {"intercepts-committed", &ControlCounters::intercepts_committed},
    {"intercepts-completed", &ControlCounters::intercepts_completed},
    {"intercepts-skipped", &ControlCounters::intercepts_skipped},
    {"intercepts-by-alternative", &ControlCounters::intercepts_by_alternative},
    {"aims-refused-by-control", &ControlCounters::aims_refused},
    {"faults", &ControlCounters::faults},
    {"safety-clamps", &ControlCounters::safety_clamps},
    {"log-dropped", &ControlCounters::log_dropped},
    {"egm-timeouts", &ControlCounters::egm_timeouts},
    {"cycle-overruns", &ControlCounters::cycle_overruns},
};
inline constexpr CounterName<EgmCounters> kEgmCounterNames[] = {
    {"egm-received", &EgmCounters::received},
    {"egm-replied", &EgmCounters::replied},
    {"egm-dropped-foreign", &EgmCounters::dropped_foreign},
    {"egm-dropped-truncated", &EgmCounters::dropped_truncated},
    {"egm-dropped-malformed", &EgmCounters::dropped_malformed},
    {"egm-stale-drained", &EgmCounters::stale_drained},
    {"egm-dropped-old", &EgmCounters::dropped_old},
    {"egm-send-errors", &EgmCounters::send_errors},
    {"egm-receive-errors", &EgmCounters::receive_errors},
};
inline constexpr CounterName<CanCounters> kCanCounterNames[] = {
    {"can-received", &CanCounters::received}, {"can-invalid", &CanCounters::invalid},
    {"can-repeated", &CanCounters::repeated}, {"can-lost", &CanCounters::lost},
    {"can-sent", &CanCounters::sent},         {"can-send-errors", &CanCounters::send_errors},
};
inline constexpr CounterName<PerceptionCounters> kPerceptionCounterNames[] = {
    {"camera-frames", &PerceptionCounters::camera_frames},
    {"camera-frames-dropped", &PerceptionCounters::camera_frames_dropped},
    {"camera-frames-frozen", &PerceptionCounters::camera_frames_frozen},
    {"camera-frames-stale", &PerceptionCounters::camera_frames_stale},
    {"camera-frames-off-clock", &PerceptionCounters::camera_frames_off_clock},
    {"camera-time-jumps", &PerceptionCounters::camera_time_jumps},
    {"camera-clock-steps", &PerceptionCounters::camera_clock_steps},
    {"tracks-started", &PerceptionCounters::tracks_started},
    {"tracks-confirmed", &PerceptionCounters::tracks_confirmed},
    {"tracks-overflow", &PerceptionCounters::tracks_overflow},
    {"detections-overflow", &PerceptionCounters::detections_overflow},
    {"commits-confident", &PerceptionCounters::commits_confident},
    {"commits-covers", &PerceptionCounters::commits_covers},
    {"commits-deadline", &PerceptionCounters::commits_deadline},
    {"commits-last-view", &PerceptionCounters::commits_last_view},
    {"commits-would-miss", &PerceptionCounters::commits_would_miss},
};
inline constexpr CounterName<AimCounters> kAimCounterNames[] = {
    {"aims-first", &AimCounters::first},
    {"aims-reaim", &AimCounters::reaim},
    {"aims-outliers-ignored", &AimCounters::outliers_ignored},
    {"aims-refused-certification", &AimCounters::refused_certification},
    {"aims-too-late", &AimCounters::too_late},
};
inline constexpr CounterName<RecorderCounters> kRecorderCounterNames[] = {
    {"record-frames", &RecorderCounters::frames},
    {"record-tracks", &RecorderCounters::tracks},
    {"record-write-failures", &RecorderCounters::write_failures},
};
inline constexpr CounterName<RecordIntakeCounters> kRecordIntakeCounterNames[] = {
    {"record-frames-lost", &RecordIntakeCounters::frames_lost},
    {"record-tracks-missed", &RecordIntakeCounters::tracks_missed},
};

// Every counter has a name: each table has as many entries as its struct has words (the unit
// test checks that no two entries name the same field).
template <typename Counters, std::size_t N>
constexpr bool names_every_counter(const CounterName<Counters> (&)[N]) {
    return N * sizeof(std::uint64_t) == sizeof(Counters);
}
static_assert(names_every_counter(kControlCounterNames) && names_every_counter(kEgmCounterNames) &&
              names_every_counter(kCanCounterNames) && names_every_counter(kPerceptionCounterNames) &&
              names_every_counter(kAimCounterNames) && names_every_counter(kRecorderCounterNames) &&
              names_every_counter(kRecordIntakeCounterNames));

}  // namespace parry::ctl
