#include "robot_model.hpp"

#include <console_bridge/console.h>

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <utility>

namespace parry {
namespace {

// Joint origins are written in millimetres or finer; anything above this is a real offset.
constexpr double kLengthTolerance = 1e-9;     // m
constexpr double kAngleTolerance = 1e-9;      // rad
constexpr double kCapCentreTolerance = 1e-6;  // m, capsule end sphere vs cylinder end
constexpr double kMassRelativeTolerance = 1e-6;

const Eigen::Vector3d kExpectedAxes[kJointCount] = {
    Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY(),
    Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
};

// Link masses of each inertial set, base_link first (irb1600.md §7 and §2).
using LinkMasses = std::array<double, kJointCount + 1>;
constexpr LinkMasses kPaperModelMasses = {0.0, 44.6131, 8.3628, 16.0317, 2.9649, 0.1833, 0.0748};
// The upper arm of the estimate depends on the arm length: 25 kg at 1.2 m, 30 kg at 1.45 m.
constexpr double kLongUpperArm = 0.700;  // m, c2 of the x/1.45 variants
[[nodiscard]] LinkMasses estimate250_masses(double upper_arm) {
    const double link_2 = std::abs(upper_arm - kLongUpperArm) < 1e-6 ? 30.0 : 25.0;
    return {63.5, 95.0, link_2, 45.0, 12.0, 4.0, 0.5};
}

[[nodiscard]] std::string printf_string(const char* fmt, auto... args) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer, fmt, args...);
    return buffer;
}

[[nodiscard]] std::string vector_text(const Eigen::Vector3d& v) {
    return printf_string("(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
}

[[nodiscard]] Eigen::Vector3d to_eigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

[[nodiscard]] Eigen::Isometry3d to_eigen(const urdf::Pose& pose) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                     .normalized()
                     .toRotationMatrix();
    T.translation() = to_eigen(pose.position);
    return T;
}

[[nodiscard]] double rotation_angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// urdfdom reports parse errors through console_bridge, by default straight to stderr. While one
// of these lives it collects them instead, so they become part of our own message.
class ConsoleCapture final : public console_bridge::OutputHandler {
public:
    ConsoleCapture() { console_bridge::useOutputHandler(this); }
    ~ConsoleCapture() override { console_bridge::restorePreviousOutputHandler(); }
    ConsoleCapture(const ConsoleCapture&) = delete;
    ConsoleCapture& operator=(const ConsoleCapture&) = delete;

    void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
        if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
        if (!errors_.empty()) errors_ += "; ";
        errors_ += text;
    }
    [[nodiscard]] const std::string& errors() const { return errors_; }

private:
    std::string errors_;
};

// Each check method returns false after recording the first problem found.
class ModelReader {
public:
    ModelReader(const urdf::ModelInterface& urdf, std::string source, RobotModel& out)
        : urdf_(urdf), source_(std::move(source)), out_(out) {}

    [[nodiscard]] bool read() {
        out_ = RobotModel{};
        out_.urdf_path = source_;
        out_.robot_name = urdf_.getName();
        return read_chain() && read_joints() && read_geometry() && read_tool_frame() && read_links() &&
               identify_inertial_set();
    }
    [[nodiscard]] const std::string& error() const { return error_; }

private:
    bool fail(const std::string& what) {
        error_ = source_ + ": " + what;
        return false;
    }

