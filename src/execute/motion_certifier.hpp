#pragma once
// Certifies a joint-space motion collision-free before the arm is sent along it: every motion
// parryd generates online (continuous interception's aims, their way home, the recovery after a
// fault) passes here first. The collision model's certificate (include/parry/collision_model.hpp)
// behind an interface, so the aim search and the streamer are tested without a cell.
#include "execute/aim_motion.hpp"

namespace parry::execute {

enum class Certification : std::uint8_t {
    kCertified = 0,
    kColliding,       // some configuration along it is closer than the required clearance
    kBudgetExceeded,  // certifying it would take more samples than allowed
};
[[nodiscard]] const char* certification_name(Certification c);

class MotionCertifier {
public:
    virtual ~MotionCertifier() = default;
    // The motion from t = 0 to its duration.
    [[nodiscard]] virtual Certification certify(const AimMotion& motion) const = 0;
    // Whether the arm may stand still at `q` (the end of any certified motion must): a cheap
    // first test before a candidate is worth a motion.
    [[nodiscard]] virtual bool pose_clear(const JointVector& q) const = 0;
};

}  // namespace parry::execute
