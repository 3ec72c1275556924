// The names of include/parry/table_format.hpp's codes.
#include "parry/table_format.hpp"

namespace parry::table {

const char* unreachable_name(Unreachable why) {
    switch (why) {
        case Unreachable::kPinched: return "pinched";
        case Unreachable::kNotCovered: return "not-covered";
        case Unreachable::kNoIk: return "no-ik";
        case Unreachable::kAllColliding: return "all-colliding";
        case Unreachable::kTooSlow: return "too-slow";
        case Unreachable::kOtherShard: return "other-shard";
    }
    return "unknown";
}

}  // namespace parry::table
