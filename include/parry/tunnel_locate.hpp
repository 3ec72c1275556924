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

[[nodiscard]] inline const char* locate_status_name(LocateStatus status) {
    switch (status) {
        case LocateStatus::kFound: return "found";
        case LocateStatus::kMissesOuter: return "misses-outer-dome";
        case LocateStatus::kStartsInsideOuter: return "starts-inside-outer-dome";
        case LocateStatus::kMissesInner: return "misses-inner-dome";
        case LocateStatus::kOuterFaceNotCut: return "outer-face-not-cut";
        case LocateStatus::kInnerFaceNotCut: return "inner-face-not-cut";
    }
    return "unknown";
}

struct TunnelLocation {
    LocateStatus status = LocateStatus::kMissesOuter;
    std::int32_t outer_cell = -1;
    std::int32_t inner_cell = -1;
    BoxEntry outer;  // time and point of entry into D_o
    BoxEntry inner;  // time and point of entry into D_i
};

// `path` is in the world frame of the domes.
[[nodiscard]] inline TunnelLocation locate_tunnel(const DomeGrid& outer, const DomeGrid& inner,
                                                  const BallisticPath& path) {
    TunnelLocation location;
    location.outer = first_entry(outer.center, outer.half, path);
    if (location.outer.started_inside) {
        location.status = LocateStatus::kStartsInsideOuter;
        return location;
    }
    if (!location.outer.found) {
        location.status = LocateStatus::kMissesOuter;
        return location;
    }
    location.outer_cell = outer.cell_at(location.outer.face, location.outer.point);
    location.inner = first_entry(inner.center, inner.half, path);
    if (!location.inner.found || location.inner.time < location.outer.time) {
        location.status = LocateStatus::kMissesInner;
        return location;
    }
    location.inner_cell = inner.cell_at(location.inner.face, location.inner.point);
    if (location.outer_cell < 0) {
        location.status = LocateStatus::kOuterFaceNotCut;
    } else if (location.inner_cell < 0) {
        location.status = LocateStatus::kInnerFaceNotCut;
    } else {
        location.status = LocateStatus::kFound;
    }
    return location;
}

}  // namespace parry
