#include "execute/collision_certifier.hpp"

namespace parry::execute {

CollisionCertifier::CollisionCertifier(const CollisionModel& model, double min_clearance,
                                       const JointVector& max_velocity)
    : model_(model),
      min_clearance_(min_clearance),
      pose_clearance_(min_clearance + model.swept_margin(kMaxStep / max_velocity.maxCoeff())) {}

Certification CollisionCertifier::certify(const AimMotion& motion) const {
    const auto position_at = [&motion](double t) {
        JointVector q, qd, qdd;
        motion.sample(t, q, qd, qdd);
        return q;
    };
    const CertifyResult r =
        model_.certify_motion(position_at, motion.duration(), kMaxStep, min_clearance_, kMaxSamples);
    switch (r.status) {
        case CertifyStatus::kCertified: return Certification::kCertified;
        case CertifyStatus::kBudgetExceeded: return Certification::kBudgetExceeded;
        default: return Certification::kColliding;  // colliding, or a motion it cannot vouch for
    }
}

bool CollisionCertifier::pose_clear(const JointVector& q) const {
    return model_.clearance_capped(q, pose_clearance_) >= pose_clearance_;
}

}  // namespace parry::execute
