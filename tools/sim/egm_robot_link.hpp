#pragma once
// The simulated robot controller's EGM channel: like an IRC5's UdpUc device it is the UDP
// CLIENT (egm.md §2.1). It binds the cell's [egm] robot_address (parryd only accepts datagrams
// from there) on any free port, sends each EgmRobot to listen_address:port, and reads the
// sensor's replies, keeping the newest (the controller empties its queue and uses the latest,
// egm.md §2.2). Replies from anyone but the sensor's endpoint are ignored.
#include <netinet/in.h>

#include <cstdint>
#include <string>

#include "parry/cell_config.hpp"
#include "sim/sim_runner.hpp"

namespace parry::sim {

class EgmUdpPeer : public EgmPeer {
public:
    EgmUdpPeer() = default;
    ~EgmUdpPeer() override;
    EgmUdpPeer(const EgmUdpPeer&) = delete;
    EgmUdpPeer& operator=(const EgmUdpPeer&) = delete;

    // False with `error` naming the address and the reason.
    [[nodiscard]] bool open(const EgmConfig& egm, std::string& error);

    bool send(const EgmRobot& robot) override;
    bool receive_newest(EgmSensor& out, double timeout) override;

    [[nodiscard]] std::uint16_t local_port() const;
    [[nodiscard]] std::uint64_t malformed() const { return malformed_; }
    [[nodiscard]] std::uint64_t foreign() const { return foreign_; }
    [[nodiscard]] std::uint64_t superseded() const { return superseded_; }

private:
    int fd_ = -1;
    sockaddr_in sensor_{};
    std::uint64_t malformed_ = 0;
    std::uint64_t foreign_ = 0;
    std::uint64_t superseded_ = 0;  // replies dropped because a newer one came in the same read
};

}  // namespace parry::sim
