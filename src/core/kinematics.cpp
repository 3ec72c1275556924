// The closed-form kinematics of include/parry/kinematics.hpp.
#include "parry/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace parry {

namespace {

using kinematics_detail::kPi;
using kinematics_detail::kTwoPi;

Eigen::Matrix3d rot_x(double angle) {
    const double c = std::cos(angle);
    const double s = std::sin(angle);
    Eigen::Matrix3d m;
    m << 1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c;
    return m;
}

Eigen::Matrix3d rot_y(double angle) {
    const double c = std::cos(angle);
    const double s = std::sin(angle);
    Eigen::Matrix3d m;
    m << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
    return m;
}

Eigen::Matrix3d rot_z(double angle) {
    const double c = std::cos(angle);
    const double s = std::sin(angle);
    Eigen::Matrix3d m;
    m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
    return m;
}

// Ry(+90 deg) written out exactly: cos(pi/2) in floating point is 6e-17, not 0.
Eigen::Matrix3d flange_to_tool0_rotation() {
    Eigen::Matrix3d m;
    m << 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0;
    return m;
}

Eigen::Isometry3d make_isometry(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = rotation;
    T.translation() = translation;
    return T;
}

bool has_near_duplicate(const IkSolutions& solutions, const JointVector& candidate) {
    for (int i = 0; i < solutions.count; ++i) {
        if ((solutions.q[i] - candidate).cwiseAbs().maxCoeff() < kIkDuplicateTolerance) {
            return true;
        }
    }
    return false;
}

// Appends every 2*pi-equivalent of `q` whose joints all lie within `limits`, in ascending
// order of the turn count of J1, then J2, ... J6 (an odometer with J6 fastest).
void append_equivalents_within_limits(const JointVector& q, const JointLimits& limits, IkSolutions& out) {
    double first[kJointCount];
    int turn_count[kJointCount];
    for (int j = 0; j < kJointCount; ++j) {
        const double lower = limits.lower[j] - kIkLimitTolerance;
        const double upper = limits.upper[j] + kIkLimitTolerance;
        first[j] = q[j] + kTwoPi * std::ceil((lower - q[j]) / kTwoPi);
        if (!(first[j] <= upper)) return;
        // Bounded by the capacity so absurdly wide limits cannot overflow the int.
        const double extra_turns = std::floor((upper - first[j]) / kTwoPi);
        turn_count[j] = 1 + static_cast<int>(std::min(extra_turns, double{IkSolutions::kCapacity}));
    }
    int turn[kJointCount] = {};
    for (;;) {
        JointVector candidate;
        for (int j = 0; j < kJointCount; ++j) {
            candidate[j] = std::clamp(first[j] + kTwoPi * turn[j], limits.lower[j], limits.upper[j]);
        }
        if (!has_near_duplicate(out, candidate)) {
            if (out.count == IkSolutions::kCapacity) {
                out.truncated = true;
                return;
            }
            out.q[out.count++] = candidate;
        }
        int j = kJointCount - 1;
        while (j >= 0 && ++turn[j] == turn_count[j]) turn[j--] = 0;
        if (j < 0) return;
    }
}

}  // namespace

