// Hand-eye calibration on synthetic samples with a known answer: the camera on the pedestal,
// a board on the shield, robot poses around home through the real forward kinematics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <unistd.h>
#include <string>

#include "calib/hand_eye.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/kinematics.hpp"
#include "sim/stereo_camera.hpp"

namespace {

using parry::calib::HandEyeMethod;
using parry::calib::HandEyeSample;
using parry::calib::HandEyeSolution;

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
    const Eigen::AngleAxisd aa(R);
    return aa.angle() * aa.axis();
}

Eigen::Isometry3d pose(const Eigen::Vector3d& rotation, const Eigen::Vector3d& translation) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(rotation.norm(), rotation.normalized()).toRotationMatrix();
    T.translation() = translation;
    return T;
}

// The truth: the camera 0.3 m in front of J1, 0.6 m up, looking along base +x (image x = -y).
Eigen::Isometry3d true_camera() {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    Eigen::Matrix3d R;
    R.col(0) = -Eigen::Vector3d::UnitY();
    R.col(1) = -Eigen::Vector3d::UnitZ();
    R.col(2) = Eigen::Vector3d::UnitX();
    X.linear() = R * Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.30, 0.05, 0.60);
    return X;
}
// The board's frame on the shield: 0.02 m in front of the flange, turned 180 deg about tool0 y
// so it faces away from the flange, toward the camera.
Eigen::Isometry3d true_board() { return pose(Eigen::Vector3d(0.02, 3.1, 0.03), Eigen::Vector3d(0.03, -0.02, 0.02)); }

struct Synthetic {
    std::string text;  // the sample file
    std::vector<HandEyeSample> samples;
};

// `count` joint configurations around home; board poses with noise (m, rad) if nonzero.
Synthetic synthetic(int count, double position_noise, double angle_noise, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> spread(-0.35, 0.35);
    std::normal_distribution<double> normal(0.0, 1.0);
    const parry::ArmGeometry geometry = parry::irb1600_6_12_geometry();
    parry::JointVector home;
    home << 0.0, -0.10, 0.35, 0.0, -0.25, 0.0;
    Synthetic s;
    char line[512];
    for (int i = 0; i < count; ++i) {
        parry::JointVector q = home;
        for (int j = 0; j < 6; ++j) q[j] += spread(rng);
        const Eigen::Isometry3d A = parry::forward_tool0(geometry, q);
        Eigen::Isometry3d B = true_camera().inverse() * A * true_board();
        const Eigen::Vector3d dr(normal(rng), normal(rng), normal(rng));
        const Eigen::Vector3d dt(normal(rng), normal(rng), normal(rng));
        if (angle_noise > 0.0) B.linear() = B.linear() * pose(angle_noise * dr, Eigen::Vector3d::Zero()).linear();
        B.translation() += position_noise * dt;
        const Eigen::Vector3d r = rotation_vector(B.linear());
        const Eigen::Vector3d t = B.translation();
        std::snprintf(line, sizeof line,
                      "joints %.17g %.17g %.17g %.17g %.17g %.17g  board %.17g %.17g %.17g %.17g %.17g %.17g\n", q[0],
                      q[1], q[2], q[3], q[4], q[5], r[0], r[1], r[2], t[0], t[1], t[2]);
        s.text += line;
        s.samples.push_back(HandEyeSample{A, B});
    }
    return s;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
    return Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST(HandEye, NoiselessSamplesGiveTheExactAnswerWithEveryMethod) {
    const Synthetic s = synthetic(12, 0.0, 0.0, 1);
    std::vector<HandEyeSample> parsed;
    std::string error;
    ASSERT_TRUE(parry::calib::parse_hand_eye_samples("# a comment\n\n" + s.text, "samples.txt", parsed, error))
        << error;
    ASSERT_EQ(parsed.size(), 12u);
    for (const HandEyeMethod method : {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud,
                                       HandEyeMethod::kAndreff, HandEyeMethod::kDaniilidis}) {
        HandEyeSolution solution;
        ASSERT_TRUE(parry::calib::solve_hand_eye(parsed, method, solution, error)) << error;
        EXPECT_LT((solution.T_base_camera.translation() - true_camera().translation()).norm(), 1e-9);
        EXPECT_LT(angle_between(solution.T_base_camera.linear(), true_camera().linear()), 1e-9);
        EXPECT_LT((solution.T_tool0_board.translation() - true_board().translation()).norm(), 1e-9);
        EXPECT_LT(solution.calibration.position_max, 1e-9);
        EXPECT_LT(solution.calibration.angle_max, 1e-9);
    }
}

TEST(HandEye, NoisySamplesStayWithinTheErrorBound) {
    // 0.5 mm and 0.1 deg per board pose (a solvePnP of a 0.2 m board at ~1 m), 20 samples.
    constexpr double kPositionNoise = 0.0005, kAngleNoise = 0.1 * 3.14159265358979 / 180.0;
    double worst_position = 0.0, worst_angle = 0.0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        const Synthetic s = synthetic(20, kPositionNoise, kAngleNoise, seed);
        HandEyeSolution solution;
        std::string error;
        ASSERT_TRUE(parry::calib::solve_hand_eye(s.samples, HandEyeMethod::kPark, solution, error)) << error;
        worst_position =
            std::max(worst_position, (solution.T_base_camera.translation() - true_camera().translation()).norm());
        worst_angle = std::max(worst_angle, angle_between(solution.T_base_camera.linear(), true_camera().linear()));
        // The residuals are the noise the fit could not explain: about its size.
        EXPECT_GT(solution.calibration.position_rms, 0.3 * kPositionNoise);
        EXPECT_LT(solution.calibration.position_rms, 3.0 * kPositionNoise);
    }
    EXPECT_LT(worst_position, 0.003);  // m
    EXPECT_LT(worst_angle, 0.004);     // rad, 0.23 deg
    EXPECT_GT(worst_position, 1e-6);   // the noise reached the answer: the test can fail
}

