#pragma once
// The robot as the host tools need it, read from a URDF (board/robots/*.urdf) and checked
// against what include/parry/kinematics.hpp assumes: a serial chain base_link -> six revolute
// joints (axes z, y, y, x, y, x, zero rpy, OPW lengths with b = 0 and a2 = 0) -> fixed joints ->
// tool0 = flange pitched +90 degrees about y. Anything else is refused with a message naming the
// file and the problem, so the closed-form IK can never silently disagree with the URDF.
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "parry/cell_config.hpp"
#include "parry/joints.hpp"
#include "parry/kinematics.hpp"

namespace parry {

// The set of points within `radius` of the segment p0-p1, in its link's frame. p0 == p1 is a
// sphere. In the URDF: a <cylinder> over the segment plus a <sphere> at each end, or a lone
// <sphere>.
struct CapsulePrimitive {
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero();  // m
    Eigen::Vector3d p1 = Eigen::Vector3d::Zero();  // m
    double radius = 0.0;                           // m
};

// An oriented box in its link's frame.
struct BoxPrimitive {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();        // m
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // link <- box axes
    Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // m, along the box axes
};

// mass == 0 means the link carries no inertial (the paper model's fixed base).
struct LinkInertial {
    double mass = 0.0;                                  // kg
    Eigen::Vector3d com = Eigen::Vector3d::Zero();      // m, link frame
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // kg m^2, about the COM, link axes
};

struct LinkBody {
    std::string name;
    LinkInertial inertial;
    std::vector<CapsulePrimitive> capsules;
    std::vector<BoxPrimitive> boxes;
};

struct ChainJoint {
    std::string name;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent link -> joint frame at q = 0
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // in the joint frame
};

struct RobotModel {
    std::string urdf_path;
    std::string robot_name;
    ArmGeometry geometry;
    // Position and velocity limits from the URDF. Acceleration and jerk stay zero: ABB publishes
    // none, and the cell config supplies the project's assumptions.
    JointLimits limits;
    InertialSet inertial_set = InertialSet::kPaperModel;  // identified from the link masses
    LinkBody base_link;
    // arm_links[i] is link_(i+1); forward_links(geometry, q, frames) poses it as frames[i].
    std::array<LinkBody, kJointCount> arm_links;
    std::array<ChainJoint, kJointCount> joints;                        // joints[i] moves arm_links[i]
    Eigen::Isometry3d link6_to_tool0 = Eigen::Isometry3d::Identity();  // the fixed joints, composed
};

// Reads, parses and checks `urdf_path`. On failure returns false, leaves `out` unspecified and
// says why in `error` (file name first). Not thread-safe: while urdfdom parses, its messages are
// captured through console_bridge's process-wide output handler.
[[nodiscard]] bool load_robot_model(const std::string& urdf_path, RobotModel& out, std::string& error);

// As above, and also requires the URDF's link masses to be those of `declared` (the cell
// config's inertials key), so a cell cannot pair one inertial set's name with another's file.
[[nodiscard]] bool load_robot_model(const std::string& urdf_path, InertialSet declared, RobotModel& out,
                                    std::string& error);

// The same checks on URDF text already in memory; `source_name` stands in for the file name in
// messages.
[[nodiscard]] bool parse_robot_model(const std::string& urdf_xml, const std::string& source_name, RobotModel& out,
                                     std::string& error);

[[nodiscard]] const char* inertial_set_name(InertialSet set);

// Forward kinematics by multiplying the URDF's joint origins and axis rotations, independent of
// the closed form in kinematics.hpp (the tests check one against the other). Frame order as in
// forward_links: link_1 .. link_6, then tool0.
void chain_forward_links(const RobotModel& model, const JointVector& q, Eigen::Isometry3d out[kArmFrameCount]);
[[nodiscard]] Eigen::Isometry3d chain_forward_tool0(const RobotModel& model, const JointVector& q);

}  // namespace parry
