#pragma once
// One planned intercept trajectory as the planner makes it and the table file stores it
// (table/table_file.hpp): a clamped B-spline from home to the shield pose, with what the table
// keeps beside it.
#include <Eigen/Core>
#include <vector>

#include "parry/joints.hpp"

namespace parry {

struct TrajectoryData {
    int degree = 3;                           // 1..table::kMaxDegree
    std::vector<JointVector> control_points;  // degree+1 .. table::kMaxControlPoints
    double duration = 0.0;                    // s
    double block_time = 0.0;                  // s
    double centerline_distance = 0.0;         // m
    Eigen::Vector3d shield_position = Eigen::Vector3d::Zero();
    Eigen::Vector3d shield_normal = Eigen::Vector3d::Zero();
    JointVector goal = JointVector::Zero();

    // Exact (bitwise for doubles apart from +-0/NaN) equality, for tests.
    [[nodiscard]] bool operator==(const TrajectoryData& other) const {
        if (degree != other.degree || control_points.size() != other.control_points.size()) return false;
        for (std::size_t i = 0; i < control_points.size(); ++i) {
            if (control_points[i] != other.control_points[i]) return false;
        }
        return duration == other.duration && block_time == other.block_time &&
               centerline_distance == other.centerline_distance && shield_position == other.shield_position &&
               shield_normal == other.shield_normal && goal == other.goal;
    }
};

}  // namespace parry
