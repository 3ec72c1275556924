#include "daemon/can_module.hpp"

#include <poll.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "control/state_machine.hpp"

namespace parry::daemon {

namespace {
constexpr double kStatusPeriod = can::kStatusPeriodMs * 1e-3;
constexpr int kMaxFramesPerRun = 64;  // a babbling bus must not starve the heartbeat
}  // namespace

can::State can_state(std::uint8_t control_state, std::uint8_t fault_cause, bool enabled) {
    using control::State;
    switch (static_cast<State>(control_state)) {
        case State::kBoot: return can::State::kBoot;
        case State::kIdle:
        case State::kTracking: return enabled ? can::State::kReady : can::State::kIdle;
        case State::kExecuting:
        case State::kHold: return can::State::kIntercepting;
        case State::kReturning: return can::State::kReturning;
        case State::kFault:
            return static_cast<control::Cause>(fault_cause) == control::Cause::kEstop ? can::State::kEStop
                                                                                      : can::State::kFault;
    }
    return can::State::kFault;
}

std::uint16_t can_fault_bits(std::uint8_t fault_cause) {
    using control::Cause;
    switch (static_cast<Cause>(fault_cause)) {
        case Cause::kEstop: return can::fault::kEStopInput;
        case Cause::kCanEnableLost: return can::fault::kCommandTimeout;
        case Cause::kTableInvalid: return can::fault::kTableInvalid;
        case Cause::kRobotNotReady: return can::fault::kEgmState;
        case Cause::kEgmWatchdog: return can::fault::kEgmTimeout;
        case Cause::kCycleOverrun: return can::fault::kCycleOverrun;
        case Cause::kSafetyFilter: return can::fault::kJointLimit;
        case Cause::kPerceptionStalled: return can::fault::kCameraLost;
        default: return 0;
    }
}

CanModule::CanModule(const CanConfig& config, Handoffs& handoffs, ThrowResultRing& results,
                     const CounterBoard<ctl::ControlCounters>& control, const CounterBoard<ctl::EgmCounters>& egm)
    : config_(config), handoffs_(handoffs), results_(results), control_(control), egm_(egm) {}

CanModule::~CanModule() {
    if (fd_ >= 0) ::close(fd_);
}

can::LinkResult CanModule::open(char* why, std::size_t why_capacity) {
    const can::OpenResult r = can::open_can_interface(config_.interface);
    if (!r.result.ok()) {
        std::snprintf(why, why_capacity, "CAN %s: %s%s%s", config_.interface, can::link_status_text(r.result.status),
                      r.result.error != 0 ? ": " : "", r.result.error != 0 ? std::strerror(r.result.error) : "");
        return r.result;
    }
    fd_ = r.fd;
    handoffs_.can.open.store(true, std::memory_order_release);
    next_status_ = monotonic_now();
    return r.result;
}

void CanModule::Run() {
    if (fd_ < 0) {
        const timespec pause{0, 10000000};
        ::nanosleep(&pause, nullptr);
        return;
    }
    double now = monotonic_now();
    const double wait = next_status_ - now;
    pollfd p{fd_, POLLIN, 0};
    const int timeout_ms = wait > 0.0 ? static_cast<int>(std::ceil(wait * 1e3)) : 0;
    if (!bus_lost_)
        (void)::poll(&p, 1, timeout_ms);
    else if (timeout_ms > 0) {
        const timespec pause{0, static_cast<long>(timeout_ms) * 1000000L};
        ::nanosleep(&pause, nullptr);
    }
    now = monotonic_now();
    if (!bus_lost_) receive(now);
    if (now >= next_status_) {
        send_status(now);
        next_status_ += kStatusPeriod;
        if (next_status_ < now) next_status_ = now + kStatusPeriod;  // fell behind: restart the schedule
    }
    can::ThrowResult result;
    while (results_.try_pop(result)) {
        can_frame f{};
        if (can::encode(result, f) == can::EncodeStatus::kOk) send(f);
    }
    board_.publish(counters_);
}

void CanModule::receive(double now) {
    for (int i = 0; i < kMaxFramesPerRun; ++i) {
        can_frame frame{};
        const can::LinkResult r = can::receive_frame(fd_, frame, 0);
        if (r.status == can::LinkStatus::kTimeout) return;
        if (r.status == can::LinkStatus::kClosed || r.status == can::LinkStatus::kIoError) {
            // The bus is gone: no more commands arrive, so the enable goes stale and the control
            // thread faults; the heartbeat keeps trying (a real interface may come back up).
            bus_lost_ = true;
            log_text(log_, LogLevel::kError, now, "CAN %s: %s%s%s: no more PLC commands", config_.interface,
                     can::link_status_text(r.status), r.error != 0 ? ": " : "",
                     r.error != 0 ? std::strerror(r.error) : "");
            return;
        }
        if (!r.ok()) {
            ++counters_.invalid;
            log_text(log_, LogLevel::kWarning, now, "CAN: dropped a datagram: %s", can::link_status_text(r.status));
            continue;
        }
        handle(frame, now);
    }
}

void CanModule::handle(const can_frame& frame, double now) {
    ++counters_.received;
    if ((frame.can_id & CAN_SFF_MASK) != can::kCommandId || (frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) {
        return;  // other traffic on the bus (our own frames echoed, other nodes): not ours to judge
    }
    can::Command command;
    const can::DecodeStatus d = can::decode(frame, command);
    if (d != can::DecodeStatus::kOk) {
        ++counters_.invalid;
        log_text(log_, LogLevel::kWarning, now, "CAN: PARRY_COMMAND refused: %s", can::decode_status_name(d));
        return;
    }
    const can::CounterCheck check = command_counter_.observe(command.counter);
    if (check == can::CounterCheck::kRepeated) {
        // A stuck sender repeats its last frame: that must not keep the enable alive.
        ++counters_.repeated;
        return;
    }
    if (check == can::CounterCheck::kSkipped) counters_.lost += command_counter_.lost();
    if (command.estop && !estop_) log_text(log_, LogLevel::kError, now, "CAN: PLC asserts EStop");
    estop_ = command.estop;
    const auto rel = std::memory_order_release;
    handoffs_.can.enable.store(command.enable, rel);
    handoffs_.can.estop.store(command.estop, rel);
    handoffs_.can.command_time.store(now, rel);
    if (command.fault_reset && !fault_reset_) {
        log_text(log_, LogLevel::kNotice, now, "CAN: PLC FaultReset: clear-fault requested");
        handoffs_.clear_request.fetch_add(1, std::memory_order_acq_rel);
    }
    fault_reset_ = command.fault_reset;
}

void CanModule::send_status(double now) {
    const auto r = std::memory_order_relaxed;
    const double command_time = handoffs_.can.command_time.load(std::memory_order_acquire);
    const bool fresh = command_time >= 0.0 && now - command_time <= config_.enable_timeout;
    const bool enabled = fresh && handoffs_.can.enable.load(r) && !handoffs_.can.estop.load(r);
    const std::uint8_t state = handoffs_.state.load(r);
    const std::uint8_t cause = handoffs_.fault_cause.load(r);
    can::Status s;
    s.enabled = enabled;
    s.state = can_state(state, cause, enabled);
    s.faults = static_cast<control::State>(state) == control::State::kFault ? can_fault_bits(cause) : 0;
    s.counter = status_counter_;
    status_counter_ = static_cast<std::uint8_t>((status_counter_ + 1) % can::kCounterModulus);
    s.egm_running =
        egm_.read().received > 0 && static_cast<control::Cause>(cause) != control::Cause::kEgmWatchdog;
    s.camera_ok = static_cast<control::Cause>(cause) != control::Cause::kPerceptionStalled;
    s.table_ok = handoffs_.table_valid.load(r);
    s.loop_max_latency_us = can::saturate_latency_us(handoffs_.latency_peak_us.exchange(0, std::memory_order_relaxed));
    const ctl::ControlCounters control = control_.read();
    s.throws_seen = static_cast<std::uint8_t>(control.intercepts_committed + control.intercepts_skipped);
    can_frame f{};
    if (can::encode(s, f) == can::EncodeStatus::kOk) send(f);
}

void CanModule::send(const can_frame& frame) {
    if (bus_lost_) {
        ++counters_.send_errors;
        return;
    }
    const can::LinkResult r = can::send_frame(fd_, frame);
    if (r.ok())
        ++counters_.sent;
    else
        ++counters_.send_errors;  // a full queue drops the frame: the heartbeat must never block
}

}  // namespace parry::daemon
