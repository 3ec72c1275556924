// The CAN frames of include/parry/can_frames.hpp, byte by byte.
#include "parry/can_frames.hpp"

namespace parry::can {

const char* decode_status_name(DecodeStatus s) {
    switch (s) {
        case DecodeStatus::kOk: return "ok";
        case DecodeStatus::kWrongId: return "wrong id";
        case DecodeStatus::kNotStandardData: return "not a standard data frame";
        case DecodeStatus::kWrongDlc: return "wrong DLC";
        case DecodeStatus::kBadChecksum: return "bad checksum";
        case DecodeStatus::kReservedBitsSet: return "reserved bits set";
        case DecodeStatus::kBadValue: return "undefined value";
    }
    return "unknown";
}

std::uint8_t crc8_j1850_update(std::uint8_t crc, std::uint8_t byte) {
    crc = static_cast<std::uint8_t>(crc ^ byte);
    for (int bit = 0; bit < 8; ++bit) {
        crc = (crc & 0x80u) != 0 ? static_cast<std::uint8_t>((crc << 1) ^ 0x1Du) : static_cast<std::uint8_t>(crc << 1);
    }
    return crc;
}

std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t n) {
    std::uint8_t crc = 0xFF;
    for (std::size_t i = 0; i < n; ++i) crc = crc8_j1850_update(crc, data[i]);
    return static_cast<std::uint8_t>(crc ^ 0xFFu);
}

std::uint8_t frame_checksum(canid_t id, const std::uint8_t* data, std::size_t n) {
    std::uint8_t crc = 0xFF;
    crc = crc8_j1850_update(crc, static_cast<std::uint8_t>(id & 0xFFu));
    crc = crc8_j1850_update(crc, static_cast<std::uint8_t>((id >> 8) & 0x07u));
    for (std::size_t i = 0; i < n; ++i) crc = crc8_j1850_update(crc, data[i]);
    return static_cast<std::uint8_t>(crc ^ 0xFFu);
}

const char* state_name(State s) {
    switch (s) {
        case State::kBoot: return "boot";
        case State::kIdle: return "idle";
        case State::kReady: return "ready";
        case State::kIntercepting: return "intercepting";
        case State::kReturning: return "returning";
        case State::kFault: return "fault";
        case State::kEStop: return "e-stop";
    }
    return "unknown";
}

CounterCheck CounterMonitor::observe(std::uint16_t counter) {
    counter = static_cast<std::uint16_t>(counter % modulus_);
    CounterCheck result = CounterCheck::kFirst;
    lost_ = 0;
    if (have_) {
        const auto step = static_cast<std::uint16_t>((counter + modulus_ - last_) % modulus_);
        if (step == 1)
            result = CounterCheck::kOk;
        else if (step == 0)
            result = CounterCheck::kRepeated;
        else {
            result = CounterCheck::kSkipped;
            lost_ = static_cast<std::uint16_t>(step - 1);
        }
    }
    have_ = true;
    last_ = counter;
    return result;
}

}  // namespace parry::can

namespace parry::can::detail {
namespace {

void begin(can_frame& f, canid_t id, std::uint8_t dlc) {
    f = can_frame{};
    f.can_id = id;
    f.len = dlc;
}

// Shared checks of every decoder, in the order a receiver wants them reported.
DecodeStatus check(const can_frame& f, canid_t id, std::uint8_t dlc) {
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) return DecodeStatus::kNotStandardData;
    if ((f.can_id & CAN_SFF_MASK) != id || (f.can_id & ~CAN_SFF_MASK & CAN_EFF_MASK) != 0)
        return DecodeStatus::kWrongId;
    if (f.len != dlc) return DecodeStatus::kWrongDlc;
    if (f.data[dlc - 1] != frame_checksum(id, f.data, dlc - 1u)) return DecodeStatus::kBadChecksum;
    return DecodeStatus::kOk;
}

void seal(can_frame& f) { f.data[f.len - 1] = frame_checksum(f.can_id, f.data, f.len - 1u); }
std::uint8_t bit(bool b, int n) { return static_cast<std::uint8_t>((b ? 1u : 0u) << n); }

}  // namespace
}  // namespace parry::can::detail

namespace parry::can {

EncodeStatus encode(const Status& s, can_frame& f) {
    if (static_cast<std::uint8_t>(s.state) >= kStateCount || s.counter >= kCounterModulus ||
        (s.faults & ~fault::kDefined) != 0) {
        return EncodeStatus::kBadValue;
    }
    detail::begin(f, kStatusId, kStatusDlc);
    f.data[0] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(s.state) | (s.counter << 4));
    f.data[1] = static_cast<std::uint8_t>(s.faults & 0xFFu);
    f.data[2] = static_cast<std::uint8_t>(s.faults >> 8);
    f.data[3] = static_cast<std::uint8_t>(detail::bit(s.enabled, 0) | detail::bit(s.egm_running, 1) |
                                          detail::bit(s.camera_ok, 2) | detail::bit(s.table_ok, 3));
    f.data[4] = static_cast<std::uint8_t>(s.loop_max_latency_us & 0xFFu);
    f.data[5] = static_cast<std::uint8_t>(s.loop_max_latency_us >> 8);
    f.data[6] = s.throws_seen;
    detail::seal(f);
    return EncodeStatus::kOk;
}

