#pragma once
// The simulated cell (board/sim/cell.toml) as the host tools read it (tools/cell/cell_setup.hpp),
// loaded once per test binary (a failure to load is a test failure). As the firmware reads it:
// sim_cell.hpp.
#include <gtest/gtest.h>

#include <string>

#include "../repo_file.hpp"
#include "cell/cell_setup.hpp"

namespace parry::testing {

inline const CellSetup& sim_cell_setup() {
    static const CellSetup* const cell = [] {
        auto* c = new CellSetup;
        std::string error;
        if (!load_cell_setup(repo_file("board/sim/cell.toml"), *c, error)) ADD_FAILURE() << error;
        return c;
    }();
    return *cell;
}

}  // namespace parry::testing
