#pragma once
// A deterministic in-process EGM sensor, for lock-step tests and runs without parryd: it reads the
// oracle's `path` lines and, for each, puts the shield where the predicted parabola crosses the
// shield's home plane (tool0 orientation of home, closed-form IK nearest to home), moving every
// joint at up to `speed_fraction` of its limit in straight joint-space steps with speedRef, holds
// for `hold` s, and returns home the same way. No table, no planner, no collision check: it is a
// stand-in to exercise the simulator, not a controller.
#include <string>

#include "cell/cell_setup.hpp"
#include "sim/sim_runner.hpp"

namespace parry::sim {

class ScriptedSensor : public EgmPeer {
public:
    explicit ScriptedSensor(const CellSetup& cell, double speed_fraction = 0.8, double hold = 0.8);

    // An oracle line (`path AGE PX PY PZ VX VY VZ`, base frame). Returns false if it cannot be read.
    bool perceive(const std::string& line);

    bool send(const EgmRobot& robot) override;
    bool receive_newest(EgmSensor& out, double timeout) override;

    [[nodiscard]] int goals_reached() const { return goals_reached_; }
    [[nodiscard]] int unreachable() const { return unreachable_; }

private:
    enum class Phase { kHome, kToGoal, kHold, kReturn };
    const CellSetup& cell_;
    double speed_fraction_;
    double hold_;
    Phase phase_ = Phase::kHome;
    JointVector setpoint_;
    JointVector goal_;
    double hold_until_ = 0.0;
    bool have_reply_ = false;
    EgmSensor reply_;
    std::uint32_t seqno_ = 0;
    int goals_reached_ = 0;
    int unreachable_ = 0;
};

}  // namespace parry::sim
