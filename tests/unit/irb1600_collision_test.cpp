// The firmware's IRB 1600-6/1.2 collision primitives (include/parry/irb1600_collision.hpp) and arm
// lengths are the URDF's, as the host tools read them.
#include <gtest/gtest.h>

#include "../repo_file.hpp"
#include "cell/cell_setup.hpp"
#include "parry/irb1600_collision.hpp"

namespace {

TEST(Irb1600Collision, PrimitivesAreTheUrdfs) {
    for (const char* urdf_cell : {"board/sim/cell.toml", "tests/cells/tiny.toml"}) {
        parry::CellSetup cell;
        std::string error;
        ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file(urdf_cell), cell, error)) << error;
        const std::vector<parry::LinkPrimitive> from_urdf = parry::link_primitives(cell.robot);
        parry::LinkPrimitive firmware[parry::kIrb1600PrimitiveCount];
        ASSERT_EQ(static_cast<int>(from_urdf.size()), parry::irb1600_6_12_primitives(firmware));
        for (std::size_t i = 0; i < from_urdf.size(); ++i) {
            const parry::LinkPrimitive& a = from_urdf[i];
            const parry::LinkPrimitive& b = firmware[i];
            EXPECT_EQ(a.link, b.link) << i;
            EXPECT_EQ(a.kind, b.kind) << i;
            EXPECT_LT((a.p0 - b.p0).norm(), 1e-15) << i;
            EXPECT_LT((a.p1 - b.p1).norm(), 1e-15) << i;
            EXPECT_EQ(a.radius, b.radius) << i;
            EXPECT_LT((a.half - b.half).norm(), 1e-15) << i;
            EXPECT_LT((a.rotation - b.rotation).norm(), 1e-15) << i;
        }
        // The arm lengths the firmware uses are the URDF's too.
        const parry::ArmGeometry g = parry::irb1600_6_12_geometry();
        EXPECT_EQ(g.c2, cell.geometry().c2);
        EXPECT_EQ(g.c3, cell.geometry().c3);
        EXPECT_EQ(g.c4, cell.geometry().c4);
    }
}

}  // namespace