    // Fills chain_links_ (base_link first, tool0 last) and chain_joints_ (parallel, one fewer).
    bool read_chain() {
        const urdf::LinkConstSharedPtr root = urdf_.getRoot();
        if (!root || root->name != "base_link") {
            return fail("the root link must be 'base_link' (found '" + (root ? root->name : std::string("none")) +
                        "')");
        }
        urdf::LinkConstSharedPtr link = urdf_.getLink("tool0");
        if (!link) return fail("no link named 'tool0'");
        for (; link; link = link->getParent()) {
            chain_links_.push_back(link);
            if (link->parent_joint) chain_joints_.push_back(link->parent_joint);
        }
        std::reverse(chain_links_.begin(), chain_links_.end());
        std::reverse(chain_joints_.begin(), chain_joints_.end());
        std::vector<urdf::LinkSharedPtr> all_links;
        urdf_.getLinks(all_links);
        for (const urdf::LinkSharedPtr& candidate : all_links) {
            bool on_chain = false;
            for (const urdf::LinkConstSharedPtr& chain_link : chain_links_) {
                on_chain = on_chain || chain_link->name == candidate->name;
            }
            if (!on_chain) {
                return fail("link '" + candidate->name +
                            "' is not on the base_link -> tool0 chain; parry models a serial arm "
                            "only, so its geometry would be lost");
            }
        }
        int revolute_count = 0;
        for (const urdf::JointConstSharedPtr& joint : chain_joints_) {
            if (joint->type == urdf::Joint::CONTINUOUS) {
                return fail("joint '" + joint->name + "' is continuous; the IK needs position limits on every joint");
            }
            const bool expected_type =
                revolute_count < kJointCount ? joint->type == urdf::Joint::REVOLUTE : joint->type == urdf::Joint::FIXED;
            if (!expected_type) {
                return fail(
                    printf_string("joint '%s' breaks the expected chain: six revolute "
                                  "joints from base_link, then only fixed joints to tool0 "
                                  "(found %d revolute before it)",
                                  joint->name.c_str(), revolute_count));
            }
            if (joint->type == urdf::Joint::REVOLUTE) ++revolute_count;
        }
        if (revolute_count != kJointCount) {
            return fail(printf_string("the base_link -> tool0 chain has %d revolute joints, not %d", revolute_count,
                                      kJointCount));
        }
        return true;
    }

    bool read_joints() {
        for (int i = 0; i < kJointCount; ++i) {
            const urdf::Joint& joint = *chain_joints_[i];
            ChainJoint& chain_joint = out_.joints[i];
            chain_joint.name = joint.name;
            chain_joint.origin = to_eigen(joint.parent_to_joint_origin_transform);
            chain_joint.axis = to_eigen(joint.axis);

            if (rotation_angle(chain_joint.origin.linear()) > kAngleTolerance) {
                return fail("joint '" + joint.name +
                            "' has a rotated origin; the closed-form IK needs rpy = 0 on every "
                            "revolute joint");
            }
            if ((chain_joint.axis - kExpectedAxes[i]).norm() > kAngleTolerance) {
                return fail(
                    printf_string("joint '%s' (joint %d from the base) has axis %s; the "
                                  "closed-form IK needs %s",
                                  joint.name.c_str(), i + 1, vector_text(chain_joint.axis).c_str(),
                                  vector_text(kExpectedAxes[i]).c_str()));
            }
            if (!joint.limits) return fail("joint '" + joint.name + "' has no <limit>");
            const double lower = joint.limits->lower;
            const double upper = joint.limits->upper;
            const double velocity = joint.limits->velocity;
            if (!(std::isfinite(lower) && std::isfinite(upper) && lower < upper)) {
                return fail(
                    printf_string("joint '%s' limits [%g, %g] are not an interval", joint.name.c_str(), lower, upper));
            }
            if (!(std::isfinite(velocity) && velocity > 0.0)) {
                return fail(
                    printf_string("joint '%s' velocity limit %g must be positive", joint.name.c_str(), velocity));
            }
            out_.limits.lower[i] = lower;
            out_.limits.upper[i] = upper;
            out_.limits.velocity[i] = velocity;
        }
        return true;
    }

