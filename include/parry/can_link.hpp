#pragma once
// The CAN link: a raw SocketCAN socket, and the read()/write() of one struct can_frame that every
// frame-carrying file descriptor shares. A raw CAN socket delivers exactly one frame per read and
// takes one per write; so do AF_UNIX SOCK_SEQPACKET / SOCK_DGRAM socket pairs, which is how the
// frame path is tested on machines without CAN (can_frames_test).
//
// Errors are values (LinkStatus + errno), never exceptions. Firmware-grade: no allocation.
#include <linux/can.h>

namespace parry::can {

enum class LinkStatus : unsigned char {
    kOk = 0,
    kNoCanSupport,     // socket(PF_CAN) failed with EAFNOSUPPORT: the kernel has no CAN
    kBadName,          // empty interface name, or longer than IFNAMSIZ - 1
    kNoSuchInterface,  // the kernel has CAN, but no interface of that name (is it up? can-up.sh)
    kSocketError,      // socket() failed otherwise (errno)
    kBindError,        // bind() failed (errno)
    kConnectError,     // a unix: test bus: connect() failed (errno; is its peer listening?)
    kTimeout,          // nothing to read within the timeout
    kClosed,           // the peer closed (read returned 0)
    kBadSize,          // a datagram that is not exactly one struct can_frame
    kFdFrame,          // a CAN FD frame (CANFD_MTU bytes): this link is classic CAN only
    kIoError,          // read/write/poll failed (errno)
};

[[nodiscard]] const char* link_status_text(LinkStatus s);

struct LinkResult {
    LinkStatus status = LinkStatus::kOk;
    int error = 0;  // errno where it applies, else 0
    [[nodiscard]] bool ok() const { return status == LinkStatus::kOk; }
};

struct OpenResult {
    int fd = -1;  // >= 0 when status is kOk; the caller closes it
    LinkResult result;
};

// Opens a raw CAN socket bound to `interface` (e.g. "can0"). Non-blocking, close-on-exec;
// receive_frame() waits with poll().
[[nodiscard]] OpenResult open_can_raw(const char* interface);

// The prefix of a test-bus interface name: "unix:PATH" is an AF_UNIX SOCK_SEQPACKET socket at
// PATH that carries one struct can_frame per datagram, like a raw CAN socket. Only the opening
// differs from a real bus; every frame goes through the same send_frame()/receive_frame().
inline constexpr const char kTestBusPrefix[] = "unix:";

[[nodiscard]] bool is_test_bus(const char* interface);

// Connects to the listening test bus at `path`. Non-blocking, close-on-exec.
[[nodiscard]] OpenResult open_test_bus(const char* path);

// A [can] interface: "unix:PATH" is the test bus, anything else a SocketCAN interface.
[[nodiscard]] OpenResult open_can_interface(const char* interface);

// Writes one frame (one datagram of CAN_MTU bytes). A non-blocking fd whose queue is full
// reports kIoError with EAGAIN: the caller drops the frame (a heartbeat must not block the loop).
[[nodiscard]] LinkResult send_frame(int fd, const can_frame& frame);

// Reads one frame, waiting at most timeout_ms (0 = do not wait, < 0 = wait forever).
[[nodiscard]] LinkResult receive_frame(int fd, can_frame& frame, int timeout_ms);

}  // namespace parry::can
