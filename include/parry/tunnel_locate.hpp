#pragma once
// Which tunnel a projectile takes: the cell where its path first enters the outer dome D_o and
// the cell where it then first enters the inner dome D_i. Constant time (two cuboids, one
// quadratic per face each), no allocation: shared by the firmware query and the host tools.
#include <cstdint>

#include "parry/dome.hpp"

namespace parry {

enum class LocateStatus : std::uint8_t {
    kFound = 0,
    kMissesOuter,        // the path never enters D_o
    kStartsInsideOuter,  // already inside D_o at t = 0: too late to say where it came in
    kMissesInner,        // enters D_o but never D_i: no threat
    kOuterFaceNotCut,    // enters D_o through a face without cells
    kInnerFaceNotCut,    // enters D_i through a face without cells
};

[[nodiscard]] const char* locate_status_name(LocateStatus status);

struct TunnelLocation {
    LocateStatus status = LocateStatus::kMissesOuter;
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    BoxEntry outer;  // time and point of entry into D_o
    BoxEntry inner;  // time and point of entry into D_i
};

// `path` is in the world frame of the domes.
[[nodiscard]] TunnelLocation locate_tunnel(const DomeGrid& outer, const DomeGrid& inner, const BallisticPath& path);

}  // namespace parry
