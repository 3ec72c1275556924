// parry-calib limits (tools/calib/signal_fit, limits_identify, limits_session) against exact
// signals and the physical simulated arm: Savitzky-Golay derivatives of polynomials and a known
// delay by cross-correlation; on the 250 kg-estimate cell, J1 (no gravity) identifies within 15 %
// of what its drive implies, tau_max / M_11 at the excitation pose (MuJoCo's mass matrix plus
// the rotor's armature); bad
// input stops with a message before anything moves (a pose out of reach, a controller that does
// not answer), and a controller that stops (supervision) ends the session with the arm held.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include "../repo_file.hpp"
#include "calib/sim_controller_link.hpp"
#include "calib/signal_fit.hpp"

namespace {

using namespace parry;

TEST(SignalFit, SavitzkyGolayDerivativesOfACubicAreExact) {
    const double dt = 0.004;
    std::vector<double> x;
    for (int i = 0; i < 200; ++i) {
        const double t = i * dt;
        x.push_back(0.3 - 1.5 * t + 2.0 * t * t + 4.0 * t * t * t);
    }
    const auto v = calib::savitzky_golay(x, dt, 5, 1);
    const auto a = calib::savitzky_golay(x, dt, 5, 2);
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double t = static_cast<double>(i) * dt;
        EXPECT_NEAR(v[i], -1.5 + 4.0 * t + 12.0 * t * t, 1e-8) << i;
        EXPECT_NEAR(a[i], 4.0 + 24.0 * t, 1e-6) << i;
    }
}

TEST(SignalFit, CrossCorrelationFindsAKnownDelay) {
    const double dt = 0.004;
    std::vector<double> x, y;
    for (int i = 0; i < 400; ++i) {
        const double t = i * dt;
        x.push_back(std::exp(-std::pow((t - 0.6) / 0.08, 2)));
        y.push_back(std::exp(-std::pow((t - 0.6 - 0.0213) / 0.08, 2)));  // 21.3 ms later
    }
    EXPECT_NEAR(calib::cross_correlation_lag(x, y, dt, 0.2), 0.0213, 0.0005);
    EXPECT_NEAR(calib::cross_correlation_lag(x, x, dt, 0.2), 0.0, 1e-12);
}

class LimitsSessionTest : public ::testing::Test {
protected:
    // The sim cell with the 250 kg-estimate inertials: its J1-J3 capability lies below what a
    // jerk = 20 x a excitation can reach within the velocity limits (the paper model's does not).
    void load(const std::string& extra_sed = "") {
        const std::string cell_text = [] {
            std::ifstream in(parry::testing::repo_file("board/sim/cell.toml"));
            std::stringstream s;
            s << in.rdbuf();
            return s.str();
        }();
        std::string text = cell_text;
        auto replace = [&](const std::string& from, const std::string& to) {
            const std::size_t at = text.find(from);
            ASSERT_NE(at, std::string::npos) << from;
            text.replace(at, from.size(), to);
        };
        replace("../robots/irb1600_6_12.urdf", parry::testing::repo_file("board/robots/irb1600_6_12_estimate250.urdf"));
        replace("inertials = \"paper-model\"", "inertials = \"estimate-250kg\"");
        if (!extra_sed.empty()) replace("torque = [800.0, 800.0, 250.0, 30.0, 30.0, 20.0]", extra_sed);
        path = ::testing::TempDir() + "limits_cell.toml";
        std::ofstream(path) << text;
        // Relative paths of the cell ([camera] calibration) resolve from the board folder.
        std::string error;
        ASSERT_TRUE(load_cell_setup(path, cell, error)) << error;
        model = sim::SimModel::load(cell, error);
        ASSERT_NE(model, nullptr) << error;
        egm.velocity_limit = cell.limits().velocity;
        world = std::make_unique<sim::SimCell>(cell, *model, egm);
        link = std::make_unique<calib::SimControllerLink>(*world);
    }
    std::string path;
    CellSetup cell;
    std::unique_ptr<sim::SimModel> model;
    sim::EgmMotionConfig egm;
    std::unique_ptr<sim::SimCell> world;
    std::unique_ptr<calib::SimControllerLink> link;
};