DecodeStatus decode(const can_frame& f, Status& out) {
    if (const DecodeStatus st = detail::check(f, kStatusId, kStatusDlc); st != DecodeStatus::kOk) return st;
    const std::uint16_t faults = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
    if ((faults & ~fault::kDefined) != 0 || (f.data[3] & 0xF0u) != 0) return DecodeStatus::kReservedBitsSet;
    const std::uint8_t state = f.data[0] & 0x0Fu;
    if (state >= kStateCount) return DecodeStatus::kBadValue;
    Status s;
    s.state = static_cast<State>(state);
    s.counter = static_cast<std::uint8_t>(f.data[0] >> 4);
    s.faults = faults;
    s.enabled = (f.data[3] & 0x01u) != 0;
    s.egm_running = (f.data[3] & 0x02u) != 0;
    s.camera_ok = (f.data[3] & 0x04u) != 0;
    s.table_ok = (f.data[3] & 0x08u) != 0;
    s.loop_max_latency_us = static_cast<std::uint16_t>(f.data[4] | (f.data[5] << 8));
    s.throws_seen = f.data[6];
    out = s;
    return DecodeStatus::kOk;
}

EncodeStatus encode(const Command& c, can_frame& f) {
    if (c.counter >= kCounterModulus) return EncodeStatus::kBadValue;
    detail::begin(f, kCommandId, kCommandDlc);
    f.data[0] =
        static_cast<std::uint8_t>(detail::bit(c.enable, 0) | detail::bit(c.estop, 1) | detail::bit(c.fault_reset, 2));
    f.data[1] = c.counter;
    detail::seal(f);
    return EncodeStatus::kOk;
}

DecodeStatus decode(const can_frame& f, Command& out) {
    if (const DecodeStatus st = detail::check(f, kCommandId, kCommandDlc); st != DecodeStatus::kOk) return st;
    if ((f.data[0] & 0xF8u) != 0 || (f.data[1] & 0xF0u) != 0) return DecodeStatus::kReservedBitsSet;
    Command c;
    c.enable = (f.data[0] & 0x01u) != 0;
    c.estop = (f.data[0] & 0x02u) != 0;
    c.fault_reset = (f.data[0] & 0x04u) != 0;
    c.counter = f.data[1];
    out = c;
    return DecodeStatus::kOk;
}

EncodeStatus encode(const ThrowResult& r, can_frame& f) {
    if (static_cast<std::uint8_t>(r.outcome) >= kOutcomeCount || !valid_reason(r.outcome, r.reason) ||
        r.tunnel_index > kNoTunnelIndex) {
        return EncodeStatus::kBadValue;
    }
    detail::begin(f, kThrowResultId, kThrowResultDlc);
    f.data[0] = r.throw_id;
    f.data[1] = static_cast<std::uint8_t>(static_cast<std::uint8_t>(r.outcome) | (r.reason << 4));
    f.data[2] = static_cast<std::uint8_t>(r.tunnel_index & 0xFFu);
    f.data[3] = static_cast<std::uint8_t>((r.tunnel_index >> 8) & 0xFFu);
    f.data[4] = static_cast<std::uint8_t>((r.tunnel_index >> 16) & 0xFFu);
    const auto margin = static_cast<std::uint16_t>(r.time_margin_ms);
    f.data[5] = static_cast<std::uint8_t>(margin & 0xFFu);
    f.data[6] = static_cast<std::uint8_t>(margin >> 8);
    detail::seal(f);
    return EncodeStatus::kOk;
}

DecodeStatus decode(const can_frame& f, ThrowResult& out) {
    if (const DecodeStatus st = detail::check(f, kThrowResultId, kThrowResultDlc); st != DecodeStatus::kOk) return st;
    const std::uint8_t outcome = f.data[1] & 0x0Fu;
    const std::uint8_t reason = static_cast<std::uint8_t>(f.data[1] >> 4);
    if (outcome >= kOutcomeCount || !valid_reason(static_cast<Outcome>(outcome), reason))
        return DecodeStatus::kBadValue;
    ThrowResult r;
    r.throw_id = f.data[0];
    r.outcome = static_cast<Outcome>(outcome);
    r.reason = reason;
    r.tunnel_index = static_cast<std::uint32_t>(f.data[2]) | (static_cast<std::uint32_t>(f.data[3]) << 8) |
                     (static_cast<std::uint32_t>(f.data[4]) << 16);
    r.time_margin_ms = static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[5] | (f.data[6] << 8)));
    out = r;
    return DecodeStatus::kOk;
}

}  // namespace parry::can
