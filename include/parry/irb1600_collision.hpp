#pragma once
// The IRB 1600-6/1.2's collision primitives, for the firmware, which does not parse URDFs: the
// same values the host tools read from board/robots/irb1600_6_12.urdf (and its estimate-250kg
// twin, whose collisions are identical), in the same order (link_primitives() in
// tools/cell/cell_setup.hpp), as irb1600_6_12_geometry() is the same arm's lengths.
// tests/unit/irb1600_collision_test.cpp holds the two to the URDF.
#include "parry/collision_model.hpp"

namespace parry {

inline constexpr int kIrb1600PrimitiveCount = 7;

// Fills `out` (capacity kIrb1600PrimitiveCount) and returns the count.
int irb1600_6_12_primitives(LinkPrimitive out[kIrb1600PrimitiveCount]);

}  // namespace parry
