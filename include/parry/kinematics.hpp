#pragma once
// Closed-form forward and inverse kinematics of the ABB IRB 1600 in the ROS-Industrial joint
// convention (irb1600.md §1.2 and §4). Firmware-grade: fixed-size Eigen, no heap, no exceptions,
// no I/O. SI units and radians.
//
// The arm is the OPW family with no lateral offset (b = 0) and no elbow offset (a2 = 0): all
// joint origins have zero rpy, the axes are z, y, y, x, y, x, and tool0 is the flange pitched
// +90 degrees about y (so tool0 z points out of the flange). tools/cell/robot_model checks that
// a URDF has exactly this shape before its lengths are used here.
#include <Eigen/Geometry>
#include <numbers>

#include "parry/joints.hpp"

namespace parry {

struct ArmGeometry {
    double a1 = 0.0;  // m, J1 axis to J2 axis, horizontal (shoulder offset)
    double c1 = 0.0;  // m, base plane to J2 axis height
    double c2 = 0.0;  // m, J2 axis to J3 axis (upper arm)
    double c3 = 0.0;  // m, J3 axis to wrist centre (J5 axis) along the forearm
    double c4 = 0.0;  // m, wrist centre to flange face (tool0 origin)
    // m, J3 axis to the origin of link_4's frame along the forearm. It does not change where
    // tool0 goes, but link_4's collision primitives are expressed in that frame.
    double j4_frame_offset = 0.0;
};

// Two unit vectors completing the unit `axis` to a right-handed orthonormal frame (e1, e2, axis),
// e.g. a plate's in-plane axes around its normal.
void complete_frame(const Eigen::Vector3d& axis, Eigen::Vector3d& e1, Eigen::Vector3d& e2);

// IRB 1600-6/1.2 (irb1600.md §4.1, ROS-I joint origins §1.2).
[[nodiscard]] constexpr ArmGeometry irb1600_6_12_geometry() {
    return ArmGeometry{0.150, 0.4865, 0.475, 0.600, 0.065, 0.300};
}

// forward_links fills frames in this order: index i in 0..5 is base_link -> link_(i+1),
// index kTool0Frame is base_link -> tool0. base_link itself is the identity and is not stored.
inline constexpr int kArmFrameCount = 7;
inline constexpr int kTool0Frame = 6;

namespace kinematics_detail {
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace kinematics_detail

// base_link -> link_1 ... link_6 and tool0; see kArmFrameCount for the index meaning.
void forward_links(const ArmGeometry& g, const JointVector& q, Eigen::Isometry3d out[kArmFrameCount]);

// base_link -> tool0.
[[nodiscard]] Eigen::Isometry3d forward_tool0(const ArmGeometry& g, const JointVector& q);

struct IkSolutions {
    static constexpr int kCapacity = 64;
    JointVector q[kCapacity];
    int count = 0;
    bool truncated = false;  // more solutions were within the limits than kCapacity holds
};

// Below this sin(J5) the wrist counts as singular: only J4 + J6 is defined, so J4 is taken from
// the caller. Above it J4 comes from atan2 of entries of size sin(J5); at 1e-10 that still
// leaves J4 within ~1e-6 rad, and J6 is solved from the remaining rotation, so the pose stays
// exact whatever small error J4 has.
inline constexpr double kWristSingularSin = 1e-10;
// Solutions closer than this (max-abs, rad) are one solution. Degenerate branches (elbow
// straight, where acos has infinite slope) differ only by rounding noise of ~1e-8 rad; 1e-6 rad
// moves the shield by about 1 um, far below the robot's 50 um repeatability.
inline constexpr double kIkDuplicateTolerance = 1e-6;
// A solution this far (rad) outside a limit, through rounding, is clamped onto the limit
// instead of being rejected, so targets placed exactly on a limit come back.
inline constexpr double kIkLimitTolerance = 1e-12;
// Elbow-triangle cosine slack: poses at full stretch must not be lost to rounding.
inline constexpr double kIkReachTolerance = 1e-12;

// All joint vectors within `limits` that put tool0 at `T_base_tool0` (base_link frame; its
// rotation must be orthonormal). Returns how many were written to `out` (0 = unreachable).
//
// Order, fixed for a given pose: J1 facing the wrist centre before J1 turned away ("over the
// head"); within each, the elbow angle phi = J3 + pi/2 positive before negative; within each,
// the wrist with J5 >= 0 before the flipped wrist (J4 + pi, -J5, J6 + pi); each of these then
// expanded into its 2*pi-equivalents (src/core/kinematics.cpp). Near-identical
// solutions are kept once (kIkDuplicateTolerance).
//
// Singularities: at the wrist singularity (|sin J5| < kWristSingularSin) J4 is set to
// `j4_when_wrist_singular` (pass the current J4 to avoid a needless wrist spin), J6 takes the
// rest and the flipped wrist is not listed separately. With the wrist centre on the J1 axis,
// J1 = 0 (and pi).
[[nodiscard]] int inverse_tool0(const ArmGeometry& g, const JointLimits& limits, const Eigen::Isometry3d& T_base_tool0,
                                IkSolutions& out, double j4_when_wrist_singular = 0.0);

// Index of the solution with the smallest largest-joint difference from `reference` (the first
// such on ties), or -1 when there is none.
[[nodiscard]] int nearest_solution_to(const IkSolutions& solutions, const JointVector& reference);

}  // namespace parry
