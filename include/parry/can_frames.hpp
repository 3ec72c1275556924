#pragma once
// The CAN frames between parryd and the cell's PLC / operator panel, byte by byte. The DBC
// description of the same frames is board/parry.dbc; the two must agree (can_frames_test checks
// every field against the layout written here).
//
// Classic CAN 2.0A: 11-bit standard identifiers, no RTR, no CAN FD. All multi-byte fields are
// little-endian (Intel, "@1" in the DBC). Bit n of a frame is bit (n % 8) of data[n / 8].
//
//   id     name                dir            DLC  rate
//   0x010  PARRY_COMMAND       PLC -> parryd  3    50 Hz from the PLC (parryd: stale after 100 ms)
//   0x100  PARRY_STATUS        parryd -> PLC  8    100 Hz heartbeat
//   0x180  PARRY_THROW_RESULT  parryd -> PLC  8    once per detected throw
//
// Integrity: the last byte of every frame is a CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, final XOR
// 0xFF, check value of "123456789" = 0x4B) over the identifier (2 bytes, little-endian) followed by
// every data byte before the checksum. Including the identifier means a payload that lands on the
// wrong id fails the check. PARRY_COMMAND and PARRY_STATUS carry a 4-bit rolling counter
// (0..15, +1 per frame); PARRY_THROW_RESULT's 8-bit ThrowId plays that role. CounterMonitor
// classifies a received sequence (repeated, skipped).
//
// IMPORTANT: the e-stop bit is NOT a safety function. The IRC5's hard-wired emergency stop and
// its SafeMove/guard stop circuits are the safety functions; the CAN e-stop only makes parryd stop
// streaming (hold the last setpoint) and report kEStop.
//
// Firmware-grade: no allocation, no exceptions, no RTTI; everything is constexpr-friendly.
#include <linux/can.h>

#include <cstddef>
#include <cstdint>