TEST(HandEye, MalformedSamplesAreRejectedWithTheLine) {
    const Synthetic s = synthetic(4, 0.0, 0.0, 2);
    const std::string good = s.text.substr(0, s.text.find('\n') + 1);
    struct Case {
        std::string text;
        std::string expected;
    };
    const Case cases[] = {
        {good + good + "pose 1 2 3 4 5 6 board 1 2 3 4 5 6\n", "samples.txt:3: a sample starts with"},
        {good + "joints 1 2 3 4 5 board 1 2 3 4 5 6\n", "samples.txt:2: joints needs 6 finite numbers"},
        {good + "joints 1 2 3 4 5 6 plate 1 2 3 4 5 6\n", "samples.txt:2: expected \"board"},
        {good + "joints 1 2 3 4 5 x board 1 2 3 4 5 6\n", "samples.txt:2: joints needs 6 finite numbers"},
        {good + "tool0 1 2 3 4 5 6 board 1 2 3 4 5\n", "samples.txt:2: board needs 6 finite numbers"},
        {good + "tool0 1 2 3 4 5 6 board 1 2 3 4 5 nan\n", "samples.txt:2: board needs 6 finite numbers"},
        {good + "tool0 1 2 3 4 5 6 board 1 2 3 4 5 6 7\n", "samples.txt:2: unexpected \"7\""},
        {good + good, "2 samples: hand-eye calibration needs at least 3"},
        {"", "0 samples"},
    };
    for (const Case& c : cases) {
        std::vector<HandEyeSample> parsed;
        std::string error;
        EXPECT_FALSE(parry::calib::parse_hand_eye_samples(c.text, "samples.txt", parsed, error)) << c.text;
        EXPECT_NE(error.find(c.expected), std::string::npos) << error;
    }
    // Three samples with the same orientation: no rotation to solve from.
    std::vector<HandEyeSample> same(3, s.samples[0]);
    for (int i = 0; i < 3; ++i) same[static_cast<std::size_t>(i)].T_base_tool0.translation().x() += 0.1 * i;
    HandEyeSolution solution;
    std::string error;
    const bool solved = parry::calib::solve_hand_eye(same, HandEyeMethod::kPark, solution, error);
    if (solved) {  // OpenCV may return something; it must not be the truth presented as certain
        EXPECT_TRUE(!solution.T_base_camera.isApprox(true_camera(), 1e-6) || solution.calibration.position_max > 0);
    } else {
        EXPECT_FALSE(error.empty());
    }
}

