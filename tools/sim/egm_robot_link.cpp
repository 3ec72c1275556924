#include "sim/egm_robot_link.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "sim/egm_robot_codec.hpp"

namespace parry::sim {

EgmUdpPeer::~EgmUdpPeer() {
    if (fd_ >= 0) ::close(fd_);
}

bool EgmUdpPeer::open(const EgmConfig& egm, std::string& error) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
        error = std::string("EGM robot socket: ") + std::strerror(errno);
        return false;
    }
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_port = 0;
    if (::inet_pton(AF_INET, egm.robot_address, &local.sin_addr) != 1) {
        error = std::string("[egm] robot_address '") + egm.robot_address + "' is not an IPv4 address";
        return false;
    }
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        error = std::string("EGM robot: bind ") + egm.robot_address + ": " + std::strerror(errno);
        return false;
    }
    sensor_.sin_family = AF_INET;
    sensor_.sin_port = htons(static_cast<std::uint16_t>(egm.port));
    if (::inet_pton(AF_INET, egm.listen_address, &sensor_.sin_addr) != 1 || sensor_.sin_addr.s_addr == 0) {
        error = std::string("[egm] listen_address '") + egm.listen_address + "' is not a sensor address to send to";
        return false;
    }
    return true;
}

std::uint16_t EgmUdpPeer::local_port() const {
    sockaddr_in local{};
    socklen_t length = sizeof local;
    if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&local), &length) != 0) return 0;
    return ntohs(local.sin_port);
}

bool EgmUdpPeer::send(const EgmRobot& robot) {
    const std::vector<unsigned char> bytes = encode_egm_robot(robot);
    const ssize_t sent =
        ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&sensor_), sizeof sensor_);
    // ECONNREFUSED: the sensor is not (yet) listening; like the controller, keep sending.
    return sent == static_cast<ssize_t>(bytes.size()) || (sent < 0 && errno == ECONNREFUSED);
}

bool EgmUdpPeer::receive_newest(EgmSensor& out, double timeout) {
    pollfd p{fd_, POLLIN, 0};
    const int wait_ms = static_cast<int>(std::ceil(timeout * 1000.0));
    if (::poll(&p, 1, wait_ms) <= 0) return false;
    bool have = false;
    for (;;) {
        unsigned char buffer[2048];
        sockaddr_in source{};
        socklen_t length = sizeof source;
        const ssize_t got =
            ::recvfrom(fd_, buffer, sizeof buffer, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&source), &length);
        if (got < 0) {
            if (errno == EINTR || errno == ECONNREFUSED) continue;
            return have;
        }
        if (source.sin_addr.s_addr != sensor_.sin_addr.s_addr || source.sin_port != sensor_.sin_port) {
            ++foreign_;
            continue;
        }
        EgmSensor sensor;
        if (decode_egm_sensor(buffer, static_cast<std::size_t>(got), sensor) != EgmDecodeStatus::kOk) {
            ++malformed_;
            continue;
        }
        if (have) ++superseded_;
        out = sensor;
        have = true;
    }
}

}  // namespace parry::sim