namespace parry::can {

// ---- identifiers and lengths -------------------------------------------------------------------
inline constexpr canid_t kCommandId = 0x010;  // low id: wins arbitration over our own traffic
inline constexpr canid_t kStatusId = 0x100;
inline constexpr canid_t kThrowResultId = 0x180;
inline constexpr std::uint8_t kCommandDlc = 3;
inline constexpr std::uint8_t kStatusDlc = 8;
inline constexpr std::uint8_t kThrowResultDlc = 8;
inline constexpr int kStatusPeriodMs = 10;   // 100 Hz
inline constexpr int kCommandPeriodMs = 20;  // 50 Hz, what the PLC is expected to send
inline constexpr int kCommandStaleMs = 100;  // parryd treats the command as lost after this
inline constexpr std::uint8_t kCounterModulus = 16;

// ---- results -----------------------------------------------------------------------------------
enum class DecodeStatus : std::uint8_t {
    kOk = 0,
    kWrongId,          // not the identifier this decoder is for
    kNotStandardData,  // extended id, remote request or error frame
    kWrongDlc,         // length differs from the frame's fixed DLC
    kBadChecksum,      // CRC-8 mismatch
    kReservedBitsSet,  // a reserved bit is 1 (a newer or a corrupted sender)
    kBadValue,         // an enumerated field holds an undefined value
};
[[nodiscard]] constexpr const char* decode_status_name(DecodeStatus s) {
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

enum class EncodeStatus : std::uint8_t {
    kOk = 0,
    kBadValue,  // a field is outside its range (the frame is left untouched)
};

// ---- CRC-8/SAE-J1850 ---------------------------------------------------------------------------
[[nodiscard]] constexpr std::uint8_t crc8_j1850_update(std::uint8_t crc, std::uint8_t byte) {
    crc = static_cast<std::uint8_t>(crc ^ byte);
    for (int bit = 0; bit < 8; ++bit) {
        crc = (crc & 0x80u) != 0 ? static_cast<std::uint8_t>((crc << 1) ^ 0x1Du) : static_cast<std::uint8_t>(crc << 1);
    }
    return crc;
}
[[nodiscard]] constexpr std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t n) {
    std::uint8_t crc = 0xFF;
    for (std::size_t i = 0; i < n; ++i) crc = crc8_j1850_update(crc, data[i]);
    return static_cast<std::uint8_t>(crc ^ 0xFFu);
}
// The checksum of a frame: over the 11-bit id (2 bytes LE) and data[0 .. n).
[[nodiscard]] constexpr std::uint8_t frame_checksum(canid_t id, const std::uint8_t* data, std::size_t n) {
    std::uint8_t crc = 0xFF;
    crc = crc8_j1850_update(crc, static_cast<std::uint8_t>(id & 0xFFu));
    crc = crc8_j1850_update(crc, static_cast<std::uint8_t>((id >> 8) & 0x07u));
    for (std::size_t i = 0; i < n; ++i) crc = crc8_j1850_update(crc, data[i]);
    return static_cast<std::uint8_t>(crc ^ 0xFFu);
}

// ---- PARRY_STATUS (0x100, parryd -> PLC, 100 Hz) -----------------------------------------------
// byte 0  bits 0-3 State, bits 4-7 Counter
// byte 1-2 FaultBits (uint16 LE, see fault::)
// byte 3  bit 0 Enabled, bit 1 EgmRunning, bit 2 CameraOk, bit 3 TableOk, bits 4-7 reserved (0)
// byte 4-5 LoopMaxLatencyUs (uint16 LE, µs, worst RT-cycle wake-up latency since the last status;
//          65535 = 65535 µs or more)
// byte 6  ThrowsSeen (uint8, throws detected since boot, wraps)
// byte 7  Checksum
enum class State : std::uint8_t {
    kBoot = 0,          // starting: loading the table, waiting for EGM
    kIdle = 1,          // not enabled: no motion is commanded, EGM holds the home setpoint
    kReady = 2,         // enabled, at home, waiting for a throw
    kIntercepting = 3,  // streaming a tunnel's trajectory
    kReturning = 4,     // streaming the way back home
    kFault = 5,         // a fault bit is set; needs FaultReset once the cause is gone
    kEStop = 6,         // the PLC's EStop bit is set (or was, and Enable has not been re-sent)
};
inline constexpr std::uint8_t kStateCount = 7;
[[nodiscard]] constexpr const char* state_name(State s) {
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

namespace fault {
inline constexpr std::uint16_t kTableInvalid = 1u << 0;    // no valid table in either slot
inline constexpr std::uint16_t kEgmTimeout = 1u << 1;      // no EgmRobot message for too long
inline constexpr std::uint16_t kEgmState = 1u << 2;        // motors off, MCI error or RAPID stopped
inline constexpr std::uint16_t kCameraLost = 1u << 3;      // no camera frames
inline constexpr std::uint16_t kCycleOverrun = 1u << 4;    // the RT loop missed a 4 ms deadline
inline constexpr std::uint16_t kCommandTimeout = 1u << 5;  // no valid PARRY_COMMAND for kCommandStaleMs
inline constexpr std::uint16_t kCommandInvalid = 1u << 6;  // PARRY_COMMAND frames failing checks
inline constexpr std::uint16_t kEStopInput = 1u << 7;      // the PLC asserted EStop
inline constexpr std::uint16_t kJointLimit = 1u << 8;      // a setpoint was outside the cell's limits
inline constexpr std::uint16_t kTrackingError = 1u << 9;   // feedback too far from the setpoint
inline constexpr std::uint16_t kCanBus = 1u << 10;         // CAN error-passive / bus-off seen
inline constexpr std::uint16_t kDefined = 0x07FFu;         // bits 11-15 are reserved (0)
}  // namespace fault

struct Status {
    State state = State::kBoot;
    std::uint8_t counter = 0;  // 0..15
    std::uint16_t faults = 0;  // fault:: bits, only kDefined ones
    bool enabled = false;
    bool egm_running = false;
    bool camera_ok = false;
    bool table_ok = false;
    std::uint16_t loop_max_latency_us = 0;
    std::uint8_t throws_seen = 0;
    friend constexpr bool operator==(const Status&, const Status&) = default;
};

// ---- PARRY_COMMAND (0x010, PLC -> parryd, 50 Hz) -----------------------------------------------
// byte 0  bit 0 Enable, bit 1 EStop, bit 2 FaultReset, bits 3-7 reserved (0)
// byte 1  bits 0-3 Counter, bits 4-7 reserved (0)
// byte 2  Checksum
struct Command {
    bool enable = false;       // 1 = the arm may move (level, must be sent continuously)
    bool estop = false;        // 1 = stop streaming now; dominates Enable
    bool fault_reset = false;  // 1 = clear latched faults whose cause is gone (parryd acts on 0->1)
    std::uint8_t counter = 0;  // 0..15
    friend constexpr bool operator==(const Command&, const Command&) = default;
};

// ---- PARRY_THROW_RESULT (0x180, parryd -> PLC, one per throw) ----------------------------------
// byte 0  ThrowId (uint8, +1 per throw, wraps)
// byte 1  bits 0-3 Outcome, bits 4-7 Reason (table::Unreachable code when Outcome = Unreachable,
//         else 0)
// byte 2-4 TunnelIndex (uint24 LE, the table's tunnel index; 0xFFFFFF = no tunnel)
// byte 5-6 TimeMarginMs (int16 LE, ms: ball-at-shield time minus trajectory duration; negative =
//         too late; saturates at -32768 / 32767)
// byte 7  Checksum
enum class Outcome : std::uint8_t {
    kIntercepted = 0,  // the tunnel's trajectory was streamed to its end (blocking is not sensed)
    kNoTunnel = 1,     // the ball does not fly through a tunnel of the table
    kUnreachable = 2,  // tunnel known, no trajectory in the table: Reason says why
    kTooLate = 3,      // the trajectory cannot beat the ball (TimeMarginMs < 0); not started
    kAborted = 4,      // started, then stopped by a fault or the e-stop
    kNotEnabled = 5,   // a throw was seen while not in kReady
};
inline constexpr std::uint8_t kOutcomeCount = 6;
inline constexpr std::uint8_t kMaxReason = 6;  // table::Unreachable::kOtherShard
inline constexpr std::uint32_t kNoTunnelIndex = 0xFFFFFFu;

struct ThrowResult {
    std::uint8_t throw_id = 0;
    Outcome outcome = Outcome::kNoTunnel;
    std::uint8_t reason = 0;                      // 0, or 1..kMaxReason with Outcome::kUnreachable
    std::uint32_t tunnel_index = kNoTunnelIndex;  // 0..0xFFFFFE, or kNoTunnelIndex
    std::int16_t time_margin_ms = 0;
    friend constexpr bool operator==(const ThrowResult&, const ThrowResult&) = default;
};

// Saturating conversions for the producers.
[[nodiscard]] constexpr std::uint16_t saturate_latency_us(std::int64_t us) {
    return us <= 0 ? std::uint16_t{0} : us >= 0xFFFF ? std::uint16_t{0xFFFF} : static_cast<std::uint16_t>(us);
}
[[nodiscard]] constexpr std::int16_t saturate_margin_ms(std::int64_t ms) {
    return ms <= -32768 ? std::int16_t{-32768} : ms >= 32767 ? std::int16_t{32767} : static_cast<std::int16_t>(ms);
}

// ---- implementation ----------------------------------------------------------------------------
namespace detail {
inline void begin(can_frame& f, canid_t id, std::uint8_t dlc) {
    f = can_frame{};
    f.can_id = id;
    f.len = dlc;
}
inline void seal(can_frame& f) { f.data[f.len - 1] = frame_checksum(f.can_id, f.data, f.len - 1u); }
// Shared checks of every decoder, in the order a receiver wants them reported.
[[nodiscard]] inline DecodeStatus check(const can_frame& f, canid_t id, std::uint8_t dlc) {
    if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) return DecodeStatus::kNotStandardData;
    if ((f.can_id & CAN_SFF_MASK) != id || (f.can_id & ~CAN_SFF_MASK & CAN_EFF_MASK) != 0)
        return DecodeStatus::kWrongId;
    if (f.len != dlc) return DecodeStatus::kWrongDlc;
    if (f.data[dlc - 1] != frame_checksum(id, f.data, dlc - 1u)) return DecodeStatus::kBadChecksum;
    return DecodeStatus::kOk;
}
[[nodiscard]] constexpr std::uint8_t bit(bool b, int n) { return static_cast<std::uint8_t>((b ? 1u : 0u) << n); }
}  // namespace detail

[[nodiscard]] inline EncodeStatus encode(const Status& s, can_frame& f) {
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

[[nodiscard]] inline DecodeStatus decode(const can_frame& f, Status& out) {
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

[[nodiscard]] inline EncodeStatus encode(const Command& c, can_frame& f) {
    if (c.counter >= kCounterModulus) return EncodeStatus::kBadValue;
    detail::begin(f, kCommandId, kCommandDlc);
    f.data[0] =
        static_cast<std::uint8_t>(detail::bit(c.enable, 0) | detail::bit(c.estop, 1) | detail::bit(c.fault_reset, 2));
    f.data[1] = c.counter;
    detail::seal(f);
    return EncodeStatus::kOk;
}

[[nodiscard]] inline DecodeStatus decode(const can_frame& f, Command& out) {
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

[[nodiscard]] constexpr bool valid_reason(Outcome o, std::uint8_t reason) {
    return o == Outcome::kUnreachable ? reason >= 1 && reason <= kMaxReason : reason == 0;
}

[[nodiscard]] inline EncodeStatus encode(const ThrowResult& r, can_frame& f) {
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

[[nodiscard]] inline DecodeStatus decode(const can_frame& f, ThrowResult& out) {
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

// ---- rolling-counter supervision ---------------------------------------------------------------
enum class CounterCheck : std::uint8_t {
    kFirst = 0,  // first frame seen (or after reset()): accepted, nothing to compare with
    kOk,         // previous + 1 (mod modulus)
    kRepeated,   // same as the previous one: a stuck sender or a duplicated frame
    kSkipped,    // frames lost (lost() says how many); accepted, the sequence restarts here
};
class CounterMonitor {
public:
    explicit constexpr CounterMonitor(std::uint16_t modulus = kCounterModulus) : modulus_(modulus) {}
    constexpr CounterCheck observe(std::uint16_t counter) {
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
    constexpr void reset() { have_ = false; }
    [[nodiscard]] constexpr std::uint16_t lost() const { return lost_; }

private:
    std::uint16_t modulus_;
    std::uint16_t last_ = 0;
    std::uint16_t lost_ = 0;
    bool have_ = false;
};

}  // namespace parry::can
