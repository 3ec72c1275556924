#include "execute/motion_certifier.hpp"

namespace parry::execute {

const char* certification_name(Certification c) {
    switch (c) {
        case Certification::kCertified: return "certified";
        case Certification::kColliding: return "colliding";
        case Certification::kBudgetExceeded: return "budget-exceeded";
    }
    return "?";
}

}  // namespace parry::execute
