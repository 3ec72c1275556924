// The unit boundary of include/parry/egm_messages.hpp: wire degrees <-> firmware radians.
#include "parry/egm_messages.hpp"

namespace parry {

bool egm_joints_to_radians(const EgmValues& degrees, JointVector& radians) {
    if (degrees.count != static_cast<std::size_t>(kJointCount)) return false;
    for (int i = 0; i < kJointCount; ++i) radians[i] = degrees_to_radians(degrees.values[i]);
    return true;
}

EgmValues egm_joints_to_degrees(const JointVector& radians) {
    EgmValues degrees;
    for (int i = 0; i < kJointCount; ++i) degrees.values[i] = radians_to_degrees(radians[i]);
    degrees.count = static_cast<std::size_t>(kJointCount);
    return degrees;
}

}  // namespace parry
