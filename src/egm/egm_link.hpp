#pragma once
// The UDP side of EGM: parryd is the "sensor", a UDP server; the robot controller is the client
// that sends one EgmRobot every cycle (4 ms) and takes one EgmSensor back (egm.md §2.1, §2.2).
//
//   EgmLink link;                                  // static storage, before the RT loop
//   if (link.init(cell.egm) != EgmLinkError::kOk) ...
//   for (;;) {
//       EgmRobot robot;
//       switch (link.wait_newest(timeout_ms, robot)) {   // the one wait that paces the loop
//           case EgmWaitStatus::kMessage: ... build `sensor` ...; (void)link.reply(sensor); break;
//           case EgmWaitStatus::kTimeout: ... a silent cycle (watchdog) ...; break;
//           case EgmWaitStatus::kError:   ... socket error: link.last_errno() ...; break;
//       }
//   }
//
// What it does, per the reference:
//   * the controller keeps sending whether or not we keep up, and "the receiver has to make sure
//     that its queue is emptied" (egm.md §2.2): every wake-up drains the socket and keeps only
//     the NEWEST valid EgmRobot; older ones count as stale_drained;
//   * only datagrams whose source address (and, with [egm] robot_port set, port) is the
//     configured robot controller are decoded (others: dropped_foreign); with a robot_port the
//     socket is also connect()ed to that endpoint, so the kernel drops everything else before it
//     is queued (a flood from elsewhere never fills the queue the robot's messages wait in); a datagram larger than the
//     receive buffer is detected with MSG_TRUNC and dropped (dropped_truncated: never decode half a message, egm.md
//     §1.3); one the codec refuses, or one without the fields every controller message carries (header seqno, six
//     feedback joints, motor/MCI/RAPID states: a datagram cut at a field boundary still parses) is dropped
//     (dropped_malformed; last_decode_status() kMissingRequiredField);
//   * a message whose header seqno is not newer than the last one taken (a duplicate, or one
//     overtaken by a newer one on the way: reordered) is dropped (dropped_old): parryd never acts
//     on older feedback than it already has. Only the last kReorderWindow seqnos count as old: one
//     further behind is the controller starting a new EGM session (its count restarts) — or a
//     corrupted seqno was taken before — and is taken, so a bad seqno costs at most that many;
//   * the reply goes to the source endpoint (address AND port) of the newest message, exactly
//     once per message handed out (egm.md §2.1: "send exactly one reply per received message").
//
// Firmware rules: no exceptions, no RTTI; the only allocation is the receive buffer in init();
// wait_newest() and reply() allocate nothing and block only in poll(), up to timeout_ms.
// Not thread-safe: one thread owns a link.
#include <netinet/in.h>

#include <cstddef>
#include <cstdint>

#include "parry/cell_config.hpp"
#include "parry/ctl_protocol.hpp"
#include "parry/egm_codec.hpp"
#include "parry/egm_messages.hpp"

