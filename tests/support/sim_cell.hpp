#pragma once
// The simulated cell (board/sim/cell.toml) as the firmware reads it: the config, both dome grids
// and T_world_base, loaded once per test binary (a failure to load is a test failure). As the host
// tools read it: sim_cell_setup.hpp.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "../repo_file.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/dome.hpp"

namespace parry::testing {

struct SimCell {
    CellConfig config;
    DomeGrid outer, inner;
    Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
};

inline const SimCell& sim_cell() {
    static const SimCell* const cell = [] {
        auto* c = new SimCell;
        ErrorText error;
        EXPECT_EQ(load_cell_config(repo_file("board/sim/cell.toml").c_str(), c->config, error), ConfigStatus::kOk)
            << error.c_str();
        const DomeConfig& d = c->config.domes;
        c->outer = DomeGrid::make(d.center, d.outer_half, d.outer_faces, d.cell_size);
        c->inner = DomeGrid::make(d.center, d.inner_half, d.inner_faces, d.cell_size);
        c->T_world_base = c->config.robot.T_world_base();
        return c;
    }();
    return *cell;
}

}  // namespace parry::testing
