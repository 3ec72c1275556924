// Which tunnel a path takes, include/parry/tunnel_locate.hpp.
#include "parry/tunnel_locate.hpp"

namespace parry {

const char* locate_status_name(LocateStatus status) {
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

TunnelLocation locate_tunnel(const DomeGrid& outer, const DomeGrid& inner, const BallisticPath& path) {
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
