#pragma once
// The non-real-time logger/recorder/ctl module. Each Run() (paced by a 10 ms poll of the ctl
// socket):
//   * answers parryctl requests (status / stats / clear-fault) on the Unix datagram socket;
//   * drains the preallocated SPSC rings of the control and perception modules and the state
//     machine's transition log, writing each record to stderr as one journald-friendly line
//     `parryd[PID]: <level> <message>`;
//   * writes the per-intercept flight record DIR/intercept-NNNN.txt (prediction, budget,
//     every streamed setpoint, outcome), closed by the trailer line `end lines N crc32c X` (N
//     lines before it, X the CRC-32C of every byte before it) and fsync'ed with its directory
//     when the intercept ends: a record without a valid trailer is partial (parryd died while
//     writing it; `parryctl records DIR` tells). Numbers continue after the highest record already
//     in DIR, and a record is never overwritten (O_EXCL), so a restart loses nothing;
//   * re-verifies the mapped table's checksums every [realtime] table_check_period: a table
//     changed under parryd (a corrupted slot) clears Handoffs::table_valid, and the control
//     thread faults (table-invalid);
//   * keeps systemd informed (WATCHDOG=1 while the control loop makes progress, STATUS=).
// Only this thread does file and socket I/O besides the EGM socket of the control thread.
#include <cstddef>
#include <cstdint>

#include "control/state_machine.hpp"
#include "daemon/shared.hpp"
#include "daemon/status_sources.hpp"
#include "daemon/systemd_notify.hpp"
#include "parry/table_loader.hpp"

namespace parry::daemon {

class LoggerModule {
public:
    // `sources`: the modules' counters and timings the status answer collects (they must
    // outlive this; registered before Run() starts).
    LoggerModule(Handoffs& handoffs, const StatusSources& sources, control::TransitionLog& transitions,
                 LogRing& control_log, LogRing& perception_log, SampleRing& samples);
    ~LoggerModule();
    LoggerModule(const LoggerModule&) = delete;
    LoggerModule& operator=(const LoggerModule&) = delete;

    // Binds the ctl socket (an existing socket file is replaced), mode 0660: parryd's user and
    // group may command it, nobody else may send to it at all. False with `why` set.
    [[nodiscard]] bool open_ctl(const char* path, char* why, std::size_t why_capacity);
    // Where flight records go (nullptr: none). The directory must exist; its highest record
    // number is read here (init time), new records continue from it.
    void set_record_dir(const char* dir);
    // A further log source (drained after the control records). Init time only.
    void add_log(LogRing& ring);
    // Re-verify `table` (as loaded for `cell_hash`) every `period` s.
    void watch_table(const TableView& table, std::uint64_t cell_hash, double period);
    void set_notifier(SystemdNotifier& notifier) { notifier_ = &notifier; }
    void Run();
    // Drains what is left (at shutdown).
    void flush();

    // Immediate line from any thread before the loop starts (init messages).
    static void line(LogLevel level, const char* format, ...) __attribute__((format(printf, 2, 3)));

private:
    void serve_ctl();
    void drain();
    void check_table(double now);
    void keep_systemd_informed(double now);
    void write_record(const LogRecord& r);
    void write_transition(const control::TransitionRecord& t);
    void drain_samples(std::uint64_t up_to);
    void record_printf(const char* format, ...) __attribute__((format(printf, 2, 3)));

    Handoffs& handoffs_;
    const StatusSources& sources_;
    control::TransitionLog& transitions_;
    LogRing& control_log_;
    LogRing& perception_log_;
    SampleRing& samples_;
    static constexpr int kMaxExtraLogs = 4;
    LogRing* extra_logs_[kMaxExtraLogs] = {};
    int extra_log_count_ = 0;
    const TableView* table_ = nullptr;
    std::uint64_t table_hash_ = 0;
    double table_period_ = 0.0;
    double next_table_check_ = 0.0;
    std::uint64_t table_checks_ = 0;
    SystemdNotifier* notifier_ = nullptr;
    double next_watchdog_ = 0.0;
    std::uint64_t watchdog_cycles_ = 0;
    std::uint8_t notified_state_ = 0xFF;
    int ctl_fd_ = -1;
    char ctl_path_[108] = {};
    const char* record_dir_ = nullptr;
    int record_fd_ = -1;
    std::uint64_t record_intercept_ = 0;
    std::uint64_t record_base_ = 0;  // the highest record number in the directory at start
    std::uint32_t record_crc_ = 0;   // CRC-32C state over the record so far
    std::uint64_t record_lines_ = 0;
    char last_prediction_[160] = {};
};

}  // namespace parry::daemon