TEST_F(LimitsSessionTest, J1IdentifiesWithin15PercentOfItsDriveOverM11) {
    load();
    calib::LimitsPlan plan;
    plan.joints = {0};
    plan.poses = {2};  // stretched: J1's largest inertia, the pose that bounds it
    calib::LimitsSession session(cell, *link, egm);
    const calib::LimitsResult r = session.run(plan);
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.joints.size(), 1u);
    ASSERT_TRUE(r.joints[0].identified) << r.joints[0].note;
    EXPECT_FALSE(r.joints[0].capped);
    // The peer: MuJoCo's M_11 of the arm at the pose plus the J1 rotor's inertia (the cell's
    // armature); J1's axis is vertical, so g_1 = 0.
    std::string error;
    auto peer = sim::SimModel::load(cell, error);
    const JointVector q = calib::excitation_poses(cell.config)[2].q;
    for (int j = 0; j < kJointCount; ++j) peer->data()->qpos[peer->joint_qpos[j]] = q[j];
    mj_forward(peer->model(), peer->data());
    const double m11 = peer->data()->qM[peer->model()->dof_Madr[peer->joint_dof[0]]] + cell.config.robot.drives.armature[0];
    const double capability = cell.config.robot.drives.torque[0] / m11;
    EXPECT_NEAR(r.joints[0].acceleration, capability, 0.15 * capability) << "M_11 " << m11;
    std::printf("J1 identified %.2f rad/s^2, tau / M_11 = %.2f rad/s^2\n", r.joints[0].acceleration, capability);
    // It stepped up from the first level, never jumped: the levels tried rise until one fails.
    ASSERT_GE(r.excursions.size(), 3u);
    EXPECT_EQ(r.excursions.front().acceleration, calib::kFirstLevel);
    EXPECT_GT(r.lookahead, 0.010);
    EXPECT_LT(r.lookahead, 0.040);
}

TEST_F(LimitsSessionTest, APoseOutOfReachStopsBeforeAnythingMoves) {
    load();
    cell.config.robot.home[2] = cell.limits().upper[2] - 0.1;  // the excitation pose's J3 near its limit
    calib::LimitsPlan plan;
    plan.joints = {2};
    plan.poses = {1};
    calib::LimitsSession session(cell, *link, egm);
    const calib::LimitsResult r = session.run(plan);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("pose 'mid' is out of reach"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("nothing moved"), std::string::npos) << r.error;
    EXPECT_TRUE(r.excursions.empty());
    EXPECT_EQ(world->time(), 0.0);  // not one EGM cycle
}

struct SilentController : calib::ControllerLink {
    bool receive(EgmRobot&) override { return false; }
    void reply(const EgmSensor&) override { ++replies; }
    int replies = 0;
};

TEST_F(LimitsSessionTest, AControllerThatDoesNotAnswerStopsTheSession) {
    load();
    SilentController silent;
    calib::LimitsPlan plan;
    plan.joints = {0};
    plan.poses = {1};
    calib::LimitsSession session(cell, silent, egm);
    const calib::LimitsResult r = session.run(plan);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("does not answer"), std::string::npos) << r.error;
    EXPECT_EQ(silent.replies, 0);
}

TEST_F(LimitsSessionTest, AControllerStopDuringTheExcitationEndsTheSessionWithTheArmHeld) {
    // Weak drives and a tight supervision band: the excitation soon asks for more than the
    // drives give, and the simulated controller stops.
    load("torque = [150.0, 800.0, 250.0, 30.0, 30.0, 20.0]");
    cell.config.robot.drives.tracking_limit.setConstant(0.03);
    world = std::make_unique<sim::SimCell>(cell, *model, egm);
    link = std::make_unique<calib::SimControllerLink>(*world);
    calib::LimitsPlan plan;
    plan.joints = {0};
    plan.poses = {2};
    calib::LimitsSession session(cell, *link, egm);
    const calib::LimitsResult r = session.run(plan);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("the robot controller stopped"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("the arm was held at rest"), std::string::npos) << r.error;
    ASSERT_TRUE(world->stop().stopped);
    std::printf("%s\n", r.error.c_str());
    EXPECT_FALSE(r.joints[0].identified);
    const JointVector held = world->joints();
    for (int i = 0; i < 50; ++i) world->advance_cycle();
    EXPECT_EQ(world->joints(), held);
}

}  // namespace