void complete_frame(const Eigen::Vector3d& axis, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
    const Eigen::Vector3d helper = std::abs(axis.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    e1 = helper.cross(axis).normalized();
    e2 = axis.cross(e1);
}

void forward_links(const ArmGeometry& g, const JointVector& q, Eigen::Isometry3d out[kArmFrameCount]) {
    const Eigen::Matrix3d R1 = rot_z(q[0]);
    const Eigen::Matrix3d R2 = R1 * rot_y(q[1]);
    const Eigen::Matrix3d R3 = R2 * rot_y(q[2]);
    const Eigen::Matrix3d R4 = R3 * rot_x(q[3]);
    const Eigen::Matrix3d R5 = R4 * rot_y(q[4]);
    const Eigen::Matrix3d R6 = R5 * rot_x(q[5]);

    const Eigen::Vector3d p1 = Eigen::Vector3d::Zero();
    const Eigen::Vector3d p2 = R1 * Eigen::Vector3d(g.a1, 0.0, g.c1);
    const Eigen::Vector3d p3 = p2 + R2 * Eigen::Vector3d(0.0, 0.0, g.c2);
    const Eigen::Vector3d p4 = p3 + R3 * Eigen::Vector3d(g.j4_frame_offset, 0.0, 0.0);
    const Eigen::Vector3d p5 = p4 + R4 * Eigen::Vector3d(g.c3 - g.j4_frame_offset, 0.0, 0.0);
    const Eigen::Vector3d p6 = p5 + R5 * Eigen::Vector3d(g.c4, 0.0, 0.0);

    out[0] = make_isometry(R1, p1);
    out[1] = make_isometry(R2, p2);
    out[2] = make_isometry(R3, p3);
    out[3] = make_isometry(R4, p4);
    out[4] = make_isometry(R5, p5);
    out[5] = make_isometry(R6, p6);
    out[kTool0Frame] = make_isometry(R6 * flange_to_tool0_rotation(), p6);
}

Eigen::Isometry3d forward_tool0(const ArmGeometry& g, const JointVector& q) {
    const double q23 = q[1] + q[2];
    const Eigen::Matrix3d R_base_link1 = rot_z(q[0]);
    const Eigen::Matrix3d R_base_flange = R_base_link1 * rot_y(q23) * rot_x(q[3]) * rot_y(q[4]) * rot_x(q[5]);
    // The wrist centre lies in the arm plane, which J1 turns about z.
    const Eigen::Vector3d wrist_in_arm_plane(g.a1 + g.c2 * std::sin(q[1]) + g.c3 * std::cos(q23), 0.0,
                                             g.c1 + g.c2 * std::cos(q[1]) - g.c3 * std::sin(q23));
    const Eigen::Vector3d flange = R_base_link1 * wrist_in_arm_plane + g.c4 * R_base_flange.col(0);
    return make_isometry(R_base_flange * flange_to_tool0_rotation(), flange);
}

int inverse_tool0(const ArmGeometry& g, const JointLimits& limits, const Eigen::Isometry3d& T_base_tool0,
                  IkSolutions& out, double j4_when_wrist_singular) {
    out.count = 0;
    out.truncated = false;
    if (!T_base_tool0.matrix().allFinite()) return 0;

    const Eigen::Matrix3d R_base_flange = T_base_tool0.linear() * flange_to_tool0_rotation().transpose();
    const Eigen::Vector3d wrist = T_base_tool0.translation() - g.c4 * R_base_flange.col(0);
    const double wrist_radius = std::hypot(wrist.x(), wrist.y());
    const double wrist_height = wrist.z() - g.c1;
    // The threshold only has to keep out atan2(0, 0), whose sign-of-zero answer is arbitrary.
    const double facing_j1 = wrist_radius < 1e-12 ? 0.0 : std::atan2(wrist.y(), wrist.x());

    for (int shoulder = 0; shoulder < 2; ++shoulder) {
        const double q1 = facing_j1 + (shoulder == 0 ? 0.0 : kPi);
        // Horizontal distance from the J2 axis to the wrist centre, along the arm plane.
        const double reach = (shoulder == 0 ? wrist_radius : -wrist_radius) - g.a1;
        const double cos_elbow =
            (reach * reach + wrist_height * wrist_height - g.c2 * g.c2 - g.c3 * g.c3) / (2.0 * g.c2 * g.c3);
        if (!(std::abs(cos_elbow) <= 1.0 + kIkReachTolerance)) continue;
        const double elbow_magnitude = std::acos(std::clamp(cos_elbow, -1.0, 1.0));

        for (int elbow = 0; elbow < 2; ++elbow) {
            const double phi = elbow == 0 ? elbow_magnitude : -elbow_magnitude;
            const double q3 = phi - 0.5 * kPi;
            // J2 is measured from vertical; the first atan2 is the wrist centre's direction
            // from the J2 axis, the second the upper arm's angle inside the elbow triangle.
            const double q2 =
                std::atan2(reach, wrist_height) - std::atan2(g.c3 * std::sin(phi), g.c2 + g.c3 * std::cos(phi));

            // What is left for the wrist is an X-Y-X Euler rotation Rx(J4) Ry(J5) Rx(J6).
            const Eigen::Matrix3d wrist_rotation = (rot_z(q1) * rot_y(q2 + q3)).transpose() * R_base_flange;
            const double sin_q5 = std::hypot(wrist_rotation(1, 0), wrist_rotation(2, 0));
            const bool singular = sin_q5 < kWristSingularSin;
            double q4 = 0.0;
            double q5 = 0.0;
            if (singular) {
                q4 = j4_when_wrist_singular;
                q5 = wrist_rotation(0, 0) >= 0.0 ? 0.0 : kPi;
            } else {
                q4 = std::atan2(wrist_rotation(1, 0), -wrist_rotation(2, 0));
                q5 = std::atan2(sin_q5, wrist_rotation(0, 0));
            }
            // J6 from the residual rotation, so it absorbs any error in J4.
            const Eigen::Matrix3d j6_rotation = (rot_x(q4) * rot_y(q5)).transpose() * wrist_rotation;
            const double q6 = std::atan2(j6_rotation(2, 1), j6_rotation(1, 1));

            JointVector q;
            q << q1, q2, q3, q4, q5, q6;
            append_equivalents_within_limits(q, limits, out);
            if (!singular) {
                q << q1, q2, q3, q4 + kPi, -q5, q6 + kPi;
                append_equivalents_within_limits(q, limits, out);
            }
        }
    }
    return out.count;
}

int nearest_solution_to(const IkSolutions& solutions, const JointVector& reference) {
    int best = -1;
    double best_distance = 0.0;
    for (int i = 0; i < solutions.count; ++i) {
        const double distance = (solutions.q[i] - reference).cwiseAbs().maxCoeff();
        if (best < 0 || distance < best_distance) {
            best = i;
            best_distance = distance;
        }
    }
    return best;
}

}  // namespace parry
