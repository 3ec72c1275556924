#pragma once
// The shipped sim cell, loaded for a test of the simulated world, and a MuJoCo model of it per
// call to load() (a test that edits `cell` loads after the edit).
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "repo_file.hpp"
#include "sim/egm_motion.hpp"
#include "sim/joint_reference.hpp"
#include "sim/sim_cell.hpp"
#include "sim/sim_model.hpp"

namespace parry::testing {

class SimCellFixture : public ::testing::Test {
protected:
    void SetUp() override {
        std::string error;
        ASSERT_TRUE(load_cell_setup(repo_file("board/sim/cell.toml"), cell, error)) << error;
        motion.velocity_limit = cell.limits().velocity;
    }
    std::unique_ptr<sim::SimModel> load(int balls = 1) {
        std::string error;
        auto m = sim::SimModel::load(cell, error, balls);
        EXPECT_NE(m, nullptr) << error;
        return m;
    }
    CellSetup cell;
    sim::EgmMotionConfig motion;
};

// A sensor that holds the arm at home: one EGM cycle of the world per call.
struct HoldHome {
    explicit HoldHome(const JointVector& home) : sensor(sim::joint_reference(home, JointVector::Zero())) {}
    void cycle(sim::SimCell& world) const {
        (void)world.apply_sensor(sensor, world.time());
        world.advance_cycle();
    }
    EgmSensor sensor;
};

}  // namespace parry::testing