TEST(HandEyeFile, RoundTripsExactlyAndRejectsBrokenFiles) {
    const Synthetic s = synthetic(8, 0.0005, 0.001, 3);
    HandEyeSolution solution;
    std::string error;
    ASSERT_TRUE(parry::calib::solve_hand_eye(s.samples, HandEyeMethod::kTsai, solution, error)) << error;
    const std::string text = parry::calib::format_hand_eye(solution.calibration);
    parry::HandEyeCalibration loaded;
    parry::ErrorText load_error;
    ASSERT_TRUE(parry::parse_hand_eye(text, "cam.toml", loaded, load_error)) << load_error.c_str();
    EXPECT_LT((loaded.T_base_camera.matrix() - solution.T_base_camera.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(loaded.samples, 8);
    EXPECT_NEAR(loaded.position_rms, solution.calibration.position_rms, 1e-6 * solution.calibration.position_rms);

    // Through a file, as the firmware loads it.
    const std::string path = "/tmp/parry-hand-eye-test-" + std::to_string(::getpid()) + ".toml";
    {
        std::FILE* f = std::fopen(path.c_str(), "w");
        ASSERT_NE(f, nullptr);
        std::fputs(text.c_str(), f);
        std::fclose(f);
    }
    ASSERT_TRUE(parry::load_hand_eye(path.c_str(), loaded, load_error)) << load_error.c_str();
    std::remove(path.c_str());
    EXPECT_FALSE(parry::load_hand_eye(path.c_str(), loaded, load_error));
    EXPECT_NE(std::string(load_error.c_str()).find("cannot open"), std::string::npos);

    const auto replaced = [&](const std::string& from, const std::string& to) {
        std::string t = text;
        const std::size_t at = t.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return t.replace(at, from.size(), to);
    };
    const struct {
        std::string text;
        const char* expected;
    } broken[] = {
        {replaced("format = 1", "format = 2"), "format must be 1"},
        {replaced("[T_base_camera]", "[camera]"), "missing table [T_base_camera]"},
        {replaced("rotation = [", "rotation = [0.5, "), "rotation must be an array of 9 numbers"},
        {replaced("rotation = [", "rotation = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5] #"), "is not a rotation"},
        {replaced("translation = [", "translation = [\"x\", "), "translation"},
        {replaced("samples = 8", "samples = 2"), "residuals.samples must be an integer 3..1000000"},
        {replaced("samples = 8", "samples = 4294967298"), "residuals.samples must be an integer 3..1000000"},
        {replaced("angle_max = ", "angle_max = -"), "residuals.angle_max must be a number >= 0"},
        {replaced("format = 1", "format = 1 ="), "TOML syntax error at line"},
    };
    for (const auto& b : broken) {
        parry::HandEyeCalibration out;
        EXPECT_FALSE(parry::parse_hand_eye(b.text, "cam.toml", out, load_error)) << b.text;
        EXPECT_NE(std::string(load_error.c_str()).find(b.expected), std::string::npos) << load_error.c_str();
        EXPECT_NE(std::string(load_error.c_str()).find("cam.toml"), std::string::npos);
    }
}

}  // namespace

namespace hand_eye_cell {

std::string read_text(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    std::string text;
    if (f == nullptr) return text;
    char chunk[4096];
    std::size_t got = 0;
    while ((got = std::fread(chunk, 1, sizeof chunk, f)) > 0) text.append(chunk, got);
    std::fclose(f);
    return text;
}

void write_text(const std::string& path, const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr) << path;
    std::fputs(text.c_str(), f);
    std::fclose(f);
}

std::string replaced_once(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
}

}  // namespace hand_eye_cell

