#pragma once
// The MotionCertifier of parryd: the cell's collision model (include/parry/collision_model.hpp)
// certifies a generated motion by its swept-margin sampling, in bounded time.
#include "execute/motion_certifier.hpp"
#include "parry/collision_model.hpp"

namespace parry::execute {

class CollisionCertifier final : public MotionCertifier {
public:
    // Joint step between two samples: 0.01 rad keeps the swept margin near 12 mm on the IRB 1600
    // (23 mm at 0.02 rad refused aims with 2 cm to spare); 4096 samples cover a motion of 5.2 s.
    static constexpr double kMaxStep = 0.01;  // rad
    static constexpr int kMaxSamples = 4096;

    // `model` must outlive this; `min_clearance` (m) is required beyond the model's margins.
    // `max_velocity`: the joint speed limits the model samples motions for (rad/s).
    CollisionCertifier(const CollisionModel& model, double min_clearance, const JointVector& max_velocity);

    [[nodiscard]] Certification certify(const AimMotion& motion) const override;
    [[nodiscard]] bool pose_clear(const JointVector& q) const override;

private:
    const CollisionModel& model_;
    double min_clearance_;
    double pose_clearance_;  // m: min_clearance plus the swept margin every certified sample needs
};

}  // namespace parry::execute
