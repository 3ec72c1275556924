#pragma once
// The CAN link: a raw SocketCAN socket, and the read()/write() of one struct can_frame that every
// frame-carrying file descriptor shares. A raw CAN socket delivers exactly one frame per read and
// takes one per write; so do AF_UNIX SOCK_SEQPACKET / SOCK_DGRAM socket pairs, which is how the
// frame path is tested on machines without CAN (can_frames_test).
//
// Errors are values (LinkStatus + errno), never exceptions. Firmware-grade: no allocation.
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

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

[[nodiscard]] constexpr const char* link_status_text(LinkStatus s) {
    switch (s) {
        case LinkStatus::kOk: return "ok";
        case LinkStatus::kNoCanSupport:
            return "no CAN support in this kernel (socket(PF_CAN) failed: address family not supported)";
        case LinkStatus::kBadName: return "bad CAN interface name";
        case LinkStatus::kNoSuchInterface: return "no such CAN interface";
        case LinkStatus::kSocketError: return "cannot create CAN socket";
        case LinkStatus::kBindError: return "cannot bind CAN socket";
        case LinkStatus::kConnectError: return "cannot connect to the unix: test bus";
        case LinkStatus::kTimeout: return "timeout";
        case LinkStatus::kClosed: return "peer closed";
        case LinkStatus::kBadSize: return "datagram is not one CAN frame";
        case LinkStatus::kFdFrame: return "CAN FD frame on a classic CAN link";
        case LinkStatus::kIoError: return "I/O error";
    }
    return "unknown";
}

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
[[nodiscard]] inline OpenResult open_can_raw(const char* interface) {
    OpenResult r;
    if (interface == nullptr || interface[0] == '\0' || std::strlen(interface) >= IFNAMSIZ) {
        r.result = {LinkStatus::kBadName, 0};
        return r;
    }
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        r.result = {e == EAFNOSUPPORT ? LinkStatus::kNoCanSupport : LinkStatus::kSocketError, e};
        return r;
    }
    const unsigned index = ::if_nametoindex(interface);
    if (index == 0) {
        const int e = errno;
        ::close(fd);
        r.result = {LinkStatus::kNoSuchInterface, e};
        return r;
    }
    sockaddr_can address{};
    address.can_family = AF_CAN;
    address.can_ifindex = static_cast<int>(index);
    if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        const int e = errno;
        ::close(fd);
        r.result = {LinkStatus::kBindError, e};
        return r;
    }
    r.fd = fd;
    return r;
}

// The prefix of a test-bus interface name: "unix:PATH" is an AF_UNIX SOCK_SEQPACKET socket at
// PATH that carries one struct can_frame per datagram, like a raw CAN socket. Only the opening
// differs from a real bus; every frame goes through the same send_frame()/receive_frame().
inline constexpr const char kTestBusPrefix[] = "unix:";

[[nodiscard]] inline bool is_test_bus(const char* interface) {
    return interface != nullptr && std::strncmp(interface, kTestBusPrefix, sizeof kTestBusPrefix - 1) == 0;
}

// Connects to the listening test bus at `path`. Non-blocking, close-on-exec.
[[nodiscard]] inline OpenResult open_test_bus(const char* path) {
    OpenResult r;
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path == nullptr || path[0] == '\0' || std::strlen(path) >= sizeof address.sun_path) {
        r.result = {LinkStatus::kBadName, 0};
        return r;
    }
    std::memcpy(address.sun_path, path, std::strlen(path) + 1);
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        r.result = {LinkStatus::kSocketError, errno};
        return r;
    }
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
        const int e = errno;
        ::close(fd);
        r.result = {LinkStatus::kConnectError, e};
        return r;
    }
    r.fd = fd;
    return r;
}

// A [can] interface: "unix:PATH" is the test bus, anything else a SocketCAN interface.
[[nodiscard]] inline OpenResult open_can_interface(const char* interface) {
    if (is_test_bus(interface)) return open_test_bus(interface + sizeof kTestBusPrefix - 1);
    return open_can_raw(interface);
}

// Writes one frame (one datagram of CAN_MTU bytes). A non-blocking fd whose queue is full
// reports kIoError with EAGAIN: the caller drops the frame (a heartbeat must not block the loop).
[[nodiscard]] inline LinkResult send_frame(int fd, const can_frame& frame) {
    for (;;) {
        const ssize_t n = ::write(fd, &frame, sizeof frame);
        if (n == static_cast<ssize_t>(sizeof frame)) return {};
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return {LinkStatus::kIoError, errno};
        return {LinkStatus::kBadSize, 0};  // a short write of a datagram: not expected
    }
}

// Reads one frame, waiting at most timeout_ms (0 = do not wait, < 0 = wait forever).
[[nodiscard]] inline LinkResult receive_frame(int fd, can_frame& frame, int timeout_ms) {
    pollfd p{};
    p.fd = fd;
    p.events = POLLIN;
    for (;;) {
        const int ready = ::poll(&p, 1, timeout_ms);
        if (ready < 0 && errno == EINTR) continue;
        if (ready < 0) return {LinkStatus::kIoError, errno};
        if (ready == 0) return {LinkStatus::kTimeout, 0};
        break;
    }
    // Room for a CAN FD frame, so an FD frame (or any oversized datagram) is seen whole and
    // refused instead of being truncated into something that looks like a classic frame.
    alignas(canfd_frame) unsigned char buffer[sizeof(canfd_frame) + 1];
    for (;;) {
        const ssize_t n = ::read(fd, buffer, sizeof buffer);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return {LinkStatus::kTimeout, 0};
        if (n < 0) return {LinkStatus::kIoError, errno};
        if (n == 0) {
            // POLLIN with nothing to read: the peer hung up (a zero-length datagram also lands here).
            return {LinkStatus::kClosed, 0};
        }
        if (n == static_cast<ssize_t>(CANFD_MTU)) return {LinkStatus::kFdFrame, 0};
        if (n != static_cast<ssize_t>(CAN_MTU)) return {LinkStatus::kBadSize, 0};
        std::memcpy(&frame, buffer, sizeof frame);
        return {};
    }
}

}  // namespace parry::can
