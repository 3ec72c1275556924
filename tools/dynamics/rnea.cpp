#include "dynamics/rnea.hpp"

#include <Eigen/Geometry>

namespace parry::dynamics {

JointVector inverse_dynamics(const RobotModel& robot, const JointVector& q, const JointVector& qd,
                             const JointVector& qdd, double gravity, double tool_mass,
                             const Eigen::Vector3d& tool_com) {
    // Forward pass in each link's own frame: angular velocity w, angular acceleration dw, linear
    // acceleration a of the frame origin (gravity folded in as an upward base acceleration).
    Eigen::Matrix3d R[kJointCount];  // parent <- link
    Eigen::Vector3d p[kJointCount];  // link origin in the parent frame
    Eigen::Vector3d w[kJointCount], dw[kJointCount], a[kJointCount], axis[kJointCount];
    Eigen::Vector3d w_parent = Eigen::Vector3d::Zero(), dw_parent = Eigen::Vector3d::Zero();
    Eigen::Vector3d a_parent(0.0, 0.0, gravity);
    for (int i = 0; i < kJointCount; ++i) {
        const ChainJoint& joint = robot.joints[static_cast<std::size_t>(i)];
        axis[i] = joint.axis.normalized();
        R[i] = joint.origin.linear() * Eigen::AngleAxisd(q[i], axis[i]).toRotationMatrix();
        p[i] = joint.origin.translation();
        const Eigen::Matrix3d Rt = R[i].transpose();
        w[i] = Rt * w_parent + qd[i] * axis[i];
        dw[i] = Rt * dw_parent + qdd[i] * axis[i] + (Rt * w_parent).cross(qd[i] * axis[i]);
        a[i] = Rt * (a_parent + dw_parent.cross(p[i]) + w_parent.cross(w_parent.cross(p[i])));
        w_parent = w[i];
        dw_parent = dw[i];
        a_parent = a[i];
    }
    // Backward pass: force f and moment n each link exerts on its child side, about its origin.
    JointVector tau = JointVector::Zero();
    Eigen::Vector3d f_child = Eigen::Vector3d::Zero(), n_child = Eigen::Vector3d::Zero();
    for (int i = kJointCount - 1; i >= 0; --i) {
        LinkInertial body = robot.arm_links[static_cast<std::size_t>(i)].inertial;
        Eigen::Vector3d f = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
        auto add_body = [&](double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia) {
            if (mass <= 0.0) return;
            const Eigen::Vector3d a_com = a[i] + dw[i].cross(com) + w[i].cross(w[i].cross(com));
            const Eigen::Vector3d force = mass * a_com;
            f += force;
            n += com.cross(force) + inertia * dw[i] + w[i].cross(inertia * w[i]);
        };
        add_body(body.mass, body.com, body.inertia);
        if (i == kJointCount - 1) add_body(tool_mass, tool_com, Eigen::Matrix3d::Zero());
        if (i + 1 < kJointCount) {
            f += R[i + 1] * f_child;
            n += R[i + 1] * n_child + p[i + 1].cross(R[i + 1] * f_child);
        }
        tau[i] = n.dot(axis[i]);
        f_child = f;
        n_child = n;
    }
    return tau;
}

}  // namespace parry::dynamics