// board/sim/cell.toml with [camera] hand_eye naming the file parry-calib handeye writes (the same
// format_hand_eye) on synthetic samples: the cell loads it and T_base_camera() is the solution.
TEST(HandEyeFile, CameraHandEyeKeyLoadsTheCalibrationAsTBaseCamera) {
    using namespace hand_eye_cell;
    const Synthetic s = synthetic(12, 0.0005, 0.001, 4);
    HandEyeSolution solution;
    std::string error;
    ASSERT_TRUE(parry::calib::solve_hand_eye(s.samples, HandEyeMethod::kPark, solution, error)) << error;
    const std::string dir = "/tmp/parry-hand-eye-cell-" + std::to_string(::getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
    write_text(dir + "/cam.toml", parry::calib::format_hand_eye(solution.calibration));

    char cwd[4096];
    ASSERT_NE(::getcwd(cwd, sizeof cwd), nullptr);
    std::string cell = read_text("board/sim/cell.toml");
    ASSERT_FALSE(cell.empty()) << "run from the repository root";
    cell = replaced_once(cell, "urdf = \"../robots/", "urdf = \"" + std::string(cwd) + "/board/robots/");
    cell = replaced_once(cell, "calibration = \"zed2i-sim.conf\"",
                         "calibration = \"" + std::string(cwd) + "/board/sim/zed2i-sim.conf\"");
    const std::string inline_mount = "[camera.T_base_camera]";
    const std::string with_both = replaced_once(cell, "[camera]\n", "[camera]\nhand_eye = \"cam.toml\"\n");
    const std::size_t mount = with_both.find(inline_mount);
    ASSERT_NE(mount, std::string::npos);
    std::string with_file = with_both;
    with_file.erase(mount, with_file.find("[camera.sim]") - mount);

    parry::CellConfig config;
    parry::ErrorText load_error;
    write_text(dir + "/cell.toml", with_file);
    ASSERT_EQ(parry::load_cell_config((dir + "/cell.toml").c_str(), config, load_error), parry::ConfigStatus::kOk)
        << load_error.c_str();
    EXPECT_EQ(std::string(config.camera.hand_eye_path), dir + "/cam.toml");
    const Eigen::Isometry3d inline_default = config.camera.T_base_camera();
    parry::HandEyeCalibration loaded;
    ASSERT_TRUE(parry::load_camera_hand_eye(config.camera, loaded, load_error)) << load_error.c_str();
    EXPECT_TRUE(config.camera.hand_eye_loaded);
    EXPECT_LT((config.camera.T_base_camera().matrix() - solution.T_base_camera.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((solution.T_base_camera.translation() - true_camera().translation()).norm(), 0.01);
    EXPECT_GT((config.camera.T_base_camera().translation() - inline_default.translation()).norm(), 0.1);
    EXPECT_EQ(loaded.samples, 12);
    {
        // The simulated cell's camera renders from the same mount, loaded by itself from the
        // same cell: parry-sim and parryd cannot disagree on where the camera is.
        parry::CellConfig fresh;
        ASSERT_EQ(parry::load_cell_config((dir + "/cell.toml").c_str(), fresh, load_error), parry::ConfigStatus::kOk);
        std::string why;
        const std::unique_ptr<parry::sim::StereoCamera> camera = parry::sim::StereoCamera::create(fresh, 1, why);
        ASSERT_NE(camera, nullptr) << why;
        const Eigen::Isometry3d expected = fresh.robot.T_world_base() * solution.T_base_camera;
        EXPECT_LT((camera->T_world_camera().matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    }

    // Both mounts: an error naming both keys.
    write_text(dir + "/cell.toml", with_both);
    EXPECT_EQ(parry::load_cell_config((dir + "/cell.toml").c_str(), config, load_error),
              parry::ConfigStatus::kInconsistent);
    EXPECT_NE(std::string(load_error.c_str()).find("camera.hand_eye and [camera.T_base_camera]"), std::string::npos)
        << load_error.c_str();

    // A missing or malformed file: an error naming the key and the file; nothing loaded.
    write_text(dir + "/cell.toml", with_file);
    ASSERT_EQ(parry::load_cell_config((dir + "/cell.toml").c_str(), config, load_error), parry::ConfigStatus::kOk);
    write_text(dir + "/cam.toml", "format = 1\n");
    EXPECT_FALSE(parry::load_camera_hand_eye(config.camera, loaded, load_error));
    EXPECT_FALSE(config.camera.hand_eye_loaded);
    EXPECT_NE(std::string(load_error.c_str()).find("camera.hand_eye: " + dir + "/cam.toml"), std::string::npos)
        << load_error.c_str();
    std::remove((dir + "/cam.toml").c_str());
    EXPECT_FALSE(parry::load_camera_hand_eye(config.camera, loaded, load_error));
    EXPECT_NE(std::string(load_error.c_str()).find("cannot open"), std::string::npos) << load_error.c_str();
    std::string why;
    EXPECT_EQ(parry::sim::StereoCamera::create(config, 1, why), nullptr);
    EXPECT_NE(why.find("camera.hand_eye: " + dir + "/cam.toml"), std::string::npos) << why;
    std::remove((dir + "/cell.toml").c_str());
    ASSERT_EQ(std::system(("rmdir " + dir).c_str()), 0);
}
