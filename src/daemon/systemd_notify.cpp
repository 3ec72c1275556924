#include "daemon/systemd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace parry::daemon {

SystemdNotifier::~SystemdNotifier() {
    if (fd_ >= 0) ::close(fd_);
}

bool SystemdNotifier::init(char* why, std::size_t why_capacity) {
    const char* socket_name = std::getenv("NOTIFY_SOCKET");
    if (socket_name == nullptr || socket_name[0] == '\0') return true;
    const std::size_t length = std::strlen(socket_name);
    if ((socket_name[0] != '/' && socket_name[0] != '@') || length >= sizeof address_) {
        std::snprintf(why, why_capacity,
                      "NOTIFY_SOCKET=%s: not an absolute path or @abstract name of at most %zu bytes", socket_name,
                      sizeof address_ - 1);
        return false;
    }
    std::memcpy(address_, socket_name, length);
    if (address_[0] == '@') address_[0] = '\0';  // the abstract namespace
    address_length_ = length;
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd_ < 0) {
        std::snprintf(why, why_capacity, "NOTIFY_SOCKET: socket: %s", std::strerror(errno));
        return false;
    }
    const char* usec = std::getenv("WATCHDOG_USEC");
    if (usec != nullptr) {
        char* end = nullptr;
        const unsigned long long value = std::strtoull(usec, &end, 10);
        if (end == usec || *end != '\0' || value == 0) {
            std::snprintf(why, why_capacity, "WATCHDOG_USEC=%s: not a positive integer", usec);
            return false;
        }
        watchdog_interval_ = static_cast<double>(value) * 1e-6 / 2.0;
    }
    return true;
}

bool SystemdNotifier::notify(const char* message) {
    if (fd_ < 0) return false;
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, address_, address_length_);
    const auto size = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_length_);
    const std::size_t length = std::strlen(message);
    return ::sendto(fd_, message, length, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&address), size) ==
           static_cast<ssize_t>(length);
}

}  // namespace parry::daemon
