// [robot] (its limits and drives), [shield], [ball] and [protected_object]
#include "core/cell_toml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace parry::cell_toml_detail {

bool Reader::read_robot(const toml::table& root, RobotConfig& robot) {
    const toml::table* t = nullptr;
    if (!table(root, "", "robot", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"urdf",     "variant",         "inertials",        "base_xy",
                                            "base_yaw", "pedestal_height", "pedestal_half_xy", "home",
                                            "limits",   "drives"};
    if (!check_keys(*t, "robot", kKeys, count_of(kKeys), "[robot]")) return false;

    std::string_view urdf;
    std::uint32_t urdf_line = 0;
    if (!string(*t, "robot", "urdf", urdf, urdf_line)) return false;
    if (!resolve_urdf(urdf, urdf_line, robot.urdf_path)) return false;

    int variant = 0;
    if (!choice(*t, "robot", "variant", kRobotVariants, count_of(kRobotVariants), variant)) return false;
    std::snprintf(robot.variant, sizeof robot.variant, "%s", kRobotVariants[variant]);

    int inertials = 0;
    if (!choice(*t, "robot", "inertials", kInertialSetNames, count_of(kInertialSetNames), inertials)) return false;
    robot.inertials = static_cast<InertialSet>(inertials);

    if (!numbers(*t, "robot", "base_xy", 2, kCoordinate, robot.base_xy.data())) return false;
    if (!number(*t, "robot", "base_yaw", kYaw, robot.base_yaw)) return false;
    if (!number(*t, "robot", "pedestal_height", kPedestalHeight, robot.pedestal_height)) return false;
    if (!numbers(*t, "robot", "pedestal_half_xy", 2, kPedestalHalf, robot.pedestal_half_xy.data())) return false;
    if (robot.pedestal_height > 0.0) {
        for (int i = 0; i < 2; ++i) {
            if (robot.pedestal_half_xy[i] > 0.0) continue;
            return fail(ConfigStatus::kInconsistent, element_line(*t, "pedestal_half_xy", static_cast<std::size_t>(i)),
                        "robot.pedestal_half_xy[%d] = 0 is out of range: must be > 0 when robot.pedestal_height "
                        "(%.10g) > 0",
                        i, robot.pedestal_height);
        }
    }

    if (!read_limits(*t, robot.limits) || !read_drives(*t, robot.drives)) return false;

    if (!numbers(*t, "robot", "home", kJointCount, kJointAngle, robot.home.data())) return false;
    for (int i = 0; i < kJointCount; ++i) {
        if (robot.home[i] >= robot.limits.lower[i] && robot.home[i] <= robot.limits.upper[i]) continue;
        return fail(ConfigStatus::kOutOfRange, element_line(*t, "home", static_cast<std::size_t>(i)),
                    "robot.home[%d] = %.10g is out of range: must be within robot.limits.lower[%d] .. "
                    "robot.limits.upper[%d] (%.10g .. %.10g rad)",
                    i, robot.home[i], i, i, robot.limits.lower[i], robot.limits.upper[i]);
    }
    return true;
}

bool Reader::read_limits(const toml::table& robot, JointLimits& limits) {
    const toml::table* t = nullptr;
    if (!table(robot, "robot", "limits", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"lower", "upper", "velocity", "acceleration", "jerk"};
    if (!check_keys(*t, "robot.limits", kKeys, count_of(kKeys), "[robot.limits]")) return false;
    if (!numbers(*t, "robot.limits", "lower", kJointCount, kJointAngle, limits.lower.data())) return false;
    if (!numbers(*t, "robot.limits", "upper", kJointCount, kJointAngle, limits.upper.data())) return false;
    for (int i = 0; i < kJointCount; ++i) {
        if (limits.lower[i] < limits.upper[i]) continue;
        return fail(ConfigStatus::kInconsistent, element_line(*t, "upper", static_cast<std::size_t>(i)),
                    "robot.limits.upper[%d] = %.10g is out of range: must be > robot.limits.lower[%d] (%.10g)", i,
                    limits.upper[i], i, limits.lower[i]);
    }
    return numbers(*t, "robot.limits", "velocity", kJointCount, kJointVelocity, limits.velocity.data()) &&
           numbers(*t, "robot.limits", "acceleration", kJointCount, kJointAcceleration, limits.acceleration.data()) &&
           numbers(*t, "robot.limits", "jerk", kJointCount, kJointJerk, limits.jerk.data());
}

// [robot.drives]: optional; inside it only `torque` is required. Not part of cell_hash().
bool Reader::read_drives(const toml::table& robot, DriveConfig& drives) {
    drives = DriveConfig{};
    const toml::table* t = nullptr;
    if (!table(robot, "robot", "drives", Need::kOptional, t)) return false;
    if (t == nullptr) return true;
    static constexpr const char* kKeys[] = {"torque",   "torque_at_max_speed", "viscous",       "coulomb",
                                            "armature", "servo_bandwidth",     "tracking_limit"};
    auto optional_joints = [&](const char* key, const Range& range, JointVector& out) {
        return t->get(key) == nullptr || numbers(*t, "robot.drives", key, kJointCount, range, out.data());
    };
    drives.present = true;
    return check_keys(*t, "robot.drives", kKeys, count_of(kKeys), "[robot.drives]") &&
           numbers(*t, "robot.drives", "torque", kJointCount, kDriveTorque, drives.torque.data()) &&
           optional_joints("torque_at_max_speed", kTorqueFraction, drives.torque_at_max_speed) &&
           optional_joints("viscous", kFrictionViscous, drives.viscous) &&
           optional_joints("coulomb", kFrictionCoulomb, drives.coulomb) &&
           optional_joints("armature", kArmature, drives.armature) &&
           number(*t, "robot.drives", "servo_bandwidth", kServoBandwidth, drives.servo_bandwidth, Need::kOptional) &&
           optional_joints("tracking_limit", kTrackingLimit, drives.tracking_limit);
}

bool Reader::read_shield(const toml::table& root, ShieldConfig& shield) {
    const toml::table* t = nullptr;
    if (!table(root, "", "shield", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"side", "thickness", "offset", "mass"};
    return check_keys(*t, "shield", kKeys, count_of(kKeys), "[shield]") &&
           number(*t, "shield", "side", kShieldSide, shield.side) &&
           number(*t, "shield", "thickness", kShieldThickness, shield.thickness) &&
           number(*t, "shield", "offset", kShieldOffset, shield.offset) &&
           number(*t, "shield", "mass", kShieldMass, shield.mass);
}

// [ball]: radius required; restitution and friction (the simulator's contacts, not hashed) optional.
bool Reader::read_ball(const toml::table& root, CellConfig& cell) {
    const toml::table* t = nullptr;
    if (!table(root, "", "ball", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"radius", "restitution", "friction"};
    cell.ball_contact = BallContactConfig{};
    return check_keys(*t, "ball", kKeys, count_of(kKeys), "[ball]") &&
           number(*t, "ball", "radius", kBallRadius, cell.ball_radius) &&
           number(*t, "ball", "restitution", kBallRestitution, cell.ball_contact.restitution, Need::kOptional) &&
           number(*t, "ball", "friction", kBallFriction, cell.ball_contact.friction, Need::kOptional);
}

bool Reader::read_protected_object(const toml::table& root, AxisBox& box) {
    const toml::table* t = nullptr;
    if (!table(root, "", "protected_object", Need::kRequired, t)) return false;
    static constexpr const char* kKeys[] = {"center", "half"};
    return check_keys(*t, "protected_object", kKeys, count_of(kKeys), "[protected_object]") &&
           numbers(*t, "protected_object", "center", 3, kCoordinate, box.center.data()) &&
           numbers(*t, "protected_object", "half", 3, kBoxHalf, box.half.data());
}

}  // namespace parry::cell_toml_detail
