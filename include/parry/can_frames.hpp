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
// Firmware-grade: no allocation, no exceptions, no RTTI.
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
[[nodiscard]] const char* decode_status_name(DecodeStatus s);

enum class EncodeStatus : std::uint8_t {
    kOk = 0,
    kBadValue,  // a field is outside its range (the frame is left untouched)
};

// ---- CRC-8/SAE-J1850 ---------------------------------------------------------------------------
[[nodiscard]] std::uint8_t crc8_j1850_update(std::uint8_t crc, std::uint8_t byte);
[[nodiscard]] std::uint8_t crc8_j1850(const std::uint8_t* data, std::size_t n);
// The checksum of a frame: over the 11-bit id (2 bytes LE) and data[0 .. n).
[[nodiscard]] std::uint8_t frame_checksum(canid_t id, const std::uint8_t* data, std::size_t n);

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
[[nodiscard]] const char* state_name(State s);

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

[[nodiscard]] EncodeStatus encode(const Status& s, can_frame& f);

[[nodiscard]] DecodeStatus decode(const can_frame& f, Status& out);

[[nodiscard]] EncodeStatus encode(const Command& c, can_frame& f);

[[nodiscard]] DecodeStatus decode(const can_frame& f, Command& out);

[[nodiscard]] constexpr bool valid_reason(Outcome o, std::uint8_t reason) {
    return o == Outcome::kUnreachable ? reason >= 1 && reason <= kMaxReason : reason == 0;
}

[[nodiscard]] EncodeStatus encode(const ThrowResult& r, can_frame& f);

[[nodiscard]] DecodeStatus decode(const can_frame& f, ThrowResult& out);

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
    CounterCheck observe(std::uint16_t counter);
    constexpr void reset() { have_ = false; }
    [[nodiscard]] constexpr std::uint16_t lost() const { return lost_; }

private:
    std::uint16_t modulus_;
    std::uint16_t last_ = 0;
    std::uint16_t lost_ = 0;
    bool have_ = false;
};

}  // namespace parry::can