    // The joint origins must be exactly the OPW shape with b = 0 and a2 = 0, written in the
    // parent link frames: J1 at the base origin, J2 at (a1, 0, c1), J3 at (0, 0, c2), J4 at
    // (d, 0, 0), J5 at (c3 - d, 0, 0), J6 at (c4, 0, 0).
    bool read_geometry() {
        struct FreeComponents {
            bool x, z;  // y is never free: any y offset is a lateral offset b
        };
        constexpr FreeComponents kFree[kJointCount] = {
            {false, false}, {true, true}, {false, true}, {true, false}, {true, false}, {true, false},
        };
        constexpr const char* kWhy[kJointCount] = {
            "J1 must sit at the base_link origin",
            "J2 must lie in the J1 plane (no lateral offset b)",
            "J3 must be straight above J2 at q = 0 (no lateral offset, no shoulder shift)",
            "J4 must lie on the forearm axis through J3 (no elbow offset a2, no lateral offset)",
            "J5 must lie on the J4 axis (spherical wrist)",
            "J6 must lie on the J4 axis (spherical wrist)",
        };
        Eigen::Vector3d offset[kJointCount];
        for (int i = 0; i < kJointCount; ++i) {
            offset[i] = out_.joints[i].origin.translation();
            const bool stray_x = !kFree[i].x && std::abs(offset[i].x()) > kLengthTolerance;
            const bool stray_z = !kFree[i].z && std::abs(offset[i].z()) > kLengthTolerance;
            if (stray_x || stray_z || std::abs(offset[i].y()) > kLengthTolerance) {
                return fail(printf_string("joint '%s' origin %s: %s", out_.joints[i].name.c_str(),
                                          vector_text(offset[i]).c_str(), kWhy[i]));
            }
        }
        ArmGeometry& g = out_.geometry;
        g.a1 = offset[1].x();
        g.c1 = offset[1].z();
        g.c2 = offset[2].z();
        g.j4_frame_offset = offset[3].x();
        g.c3 = offset[3].x() + offset[4].x();
        g.c4 = offset[5].x();
        if (!(g.c2 > 0.0 && g.c3 > 0.0 && g.c4 >= 0.0)) {
            return fail(
                printf_string("upper arm %g m, forearm %g m and flange %g m must be positive "
                              "(zero allowed for the flange)",
                              g.c2, g.c3, g.c4));
        }
        return true;
    }

