#pragma once
// The EgmSensor a joint-streaming sensor sends: position reference and speedRef (rad, rad/s in;
// degrees on the wire, egm.md §2.5), header mtype CORRECTION.
#include "parry/egm_messages.hpp"

namespace parry::sim {

[[nodiscard]] inline EgmSensor joint_reference(const JointVector& position, const JointVector& speed,
                                               std::uint32_t seqno = 0, std::uint32_t tm = 0) {
    EgmSensor s;
    s.has_header = true;
    s.header = {true, seqno, true, tm, true, EgmMessageType::kCorrection};
    s.has_planned = true;
    s.planned.has_joints = true;
    s.planned.joints = egm_joints_to_degrees(position);
    s.has_speed_ref = true;
    s.speed_ref.has_joints = true;
    s.speed_ref.joints = egm_joints_to_degrees(speed);
    return s;
}

}  // namespace parry::sim
