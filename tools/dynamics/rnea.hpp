#pragma once
// Inverse dynamics of the arm by the recursive Newton-Euler algorithm (Luh, Walker, Paul 1980),
// on the URDF's chain and inertials (RobotModel): joint torques for q, q', q'' with the base
// fixed and gravity along -z of the base frame. Used for the joint torques of Table II; checked
// against MuJoCo's mj_inverse in tests/unit/rnea_test.cpp.
#include "cell/robot_model.hpp"

namespace parry::dynamics {

// tool_mass > 0 adds a point mass (e.g. the shield) at tool_com, in link_6's frame.
[[nodiscard]] JointVector inverse_dynamics(const RobotModel& robot, const JointVector& q, const JointVector& qd,
                                           const JointVector& qdd, double gravity = 9.81, double tool_mass = 0.0,
                                           const Eigen::Vector3d& tool_com = Eigen::Vector3d::Zero());

}  // namespace parry::dynamics