namespace parry {

enum class EgmLinkError : std::uint8_t {
    kOk = 0,
    kAlreadyOpen,      // init() on a link that is open: close() it first
    kBadConfig,        // an address that is not IPv4 text, or a receive buffer < 2048 / > 65536 B
    kNoMemory,         // the receive buffer could not be allocated
    kSocket,           // socket() failed (last_errno())
    kSocketOption,     // setsockopt(SO_REUSEADDR) failed
    kBind,             // bind() failed: address not local, port in use; or connect() to robot_port (last_errno())
    kNotOpen,          // reply() before init()
    kNothingToAnswer,  // reply() with no message since the last reply: one reply per message
    kEncode,           // the EgmSensor does not encode (too many values)
    kSend,             // sendto() failed or sent less than the whole datagram (last_errno())
};

[[nodiscard]] constexpr const char* egm_link_error_name(EgmLinkError error) {
    switch (error) {
        case EgmLinkError::kOk: return "ok";
        case EgmLinkError::kAlreadyOpen: return "already-open";
        case EgmLinkError::kBadConfig: return "bad-config";
        case EgmLinkError::kNoMemory: return "no-memory";
        case EgmLinkError::kSocket: return "socket";
        case EgmLinkError::kSocketOption: return "socket-option";
        case EgmLinkError::kBind: return "bind";
        case EgmLinkError::kNotOpen: return "not-open";
        case EgmLinkError::kNothingToAnswer: return "nothing-to-answer";
        case EgmLinkError::kEncode: return "encode";
        case EgmLinkError::kSend: return "send";
    }
    return "?";
}

enum class EgmWaitStatus : std::uint8_t {
    kMessage = 0,  // `out` holds the newest valid EgmRobot; reply() answers it
    kTimeout,      // no valid message from the robot within timeout_ms (drops are counted)
    kError,        // not open, or poll()/recvfrom() failed (last_errno())
};

[[nodiscard]] constexpr const char* egm_wait_status_name(EgmWaitStatus status) {
    switch (status) {
        case EgmWaitStatus::kMessage: return "message";
        case EgmWaitStatus::kTimeout: return "timeout";
        case EgmWaitStatus::kError: return "error";
    }
    return "?";
}

class EgmLink {
public:
    // The send buffer: a joint-mode EgmSensor with every field is about 260 B (egm.md §1.3).
    static constexpr std::size_t kSendBufferBytes = 512;
    // Seqnos up to this far behind the last one taken are late datagrams (32 ms at 4 ms).
    static constexpr std::int32_t kReorderWindow = 8;

    EgmLink() = default;
    ~EgmLink();
    EgmLink(const EgmLink&) = delete;
    EgmLink& operator=(const EgmLink&) = delete;

    // Opens a non-blocking UDP socket (SO_REUSEADDR) bound to listen_address:port and allocates
    // the receive buffer. port 0 binds any free port (tests; see local_port()).
    [[nodiscard]] EgmLinkError init(const EgmConfig& config);
    void close();
    [[nodiscard]] bool is_open() const { return fd_ >= 0; }

    // Waits up to timeout_ms (0: just drain what is queued; < 0 is taken as 0) for the socket to
    // become readable, drains it and keeps the newest valid message. Datagrams that bring
    // nothing valid do not end the wait early: kTimeout always means timeout_ms of silence.
    [[nodiscard]] EgmWaitStatus wait_newest(int timeout_ms, EgmRobot& out);

    // Encodes `sensor` and sends it once to the source endpoint of the newest message.
    [[nodiscard]] EgmLinkError reply(const EgmSensor& sensor);

    [[nodiscard]] const ctl::EgmCounters& counters() const { return counters_; }
    [[nodiscard]] std::uint16_t local_port() const { return local_port_; }  // host order
    [[nodiscard]] int last_errno() const { return last_errno_; }
    [[nodiscard]] EgmDecodeStatus last_decode_status() const { return last_decode_status_; }
    // Where the newest message came from (network order inside); valid once one arrived.
    [[nodiscard]] const sockaddr_in& peer() const { return peer_; }
    [[nodiscard]] bool has_peer() const { return has_peer_; }

private:
    // Drains the socket; true if at least one valid message was kept in `out`.
    bool drain(EgmRobot& out, bool& failed);

    int fd_ = -1;
    unsigned char* receive_buffer_ = nullptr;
    std::size_t receive_capacity_ = 0;
    unsigned char send_buffer_[kSendBufferBytes] = {};
    std::uint32_t robot_address_ = 0;  // network order
    std::uint16_t robot_port_ = 0;     // network order; 0: any port
    bool has_seqno_ = false;
    std::uint32_t last_seqno_ = 0;
    std::uint16_t seqno_port_ = 0;  // network order: the source port last_seqno_ came from
    sockaddr_in peer_{};
    bool has_peer_ = false;
    bool reply_due_ = false;
    std::uint16_t local_port_ = 0;
    int last_errno_ = 0;
    EgmDecodeStatus last_decode_status_ = EgmDecodeStatus::kOk;
    ctl::EgmCounters counters_;  // ctl_protocol.hpp says what each counts
    EgmRobot scratch_;  // decode target; copied to `out` only when valid
};

}  // namespace parry
