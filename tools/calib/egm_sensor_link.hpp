#pragma once
// A robot controller over the cell's [egm] UDP link, for parry-calib: like parryd it is the EGM
// sensor, the UDP server (egm.md §2.1). It binds listen_address:port, accepts datagrams from
// robot_address (and robot_port when set) only, keeps the newest EgmRobot of each wait (the
// sensor empties its queue, egm.md §2.2) and replies to its source endpoint.
#include <netinet/in.h>

#include <string>

#include "calib/limits_session.hpp"
#include "parry/cell_config.hpp"

namespace parry::calib {

class EgmSensorLink : public ControllerLink {
public:
    EgmSensorLink() = default;
    ~EgmSensorLink() override;
    EgmSensorLink(const EgmSensorLink&) = delete;
    EgmSensorLink& operator=(const EgmSensorLink&) = delete;

    // False with `error` naming the address and the reason. `timeout`: s receive() waits.
    [[nodiscard]] bool open(const EgmConfig& egm, double timeout, std::string& error);

    bool receive(EgmRobot& robot) override;
    void reply(const EgmSensor& sensor) override;

private:
    int fd_ = -1;
    double timeout_ = 0.5;
    in_addr robot_address_{};
    int robot_port_ = 0;
    sockaddr_in peer_{};
    bool have_peer_ = false;
};

}  // namespace parry::calib
