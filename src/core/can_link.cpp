// The CAN link of include/parry/can_link.hpp: opening a raw CAN socket or the test bus, one frame
// per read and write.
#include "parry/can_link.hpp"

#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace parry::can {

const char* link_status_text(LinkStatus s) {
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

OpenResult open_can_raw(const char* interface) {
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

bool is_test_bus(const char* interface) {
    return interface != nullptr && std::strncmp(interface, kTestBusPrefix, sizeof kTestBusPrefix - 1) == 0;
}

OpenResult open_test_bus(const char* path) {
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

OpenResult open_can_interface(const char* interface) {
    if (is_test_bus(interface)) return open_test_bus(interface + sizeof kTestBusPrefix - 1);
    return open_can_raw(interface);
}

LinkResult send_frame(int fd, const can_frame& frame) {
    for (;;) {
        const ssize_t n = ::write(fd, &frame, sizeof frame);
        if (n == static_cast<ssize_t>(sizeof frame)) return {};
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return {LinkStatus::kIoError, errno};
        return {LinkStatus::kBadSize, 0};  // a short write of a datagram: not expected
    }
}

LinkResult receive_frame(int fd, can_frame& frame, int timeout_ms) {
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