    bool read_tool_frame() {
        Eigen::Isometry3d link6_to_tool0 = Eigen::Isometry3d::Identity();
        for (std::size_t i = kJointCount; i < chain_joints_.size(); ++i) {
            link6_to_tool0 = link6_to_tool0 * to_eigen(chain_joints_[i]->parent_to_joint_origin_transform);
        }
        const Eigen::Matrix3d expected =
            Eigen::AngleAxisd(0.5 * std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
        if (link6_to_tool0.translation().norm() > kLengthTolerance ||
            rotation_angle(expected.transpose() * link6_to_tool0.linear()) > kAngleTolerance) {
            return fail(
                "the fixed joints from link_6 to tool0 must amount to a pure +90 degree "
                "pitch about y (tool0 z out of the flange), as the closed-form IK assumes; "
                "put tool offsets in the cell config instead");
        }
        out_.link6_to_tool0 = link6_to_tool0;
        return true;
    }

    bool read_links() {
        const std::size_t last_arm_link = kJointCount;
        for (std::size_t i = 0; i < chain_links_.size(); ++i) {
            const urdf::Link& link = *chain_links_[i];
            if (i > last_arm_link) {
                if (link.inertial || link.collision || !link.collision_array.empty()) {
                    return fail("link '" + link.name +
                                "' beyond link_6 carries an inertial or collision; put them on "
                                "the link of the last revolute joint");
                }
                continue;
            }
            LinkBody& body = i == 0 ? out_.base_link : out_.arm_links[i - 1];
            body.name = link.name;
            if (!read_inertial(link, body.inertial) || !read_collisions(link, body)) return false;
        }
        return true;
    }

    bool read_inertial(const urdf::Link& link, LinkInertial& inertial) {
        if (!link.inertial) return true;
        const urdf::Inertial& source = *link.inertial;
        if (!(std::isfinite(source.mass) && source.mass > 0.0)) {
            return fail(printf_string("link '%s' mass %g must be positive", link.name.c_str(), source.mass));
        }
        const Eigen::Isometry3d frame = to_eigen(source.origin);
        Eigen::Matrix3d in_inertial_frame;
        in_inertial_frame << source.ixx, source.ixy, source.ixz, source.ixy, source.iyy, source.iyz, source.ixz,
            source.iyz, source.izz;
        const Eigen::Matrix3d in_link_axes = frame.linear() * in_inertial_frame * frame.linear().transpose();
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(in_link_axes);
        const Eigen::Vector3d principal = solver.eigenvalues();  // ascending
        if (!(principal.allFinite() && principal[0] > 0.0 &&
              principal[0] + principal[1] >= principal[2] * (1.0 - 1e-9))) {
            return fail(
                printf_string("link '%s' inertia has principal moments (%g, %g, %g): they must be "
                              "positive and obey the triangle inequality",
                              link.name.c_str(), principal[0], principal[1], principal[2]));
        }
        inertial.mass = source.mass;
        inertial.com = frame.translation();
        inertial.inertia = in_link_axes;
        return true;
    }

    bool read_collisions(const urdf::Link& link, LinkBody& body) {
        std::vector<urdf::CollisionSharedPtr> collisions = link.collision_array;
        if (collisions.empty() && link.collision) collisions.push_back(link.collision);

        struct Cylinder {
            Eigen::Vector3d end[2];
            double radius;
        };
        std::vector<Cylinder> cylinders(collisions.size());
        std::vector<bool> is_cap(collisions.size(), false);
        for (std::size_t i = 0; i < collisions.size(); ++i) {
            if (!collisions[i] || !collisions[i]->geometry) {
                return fail("link '" + link.name + "' has a <collision> without geometry");
            }
            const urdf::Geometry& geometry = *collisions[i]->geometry;
            if (geometry.type == urdf::Geometry::MESH) {
                return fail("link '" + link.name +
                            "' has a mesh collision; parry checks collisions with primitives only "
                            "(box, sphere, cylinder with end spheres = capsule)");
            }
            if (geometry.type != urdf::Geometry::CYLINDER) continue;
            const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
            if (!(cylinder.radius > 0.0 && cylinder.length > 0.0)) {
                return fail("link '" + link.name + "' has a cylinder with no radius or length");
            }
            const Eigen::Isometry3d frame = to_eigen(collisions[i]->origin);
            const Eigen::Vector3d half_segment = 0.5 * cylinder.length * frame.linear().col(2);
            cylinders[i] = {{frame.translation() - half_segment, frame.translation() + half_segment}, cylinder.radius};
        }
        for (std::size_t i = 0; i < collisions.size(); ++i) {
            if (collisions[i]->geometry->type != urdf::Geometry::CYLINDER) continue;
            for (const Eigen::Vector3d& end : cylinders[i].end) {
                if (!claim_cap(collisions, end, cylinders[i].radius, is_cap)) {
                    return fail(printf_string(
                        "link '%s': collision cylinder '%s' has no sphere of its "
                        "radius %g at its end %s; parry reads a cylinder as a "
                        "capsule, so both end spheres must be in the URDF",
                        link.name.c_str(), collisions[i]->name.c_str(), cylinders[i].radius, vector_text(end).c_str()));
                }
            }
        }
        for (std::size_t i = 0; i < collisions.size(); ++i) {
            const urdf::Geometry& geometry = *collisions[i]->geometry;
            const Eigen::Isometry3d frame = to_eigen(collisions[i]->origin);
            if (geometry.type == urdf::Geometry::CYLINDER) {
                body.capsules.push_back({cylinders[i].end[0], cylinders[i].end[1], cylinders[i].radius});
            } else if (geometry.type == urdf::Geometry::SPHERE && !is_cap[i]) {
                const double radius = static_cast<const urdf::Sphere&>(geometry).radius;
                if (!(radius > 0.0)) return fail("link '" + link.name + "' has a sphere of no radius");
                body.capsules.push_back({frame.translation(), frame.translation(), radius});
            } else if (geometry.type == urdf::Geometry::BOX) {
                const Eigen::Vector3d size = to_eigen(static_cast<const urdf::Box&>(geometry).dim);
                if (!((size.array() > 0.0).all())) {
                    return fail("link '" + link.name + "' has a box with a zero or negative size");
                }
                body.boxes.push_back({frame.translation(), frame.linear(), 0.5 * size});
            }
        }
        return true;
    }

    // Marks the first unclaimed sphere of `radius` centred on `end` as a capsule cap.
    static bool claim_cap(const std::vector<urdf::CollisionSharedPtr>& collisions, const Eigen::Vector3d& end,
                          double radius, std::vector<bool>& is_cap) {
        for (std::size_t j = 0; j < collisions.size(); ++j) {
            if (is_cap[j] || collisions[j]->geometry->type != urdf::Geometry::SPHERE) continue;
            const double sphere_radius = static_cast<const urdf::Sphere&>(*collisions[j]->geometry).radius;
            const Eigen::Vector3d centre = to_eigen(collisions[j]->origin.position);
            if ((centre - end).norm() <= kCapCentreTolerance && std::abs(sphere_radius - radius) <= kLengthTolerance) {
                is_cap[j] = true;
                return true;
            }
        }
        return false;
    }

    bool identify_inertial_set() {
        LinkMasses masses{};
        masses[0] = out_.base_link.inertial.mass;
        for (int i = 0; i < kJointCount; ++i) masses[i + 1] = out_.arm_links[i].inertial.mass;

        const auto matches = [&masses](const LinkMasses& expected) {
            for (std::size_t i = 0; i < masses.size(); ++i) {
                if (std::abs(masses[i] - expected[i]) > kMassRelativeTolerance * std::max(1.0, expected[i])) {
                    return false;
                }
            }
            return true;
        };
        if (matches(kPaperModelMasses)) {
            out_.inertial_set = InertialSet::kPaperModel;
            return true;
        }
        const LinkMasses estimate = estimate250_masses(out_.geometry.c2);
        if (matches(estimate)) {
            out_.inertial_set = InertialSet::kEstimate250;
            return true;
        }
        const auto list = [](const LinkMasses& m) {
            return printf_string("%g/%g/%g/%g/%g/%g/%g", m[0], m[1], m[2], m[3], m[4], m[5], m[6]);
        };
        return fail("link masses base_link..link_6 " + list(masses) + " kg match no known inertial set (" +
                    inertial_set_name(InertialSet::kPaperModel) + ": " + list(kPaperModelMasses) + ", " +
                    inertial_set_name(InertialSet::kEstimate250) + ": " + list(estimate) + ")");
    }

    const urdf::ModelInterface& urdf_;
    std::string source_;
    RobotModel& out_;
    std::string error_;
    std::vector<urdf::LinkConstSharedPtr> chain_links_;
    std::vector<urdf::JointConstSharedPtr> chain_joints_;
};

}  // namespace

