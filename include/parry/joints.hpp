#pragma once
// Joint-space types shared by firmware and host tools. SI units and radians throughout.
#include <Eigen/Core>

namespace parry {

inline constexpr int kJointCount = 6;
using JointVector = Eigen::Matrix<double, kJointCount, 1>;

// Per-joint limits. Accelerations and jerks are project assumptions (ABB publishes none);
// the cell config says so next to the values.
struct JointLimits {
    JointVector lower = JointVector::Zero();         // rad
    JointVector upper = JointVector::Zero();         // rad
    JointVector velocity = JointVector::Zero();      // rad/s
    JointVector acceleration = JointVector::Zero();  // rad/s^2
    JointVector jerk = JointVector::Zero();          // rad/s^3

    [[nodiscard]] bool contains(const JointVector& q) const {
        return ((q - lower).array() >= 0.0).all() && ((upper - q).array() >= 0.0).all();
    }
};

}  // namespace parry
