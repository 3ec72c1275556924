// Closed-form kinematics (include/parry/kinematics.hpp) against two independent oracles, the
// URDF chain as urdfdom parses it and the DH table of irb1600.md §4.1, plus the URDF checks of
// tools/cell/robot_model.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../repo_file.hpp"
#include "cell/robot_model.hpp"
#include "parry/kinematics.hpp"

namespace parry {
namespace {

constexpr double kPi = std::numbers::pi;

using parry::testing::repo_file;

const std::string kPaperUrdf = "board/robots/irb1600_6_12.urdf";
const std::string kEstimateUrdf = "board/robots/irb1600_6_12_estimate250.urdf";

const RobotModel& paper_model() {
    static const RobotModel model = [] {
        RobotModel loaded;
        std::string error;
        EXPECT_TRUE(load_robot_model(repo_file(kPaperUrdf), loaded, error)) << error;
        return loaded;
    }();
    return model;
}

JointVector random_q(std::mt19937_64& rng, const JointLimits& limits) {
    JointVector q;
    for (int j = 0; j < kJointCount; ++j) {
        q[j] = std::uniform_real_distribution<double>(limits.lower[j], limits.upper[j])(rng);
    }
    return q;
}

double pose_difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

double joint_difference(const JointVector& a, const JointVector& b) { return (a - b).cwiseAbs().maxCoeff(); }

// Standard DH (irb1600.md §4.1): T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); frame 6 is tool0.
Eigen::Isometry3d dh_forward_tool0(double upper_arm, const JointVector& q) {
    const double theta[6] = {q[0], q[1] - kPi / 2, q[2], q[3], q[4], q[5] + kPi};
    const double d[6] = {0.4865, 0.0, 0.0, 0.600, 0.0, 0.065};
    const double a[6] = {0.150, upper_arm, 0.0, 0.0, 0.0, 0.0};
    const double alpha[6] = {-kPi / 2, 0.0, -kPi / 2, kPi / 2, -kPi / 2, 0.0};
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 6; ++i) {
        T = T * Eigen::AngleAxisd(theta[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(a[i], 0.0, d[i]) *
            Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
    }
    return T;
}

std::string read_text(const std::string& path) {
    std::ifstream file(path);
    std::ostringstream text;
    text << file.rdbuf();
    return text.str();
}

// ---- URDF loading ----

TEST(RobotModel, LoadsThePaperModelUrdf) {
    const RobotModel& model = paper_model();
    const ArmGeometry expected = irb1600_6_12_geometry();
    EXPECT_DOUBLE_EQ(model.geometry.a1, expected.a1);
    EXPECT_DOUBLE_EQ(model.geometry.c1, expected.c1);
    EXPECT_DOUBLE_EQ(model.geometry.c2, expected.c2);
    EXPECT_DOUBLE_EQ(model.geometry.c3, expected.c3);
    EXPECT_DOUBLE_EQ(model.geometry.c4, expected.c4);
    EXPECT_DOUBLE_EQ(model.geometry.j4_frame_offset, expected.j4_frame_offset);
    EXPECT_EQ(model.inertial_set, InertialSet::kPaperModel);

    JointVector lower, upper, velocity;
    lower << -3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813;
    upper << 3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813;
    velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    EXPECT_EQ(model.limits.lower, lower);
    EXPECT_EQ(model.limits.upper, upper);
    EXPECT_EQ(model.limits.velocity, velocity);

    EXPECT_EQ(model.base_link.name, "base_link");
    EXPECT_EQ(model.base_link.inertial.mass, 0.0);
    for (int i = 0; i < kJointCount; ++i) {
        EXPECT_EQ(model.arm_links[i].name, "link_" + std::to_string(i + 1));
        EXPECT_EQ(model.joints[i].name, "joint_" + std::to_string(i + 1));
    }
    EXPECT_DOUBLE_EQ(model.arm_links[0].inertial.mass, 44.6131);
    EXPECT_LT((model.arm_links[1].inertial.com - Eigen::Vector3d(-0.0002, -0.1813, 0.2090)).norm(), 1e-15);
    EXPECT_DOUBLE_EQ(model.arm_links[2].inertial.inertia(0, 0), 0.2625);
}

TEST(RobotModel, ReadsCollisionPrimitivesBackAsDrawnUp) {
    const RobotModel& model = paper_model();
    ASSERT_EQ(model.base_link.boxes.size(), 1u);
    EXPECT_TRUE(model.base_link.capsules.empty());
    EXPECT_LT((model.base_link.boxes[0].center - Eigen::Vector3d(-0.052, 0, 0.086)).norm(), 1e-15);
    EXPECT_LT((model.base_link.boxes[0].half_extents - Eigen::Vector3d(0.336, 0.245, 0.086)).norm(), 1e-15);
    EXPECT_TRUE(model.base_link.boxes[0].rotation.isIdentity(0.0));
    ASSERT_EQ(model.arm_links[0].boxes.size(), 1u);
    EXPECT_LT((model.arm_links[0].boxes[0].half_extents - Eigen::Vector3d(0.292, 0.180, 0.266)).norm(), 1e-15);

    struct ExpectedCapsule {
        int link_index;
        Eigen::Vector3d p0, p1;
        double radius;
    };
    const ExpectedCapsule expected[] = {
        {1, {0, -0.18, 0.0}, {0, -0.18, 0.45}, 0.125},
        {2, {-0.06, 0.035, -0.02}, {0.18, 0.035, -0.02}, 0.17},
        {4, {0, 0.007, 0}, {0, -0.007, 0}, 0.056},
        {5, {-0.04, 0, 0}, {-0.005, 0, 0}, 0.027},
    };
    // link_4 is the mesh's bounding box (the URDF says why), not §3's capsule.
    ASSERT_EQ(model.arm_links[3].boxes.size(), 1u);
    EXPECT_TRUE(model.arm_links[3].capsules.empty());
    EXPECT_LT((model.arm_links[3].boxes[0].center - Eigen::Vector3d(0.157, 0, 0)).norm(), 1e-15);
    EXPECT_LT((model.arm_links[3].boxes[0].half_extents - Eigen::Vector3d(0.143, 0.063, 0.056)).norm(), 1e-15);
    for (const ExpectedCapsule& e : expected) {
        const LinkBody& link = model.arm_links[e.link_index];
        ASSERT_EQ(link.capsules.size(), 1u) << link.name;
        EXPECT_TRUE(link.boxes.empty()) << link.name;
        EXPECT_LT((link.capsules[0].p0 - e.p0).norm(), 1e-12) << link.name;
        EXPECT_LT((link.capsules[0].p1 - e.p1).norm(), 1e-12) << link.name;
        EXPECT_EQ(link.capsules[0].radius, e.radius) << link.name;
    }
}

TEST(RobotModel, EstimateUrdfDiffersOnlyInInertials) {
    RobotModel estimate;
    std::string error;
    ASSERT_TRUE(load_robot_model(repo_file(kEstimateUrdf), InertialSet::kEstimate250, estimate, error)) << error;
    EXPECT_EQ(estimate.inertial_set, InertialSet::kEstimate250);
    const RobotModel& paper = paper_model();
    EXPECT_DOUBLE_EQ(estimate.base_link.inertial.mass, 63.5);
    double total = estimate.base_link.inertial.mass;
    for (const LinkBody& link : estimate.arm_links) total += link.inertial.mass;
    EXPECT_NEAR(total, 245.0, 1e-12);  // the 1.2 m arm's share of ABB's 250 kg (§2)

    EXPECT_EQ(estimate.limits.lower, paper.limits.lower);
    EXPECT_EQ(estimate.limits.upper, paper.limits.upper);
    EXPECT_EQ(estimate.limits.velocity, paper.limits.velocity);
    EXPECT_EQ(estimate.geometry.c2, paper.geometry.c2);
    for (int i = 0; i < kJointCount; ++i) {
        const LinkBody& a = estimate.arm_links[i];
        const LinkBody& b = paper.arm_links[i];
        ASSERT_EQ(a.capsules.size(), b.capsules.size());
        ASSERT_EQ(a.boxes.size(), b.boxes.size());
        for (std::size_t k = 0; k < a.capsules.size(); ++k) {
            EXPECT_EQ(a.capsules[k].p0, b.capsules[k].p0);
            EXPECT_EQ(a.capsules[k].p1, b.capsules[k].p1);
            EXPECT_EQ(a.capsules[k].radius, b.capsules[k].radius);
        }
        for (std::size_t k = 0; k < a.boxes.size(); ++k) {
            EXPECT_EQ(a.boxes[k].center, b.boxes[k].center);
            EXPECT_EQ(a.boxes[k].half_extents, b.boxes[k].half_extents);
        }
    }
    // The estimate's off-diagonal products survive into the link-frame tensor.
    EXPECT_DOUBLE_EQ(estimate.arm_links[0].inertial.inertia(0, 2), -0.64);
}

TEST(RobotModel, DeclaredInertialSetMustMatchTheFile) {
    RobotModel model;
    std::string error;
    EXPECT_FALSE(load_robot_model(repo_file(kPaperUrdf), InertialSet::kEstimate250, model, error));
    EXPECT_NE(error.find("paper-model"), std::string::npos) << error;
    EXPECT_NE(error.find("declares estimate-250"), std::string::npos) << error;
    EXPECT_TRUE(load_robot_model(repo_file(kPaperUrdf), InertialSet::kPaperModel, model, error));
}

TEST(RobotModel, MissingFileIsAnError) {
    RobotModel model;
    std::string error;
    EXPECT_FALSE(load_robot_model("/nonexistent/robot.urdf", model, error));
    EXPECT_NE(error.find("/nonexistent/robot.urdf"), std::string::npos) << error;
    EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

struct BrokenUrdf {
    const char* what;
    std::string from, to;           // the edit to the good URDF
    const char* expected;           // part of the error message
    bool every_occurrence = false;  // otherwise `from` must occur exactly once
};

void PrintTo(const BrokenUrdf& b, std::ostream* os) { *os << b.what; }

class BrokenUrdfTest : public ::testing::TestWithParam<BrokenUrdf> {};

TEST_P(BrokenUrdfTest, IsRejectedWithAClearError) {
    const BrokenUrdf& broken = GetParam();
    std::string text = read_text(repo_file(kPaperUrdf));
    std::size_t at = text.find(broken.from);
    ASSERT_NE(at, std::string::npos) << "edit does not apply: " << broken.from;
    if (!broken.every_occurrence) {
        ASSERT_EQ(text.find(broken.from, at + 1), std::string::npos) << "edit is ambiguous";
    }
    for (; at != std::string::npos; at = text.find(broken.from, at + broken.to.size())) {
        text.replace(at, broken.from.size(), broken.to);
    }

    RobotModel model;
    std::string error;
    EXPECT_FALSE(parse_robot_model(text, "broken.urdf", model, error));
    EXPECT_EQ(error.rfind("broken.urdf: ", 0), 0u) << error;
    EXPECT_NE(error.find(broken.expected), std::string::npos) << error;
}

const std::string kJoint4 =
    "<child link=\"link_4\"/>\n    <origin xyz=\"0.300 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"1 0 "
    "0\"/>";

INSTANTIATE_TEST_SUITE_P(
    Urdf, BrokenUrdfTest,
    ::testing::Values(
        BrokenUrdf{"truncated XML", "<link name=\"link_5\">", "<link name=\"link_5\"", "not a valid URDF"},
        BrokenUrdf{"not a robot", "<robot name=\"abb_irb1600_6_12\">", "<robt>", "not a valid URDF"},
        BrokenUrdf{"wrong J4 axis", kJoint4,
                   "<child link=\"link_4\"/>\n    <origin xyz=\"0.300 0 0\" rpy=\"0 0 0\"/>\n"
                   "    <axis xyz=\"0 0 1\"/>",
                   "joint 'joint_4' (joint 4 from the base) has axis"},
        BrokenUrdf{"elbow offset", kJoint4,
                   "<child link=\"link_4\"/>\n    <origin xyz=\"0.300 0 0.035\" rpy=\"0 0 0\"/>\n"
                   "    <axis xyz=\"1 0 0\"/>",
                   "no elbow offset a2"},
        BrokenUrdf{"lateral offset", "xyz=\"0.150 0 0.4865\"", "xyz=\"0.150 0.05 0.4865\"", "no lateral offset b"},
        BrokenUrdf{"rotated joint origin", "xyz=\"0.150 0 0.4865\" rpy=\"0 0 0\"",
                   "xyz=\"0.150 0 0.4865\" rpy=\"0 0 0.1\"", "rotated origin"},
        BrokenUrdf{"prismatic joint", "<joint name=\"joint_3\" type=\"revolute\">",
                   "<joint name=\"joint_3\" type=\"prismatic\">", "breaks the expected chain"},
        BrokenUrdf{"continuous joint", "<joint name=\"joint_6\" type=\"revolute\">",
                   "<joint name=\"joint_6\" type=\"continuous\">", "is continuous"},
        BrokenUrdf{"five revolute joints", "<joint name=\"joint_6\" type=\"revolute\">",
                   "<joint name=\"joint_6\" type=\"fixed\">", "found 5 revolute"},
        BrokenUrdf{"tool0 not pitched", "rpy=\"0 1.5707963267948966 0\"/>\n  </joint>", "rpy=\"0 0 0\"/>\n  </joint>",
                   "pure +90 degree pitch"},
        BrokenUrdf{"no tool0", "\"tool0\"", "\"tool_zero\"", "no link named 'tool0'", true},
        BrokenUrdf{"side branch", "</robot>",
                   "<link name=\"camera\"/><joint name=\"camera_mount\" type=\"fixed\">"
                   "<parent link=\"link_1\"/><child link=\"camera\"/></joint></robot>",
                   "link 'camera' is not on the base_link -> tool0 chain"},
        BrokenUrdf{"capsule without its end sphere", "<origin xyz=\"0 -0.18 0.45\" rpy=\"0 0 0\"/>",
                   "<origin xyz=\"0 -0.18 0.46\" rpy=\"0 0 0\"/>", "has no sphere of its radius"},
        BrokenUrdf{"mesh collision", "<box size=\"0.286 0.126 0.112\"/>",
                   "<mesh filename=\"package://abb/wrist.stl\"/>", "mesh collision"},
        BrokenUrdf{"unknown masses", "<mass value=\"8.3628\"/>", "<mass value=\"9\"/>", "match no known inertial set"},
        BrokenUrdf{"impossible inertia", "ixx=\"0.2787\"", "ixx=\"0.9\"", "triangle inequality"},
        BrokenUrdf{"inverted limits", "lower=\"-1.0995\" upper=\"1.9198\"", "lower=\"1.9198\" upper=\"-1.0995\"",
                   "are not an interval"},
        BrokenUrdf{"zero velocity", "velocity=\"2.7925\"", "velocity=\"0\"", "must be positive"},
        BrokenUrdf{"inertial beyond link_6", "<link name=\"flange\"/>",
                   "<link name=\"flange\"><inertial><mass value=\"1\"/>"
                   "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>"
                   "</inertial></link>",
                   "beyond link_6 carries"}));

// ---- forward kinematics ----

TEST(ForwardKinematics, ZeroPoseMatchesTheReference) {
    const Eigen::Isometry3d T = forward_tool0(irb1600_6_12_geometry(), JointVector::Zero());
    EXPECT_LT((T.translation() - Eigen::Vector3d(0.815, 0.0, 0.9615)).norm(), 1e-15);
    // tool0 z out of the flange along base x, tool0 x down (irb1600.md §1.1).
    EXPECT_LT((T.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-15);
    EXPECT_LT((T.linear().col(0) + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
    EXPECT_LT((T.linear().col(1) - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(ForwardKinematics, ClosedFormEqualsTheUrdfChain) {
    const RobotModel& model = paper_model();
    std::mt19937_64 rng(1600);
    for (int sample = 0; sample < 2000; ++sample) {
        const JointVector q = random_q(rng, model.limits);
        ASSERT_LT(pose_difference(forward_tool0(model.geometry, q), chain_forward_tool0(model, q)), 1e-12)
            << q.transpose();
        Eigen::Isometry3d closed_form[kArmFrameCount];
        Eigen::Isometry3d chain[kArmFrameCount];
        forward_links(model.geometry, q, closed_form);
        chain_forward_links(model, q, chain);
        for (int f = 0; f < kArmFrameCount; ++f) {
            ASSERT_LT(pose_difference(closed_form[f], chain[f]), 1e-12) << "frame " << f;
        }
    }
}

TEST(ForwardKinematics, ClosedFormEqualsTheDhTable) {
    const ArmGeometry geometry = irb1600_6_12_geometry();
    std::mt19937_64 rng(2007);
    for (int sample = 0; sample < 2000; ++sample) {
        const JointVector q = random_q(rng, paper_model().limits);
        ASSERT_LT(pose_difference(forward_tool0(geometry, q), dh_forward_tool0(geometry.c2, q)), 1e-12)
            << q.transpose();
    }
}

// ---- inverse kinematics ----

void expect_valid_solutions(const ArmGeometry& geometry, const JointLimits& limits, const Eigen::Isometry3d& target,
                            const IkSolutions& solutions) {
    EXPECT_FALSE(solutions.truncated);
    for (int i = 0; i < solutions.count; ++i) {
        EXPECT_TRUE(limits.contains(solutions.q[i])) << solutions.q[i].transpose();
        EXPECT_LT(pose_difference(forward_tool0(geometry, solutions.q[i]), target), 1e-9) << solutions.q[i].transpose();
        for (int k = 0; k < i; ++k) {
            EXPECT_GE(joint_difference(solutions.q[i], solutions.q[k]), kIkDuplicateTolerance);
        }
    }
}

TEST(InverseKinematics, RoundTripsRandomReachablePoses) {
    const RobotModel& model = paper_model();
    std::mt19937_64 rng(42);
    IkSolutions solutions;
    int total_solutions = 0;
    int most_solutions = 0;
    constexpr int kSamples = 6000;
    for (int sample = 0; sample < kSamples; ++sample) {
        const JointVector q = random_q(rng, model.limits);
        const Eigen::Isometry3d target = forward_tool0(model.geometry, q);
        const int count = inverse_tool0(model.geometry, model.limits, target, solutions);
        ASSERT_GE(count, 1) << q.transpose();
        ASSERT_EQ(count, solutions.count);
        const int nearest = nearest_solution_to(solutions, q);
        ASSERT_GE(nearest, 0);
        // The sample itself, not just an equivalent, because every 2*pi-equivalent within the
        // limits is listed.
        ASSERT_LT(joint_difference(solutions.q[nearest], q), 1e-7) << q.transpose();
        expect_valid_solutions(model.geometry, model.limits, target, solutions);
        if (::testing::Test::HasFailure()) return;
        total_solutions += count;
        most_solutions = std::max(most_solutions, count);
    }
    std::printf("      %.2f solutions per pose on average, at most %d\n",
                static_cast<double>(total_solutions) / kSamples, most_solutions);
}

// Arbitrary poses, most of them unreachable: whatever comes back must be a true solution.
TEST(InverseKinematics, ArbitraryPosesGiveOnlyTrueSolutions) {
    const RobotModel& model = paper_model();
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> coordinate(-1.5, 1.5);
    std::normal_distribution<double> gaussian;  // 4 of them, normalised: a uniform rotation
    IkSolutions solutions;
    int reachable = 0;
    for (int sample = 0; sample < 3000; ++sample) {
        Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
        target.linear() = Eigen::Quaterniond(gaussian(rng), gaussian(rng), gaussian(rng), gaussian(rng))
                              .normalized()
                              .toRotationMatrix();
        target.translation() = Eigen::Vector3d(coordinate(rng), coordinate(rng), coordinate(rng) + 0.5);
        if (inverse_tool0(model.geometry, model.limits, target, solutions) > 0) ++reachable;
        expect_valid_solutions(model.geometry, model.limits, target, solutions);
        if (::testing::Test::HasFailure()) return;
    }
    EXPECT_GT(reachable, 300);  // the sampling box is not mostly out of reach
}

// Nothing in the solver is specific to the 1.2 m arm: the 1.45 m upper arm round-trips too.
TEST(InverseKinematics, RoundTripsTheLongArm) {
    ArmGeometry long_arm = irb1600_6_12_geometry();
    long_arm.c2 = 0.700;
    const JointLimits& limits = paper_model().limits;
    std::mt19937_64 rng(145);
    IkSolutions solutions;
    for (int sample = 0; sample < 1000; ++sample) {
        const JointVector q = random_q(rng, limits);
        const Eigen::Isometry3d target = forward_tool0(long_arm, q);
        ASSERT_LT(pose_difference(target, dh_forward_tool0(long_arm.c2, q)), 1e-12);
        ASSERT_GE(inverse_tool0(long_arm, limits, target, solutions), 1);
        ASSERT_LT(joint_difference(solutions.q[nearest_solution_to(solutions, q)], q), 1e-7);
        expect_valid_solutions(long_arm, limits, target, solutions);
        if (::testing::Test::HasFailure()) return;
    }
}

TEST(InverseKinematics, ListsEveryTurnOfJ4AndJ6WithinTheLimits) {
    const RobotModel& model = paper_model();
    JointVector q;
    q << 0.3, 0.2, -0.4, 3.3, 0.9, 0.1;  // J4 also fits at 3.3 - 2 pi, J6 at 0.1 +- 2 pi
    IkSolutions solutions;
    ASSERT_GT(inverse_tool0(model.geometry, model.limits, forward_tool0(model.geometry, q), solutions), 0);
    for (const double j4 : {3.3, 3.3 - 2 * kPi}) {
        for (const double j6 : {0.1 - 2 * kPi, 0.1, 0.1 + 2 * kPi}) {
            JointVector turned = q;
            turned[3] = j4;
            turned[5] = j6;
            EXPECT_LT(joint_difference(solutions.q[nearest_solution_to(solutions, turned)], turned), 1e-9)
                << turned.transpose();
        }
    }
}

TEST(InverseKinematics, OrderIsFixedAndFacingShoulderComesFirst) {
    const RobotModel& model = paper_model();
    JointVector q;
    q << -0.5, 0.3, -0.2, 0.4, -0.7, 1.0;
    const Eigen::Isometry3d target = forward_tool0(model.geometry, q);
    IkSolutions first, second;
    ASSERT_GT(inverse_tool0(model.geometry, model.limits, target, first), 0);
    ASSERT_EQ(inverse_tool0(model.geometry, model.limits, target, second), first.count);
    for (int i = 0; i < first.count; ++i) EXPECT_EQ(first.q[i], second.q[i]);
    EXPECT_NEAR(first.q[0][0], -0.5, 1e-12);
    EXPECT_GT(first.q[0][4], 0.0);  // unflipped wrist before the flipped one
}

TEST(InverseKinematics, WristSingularityTakesJ4FromTheCaller) {
    const RobotModel& model = paper_model();
    JointVector q;
    q << 0.2, 0.4, -0.3, 1.1, 0.0, -0.5;
    const Eigen::Isometry3d target = forward_tool0(model.geometry, q);
    for (const double j4 : {0.0, 1.1, -2.0}) {
        IkSolutions solutions;
        ASSERT_GT(inverse_tool0(model.geometry, model.limits, target, solutions, j4), 0);
        expect_valid_solutions(model.geometry, model.limits, target, solutions);
        JointVector expected = q;
        expected[3] = j4;
        expected[5] = q[3] + q[5] - j4;  // only J4 + J6 is defined
        EXPECT_LT(joint_difference(solutions.q[nearest_solution_to(solutions, expected)], expected), 1e-9)
            << "J4 " << j4;
        for (int i = 0; i < solutions.count; ++i) {
            // The same arm configuration keeps the singular wrist exactly: J5 = 0, one family.
            if ((solutions.q[i].head<3>() - q.head<3>()).cwiseAbs().maxCoeff() < 1e-9) {
                EXPECT_EQ(solutions.q[i][4], 0.0);
            }
        }
    }
}

TEST(InverseKinematics, StraightElbowGivesOneElbowSolution) {
    const RobotModel& model = paper_model();
    JointVector q;
    q << 0.0, 0.5, -kPi / 2, 0.3, 0.8, 0.2;  // forearm in line with the upper arm
    const Eigen::Isometry3d target = forward_tool0(model.geometry, q);
    IkSolutions solutions;
    ASSERT_GT(inverse_tool0(model.geometry, model.limits, target, solutions), 0);
    expect_valid_solutions(model.geometry, model.limits, target, solutions);
    EXPECT_LT(joint_difference(solutions.q[nearest_solution_to(solutions, q)], q), 1e-7);
    for (int i = 0; i < solutions.count; ++i) {
        EXPECT_NEAR(solutions.q[i][2], -kPi / 2, 1e-7);  // the elbow-down twin merged away
    }
}

TEST(InverseKinematics, TargetOnAJointLimitIsFound) {
    const RobotModel& model = paper_model();
    JointVector q;
    q << 0.1, model.limits.upper[1], -0.6, 0.2, model.limits.lower[4], 0.3;
    const Eigen::Isometry3d target = forward_tool0(model.geometry, q);
    IkSolutions solutions;
    ASSERT_GT(inverse_tool0(model.geometry, model.limits, target, solutions), 0);
    EXPECT_LT(joint_difference(solutions.q[nearest_solution_to(solutions, q)], q), 1e-9);
    expect_valid_solutions(model.geometry, model.limits, target, solutions);
}

TEST(InverseKinematics, UnreachablePosesHaveNoSolutions) {
    const RobotModel& model = paper_model();
    IkSolutions solutions;
    Eigen::Isometry3d far = forward_tool0(model.geometry, JointVector::Zero());
    far.translation() = Eigen::Vector3d(2.0, 0.0, 0.5);  // beyond the 1.29 m flange reach
    EXPECT_EQ(inverse_tool0(model.geometry, model.limits, far, solutions), 0);
    EXPECT_EQ(solutions.count, 0);
    EXPECT_EQ(nearest_solution_to(solutions, JointVector::Zero()), -1);

    Eigen::Isometry3d invalid = Eigen::Isometry3d::Identity();
    invalid.translation().x() = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(inverse_tool0(model.geometry, model.limits, invalid, solutions), 0);

    // Within the arm's length from J2, but straight below the shoulder: J2 would have to swing
    // to about +-130 degrees, past its -63/+110 degree limits.
    Eigen::Isometry3d below_shoulder = Eigen::Isometry3d::Identity();
    below_shoulder.translation() = Eigen::Vector3d(0.15, 0.0, -0.3 + model.geometry.c4);
    EXPECT_EQ(inverse_tool0(model.geometry, model.limits, below_shoulder, solutions), 0);
}

TEST(InverseKinematics, NearestSolutionUsesTheLargestJointDifference) {
    IkSolutions solutions;
    solutions.count = 3;
    solutions.q[0] << 1.0, 0, 0, 0, 0, 0;            // largest difference 1.0
    solutions.q[1] << 0.6, 0.6, 0.6, 0.6, 0.6, 0.6;  // 0.6 on every joint, smallest max
    solutions.q[2] << 0.0, 0, 0, 0, 0, 0.9;          // 0.9
    EXPECT_EQ(nearest_solution_to(solutions, JointVector::Zero()), 1);
}

}  // namespace
}  // namespace parry
