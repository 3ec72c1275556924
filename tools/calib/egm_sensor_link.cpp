#include "calib/egm_sensor_link.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "parry/egm_codec.hpp"

namespace parry::calib {

EgmSensorLink::~EgmSensorLink() {
    if (fd_ >= 0) ::close(fd_);
}

bool EgmSensorLink::open(const EgmConfig& egm, double timeout, std::string& error) {
    timeout_ = timeout;
    robot_port_ = egm.robot_port;
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_port = htons(static_cast<std::uint16_t>(egm.port));
    if (::inet_pton(AF_INET, egm.listen_address, &local.sin_addr) != 1 ||
        ::inet_pton(AF_INET, egm.robot_address, &robot_address_) != 1) {
        error = std::string("[egm] listen_address ") + egm.listen_address + " or robot_address " + egm.robot_address +
                " is not an IPv4 address";
        return false;
    }
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
        error = std::string("EGM sensor: bind ") + egm.listen_address + ":" + std::to_string(egm.port) + ": " +
                std::strerror(errno) + (errno == EADDRINUSE ? " (is parryd running? stop it first)" : "");
        return false;
    }
    return true;
}

bool EgmSensorLink::receive(EgmRobot& robot) {
    bool got = false;
    double wait = timeout_;
    unsigned char buffer[4096];
    // The first datagram within the timeout, then whatever else is queued: the newest counts.
    for (;;) {
        pollfd p{fd_, POLLIN, 0};
        const int ready = ::poll(&p, 1, static_cast<int>(std::lround(wait * 1000.0)));
        if (ready <= 0) return got;
        sockaddr_in from{};
        socklen_t length = sizeof from;
        const ssize_t n = ::recvfrom(fd_, buffer, sizeof buffer, 0, reinterpret_cast<sockaddr*>(&from), &length);
        wait = 0.0;
        if (n <= 0 || static_cast<std::size_t>(n) == sizeof buffer) continue;
        if (from.sin_addr.s_addr != robot_address_.s_addr ||
            (robot_port_ != 0 && ntohs(from.sin_port) != robot_port_)) {
            continue;
        }
        EgmRobot decoded;
        if (decode_egm_robot(buffer, static_cast<std::size_t>(n), decoded) != EgmDecodeStatus::kOk) continue;
        robot = decoded;
        peer_ = from;
        have_peer_ = got = true;
    }
}

void EgmSensorLink::reply(const EgmSensor& sensor) {
    if (!have_peer_) return;
    unsigned char buffer[1024];
    std::size_t written = 0;
    if (encode_egm_sensor(sensor, buffer, sizeof buffer, written) != EgmEncodeStatus::kOk) return;
    (void)::sendto(fd_, buffer, written, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_);
}

}  // namespace parry::calib