const char* inertial_set_name(InertialSet set) {
    switch (set) {
        case InertialSet::kPaperModel: return "paper-model";
        case InertialSet::kEstimate250: return "estimate-250";
    }
    return "unknown";
}

bool parse_robot_model(const std::string& urdf_xml, const std::string& source_name, RobotModel& out,
                       std::string& error) {
    urdf::ModelInterfaceSharedPtr urdf;
    std::string parser_errors;
    try {
        const ConsoleCapture capture;
        urdf = urdf::parseURDF(urdf_xml);
        parser_errors = capture.errors();
    } catch (const std::exception& e) {
        parser_errors = e.what();
    }
    if (!urdf) {
        error = source_name + ": not a valid URDF" + (parser_errors.empty() ? std::string() : ": " + parser_errors);
        return false;
    }
    ModelReader reader(*urdf, source_name, out);
    if (!reader.read()) {
        error = reader.error();
        return false;
    }
    return true;
}

bool load_robot_model(const std::string& urdf_path, RobotModel& out, std::string& error) {
    std::error_code status_error;
    if (std::filesystem::is_directory(urdf_path, status_error)) {
        error = urdf_path + ": is a directory, not a URDF file";
        return false;
    }
    std::ifstream file(urdf_path, std::ios::binary);
    if (!file) {
        error = urdf_path + ": cannot open the URDF file";
        return false;
    }
    std::ostringstream text;
    text << file.rdbuf();
    if (!file.good() && !file.eof()) {
        error = urdf_path + ": cannot read the URDF file";
        return false;
    }
    return parse_robot_model(text.str(), urdf_path, out, error);
}

bool load_robot_model(const std::string& urdf_path, InertialSet declared, RobotModel& out, std::string& error) {
    if (!load_robot_model(urdf_path, out, error)) return false;
    if (out.inertial_set != declared) {
        error = urdf_path + ": carries the " + inertial_set_name(out.inertial_set) +
                " inertials, but the cell config declares " + inertial_set_name(declared) +
                "; point the cell at the URDF of that set or change its inertials key";
        return false;
    }
    return true;
}

void chain_forward_links(const RobotModel& model, const JointVector& q, Eigen::Isometry3d out[kArmFrameCount]) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < kJointCount; ++i) {
        T = T * model.joints[i].origin * Eigen::AngleAxisd(q[i], model.joints[i].axis);
        out[i] = T;
    }
    out[kTool0Frame] = T * model.link6_to_tool0;
}

Eigen::Isometry3d chain_forward_tool0(const RobotModel& model, const JointVector& q) {
    Eigen::Isometry3d frames[kArmFrameCount];
    chain_forward_links(model, q, frames);
    return frames[kTool0Frame];
}

}  // namespace parry
