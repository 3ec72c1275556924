// The hand-eye calibration's inputs: the poses-file line round-trips (seeded random poses), the
// board spec refuses what it cannot use, and the rotation-spread check tells poses turned about
// one flange axis from poses turned about several.
#include <gtest/gtest.h>

#include <random>

#include "calib/calibration_board.hpp"
#include "calib/flange_pose.hpp"
#include "calib/hand_eye.hpp"
#include "parry/kinematics.hpp"

namespace {

using namespace parry::calib;

TEST(FlangePose, FormatThenParseRoundTripsWithinThePrintedDigits) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::string text = "# a comment line\n\n";
    std::vector<Eigen::Isometry3d> poses;
    for (int i = 0; i < 200; ++i) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
        T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1.5;
        poses.push_back(T);
        text += format_flange_pose("image-" + std::to_string(i) + ".png", T);
    }
    std::vector<FlangePose> parsed;
    std::string error;
    ASSERT_TRUE(parse_flange_poses(text, "poses.txt", parsed, error)) << error;
    ASSERT_EQ(parsed.size(), poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) {
        EXPECT_EQ(parsed[i].image, "image-" + std::to_string(i) + ".png");
        EXPECT_LT((parsed[i].T_base_tool0.translation() - poses[i].translation()).norm(), 1e-7);  // 0.1 um printed
        EXPECT_LT(Eigen::AngleAxisd(parsed[i].T_base_tool0.linear().transpose() * poses[i].linear()).angle(), 1e-8);
    }
}

TEST(FlangePose, BadLinesAreNamedByFileAndLine) {
    std::vector<FlangePose> out;
    std::string error;
    EXPECT_FALSE(parse_flange_poses("a.png 1 2 3 1 0 0\n", "p.txt", out, error));
    EXPECT_NE(error.find("p.txt:1: expected IMAGE X Y Z"), std::string::npos) << error;
    EXPECT_FALSE(parse_flange_poses("\na.png 1 2 3 1 0 0 0 extra\n", "p.txt", out, error));
    EXPECT_NE(error.find("p.txt:2: unexpected \"extra\""), std::string::npos) << error;
    EXPECT_FALSE(parse_flange_poses("a.png 1 2 3 2 0 0 0\n", "p.txt", out, error));
    EXPECT_NE(error.find("norm"), std::string::npos) << error;
    EXPECT_FALSE(parse_flange_poses("a.png 1 nan 3 1 0 0 0\n", "p.txt", out, error));
}

TEST(BoardSpec, ParsesAndRefusesAmbiguousOrOutOfRangeBoards) {
    BoardSpec b;
    std::string error;
    ASSERT_TRUE(parse_board_spec("chessboard:7x6:0.04", b, error)) << error;
    EXPECT_EQ(b.columns, 7);
    EXPECT_EQ(b.rows, 6);
    EXPECT_DOUBLE_EQ(b.square, 0.04);
    EXPECT_EQ(b.corners().size(), 42u);
    EXPECT_FALSE(parse_board_spec("chessboard:7x5:0.04", b, error));  // 180-deg symmetric
    EXPECT_NE(error.find("180 deg"), std::string::npos) << error;
    EXPECT_FALSE(parse_board_spec("chessboard:7x6:40", b, error));  // millimetres
    EXPECT_FALSE(parse_board_spec("chessboard:2x3:0.04", b, error));
    EXPECT_FALSE(parse_board_spec("charuco:7x6:0.04", b, error));
    EXPECT_FALSE(parse_board_spec("chessboard:7x6:0.04x", b, error));
    // The shade: corners between squares of both colours; the margin white; off the board -1.
    EXPECT_EQ(b.shade(-0.5 * b.square, -0.5 * b.square), 0.0);
    EXPECT_EQ(b.shade(0.5 * b.square, -0.5 * b.square), 1.0);
    EXPECT_EQ(b.shade(-1.5 * b.square, 0.0), 1.0);
    EXPECT_EQ(b.shade(-2.5 * b.square, 0.0), -1.0);
}

std::vector<HandEyeSample> samples_of(const std::vector<parry::JointVector>& joints) {
    std::vector<HandEyeSample> out;
    for (const parry::JointVector& q : joints) {
        HandEyeSample s;
        s.T_base_tool0 = parry::forward_tool0(parry::irb1600_6_12_geometry(), q);
        out.push_back(s);
    }
    return out;
}

TEST(RotationSpread, OneFlangeAxisIsDegenerateSeveralAreNot) {
    parry::JointVector base;
    base << 0.1, 0.5, -0.1, 0.3, -0.6, 0.2;
    std::vector<parry::JointVector> j6_only, j1_only, mixed;
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    for (int i = 0; i < 8; ++i) {
        parry::JointVector q = base;
        q[5] += u(rng);
        j6_only.push_back(q);
        q = base;
        q[0] += u(rng);
        j1_only.push_back(q);
        q = base;
        for (int j = 3; j < 6; ++j) q[j] += u(rng);
        mixed.push_back(q);
    }
    std::string error;
    EXPECT_FALSE(check_rotation_spread(samples_of(j6_only), error));
    EXPECT_NE(error.find("about one axis"), std::string::npos) << error;
    EXPECT_FALSE(check_rotation_spread(samples_of(j1_only), error));  // about base z: one flange axis too
    EXPECT_TRUE(check_rotation_spread(samples_of(mixed), error)) << error;
    EXPECT_FALSE(check_rotation_spread(samples_of({base, base, base}), error));
    EXPECT_NE(error.find("3 deg"), std::string::npos) << error;
}

}  // namespace
