#pragma once
// The CAN module, run by its own real-time thread: the safety PLC's side of parryd.
// Each Run() waits on the bus until the next PARRY_STATUS is due (10 ms, 100 Hz), then
//   * drains every received frame: valid PARRY_COMMANDs publish Enable/EStop and their time into
//     Handoffs::can (the control thread judges freshness against [can] enable_timeout);
//     a FaultReset 0→1 edge is a clear-fault request, like `parryctl clear-fault`;
//     frames failing the checks (id, DLC, checksum, repeated counter) are counted and logged;
//   * sends the PARRY_STATUS heartbeat (state, fault bits, counter) on its 10 ms schedule;
//   * sends the PARRY_THROW_RESULTs the control thread queued.
// The frames are board/parry.dbc's, coded by include/parry/can_frames.hpp. The file descriptor is
// a raw CAN socket or the unix: test bus (include/parry/can_link.hpp): the same reads and writes.
// No allocation, no file I/O; log lines go to an SPSC ring the logger drains.
#include <cstddef>
#include <cstdint>

#include "daemon/counter_board.hpp"
#include "daemon/shared.hpp"
#include "parry/can_frames.hpp"
#include "parry/can_link.hpp"
#include "parry/cell_config.hpp"

namespace parry::daemon {

class CanModule {
public:
    // The heartbeat reports from the control thread's counters and its EGM link's.
    CanModule(const CanConfig& config, Handoffs& handoffs, ThrowResultRing& results,
              const CounterBoard<ctl::ControlCounters>& control, const CounterBoard<ctl::EgmCounters>& egm);
    ~CanModule();
    CanModule(const CanModule&) = delete;
    CanModule& operator=(const CanModule&) = delete;

    // Opens the configured interface (init time). On failure `why` says which and why.
    [[nodiscard]] can::LinkResult open(char* why, std::size_t why_capacity);
    [[nodiscard]] bool is_open() const { return fd_ >= 0; }
    void Run();

    [[nodiscard]] LogRing& log() { return log_; }
    [[nodiscard]] const CounterBoard<ctl::CanCounters>& counters() const { return board_; }

private:
    void receive(double now);
    void handle(const can_frame& frame, double now);
    void send_status(double now);
    void send(const can_frame& frame);

    CanConfig config_;
    Handoffs& handoffs_;
    ThrowResultRing& results_;
    const CounterBoard<ctl::ControlCounters>& control_;
    const CounterBoard<ctl::EgmCounters>& egm_;
    LogRing log_;
    int fd_ = -1;
    bool bus_lost_ = false;
    double next_status_ = 0.0;
    std::uint8_t status_counter_ = 0;
    can::CounterMonitor command_counter_;
    bool fault_reset_ = false;
    bool estop_ = false;
    ctl::CanCounters counters_;  // published to board_ at the end of every Run()
    CounterBoard<ctl::CanCounters> board_;
};

// What PARRY_STATUS says for a state-machine state (and the fault that latched it).
[[nodiscard]] can::State can_state(std::uint8_t control_state, std::uint8_t fault_cause, bool enabled);
[[nodiscard]] std::uint16_t can_fault_bits(std::uint8_t fault_cause);

}  // namespace parry::daemon
