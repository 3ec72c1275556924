#pragma once
// The physical simulated arm (tools/sim/sim_cell.hpp) as the controller of a LimitsSession, in
// process and in lock-step: each receive() runs one EGM cycle and returns its EgmRobot, each
// reply() answers it.
#include "calib/limits_session.hpp"
#include "sim/sim_cell.hpp"

namespace parry::calib {

class SimControllerLink : public ControllerLink {
public:
    explicit SimControllerLink(sim::SimCell& world) : world_(world) {}
    bool receive(EgmRobot& robot) override {
        if (started_) world_.advance_cycle();
        started_ = true;
        robot = world_.robot_message();
        return true;
    }
    void reply(const EgmSensor& sensor) override { (void)world_.apply_sensor(sensor, world_.time()); }

private:
    sim::SimCell& world_;
    bool started_ = false;
};

}  // namespace parry::calib
