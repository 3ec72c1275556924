// parry-calib limits (tools/calib/signal_fit, limits_identify, limits_session) against exact
// signals and the physical simulated arm: Savitzky-Golay derivatives of polynomials and a known
// delay by cross-correlation; on the 250 kg-estimate cell, J1-J3 identify within 15 % of what
// their drives imply at each excitation pose (drive_capability.hpp: the joint alone, MuJoCo's
// M_jj and g_j plus the rotor's armature, the torque derated at the speeds reached, friction),
// and with every torque limit x 0.7 they identify at the ratio the drive model implies (J1,
// without gravity, at about 0.7x); bad input stops with a message before anything moves (a pose
// out of reach, a controller that does not answer), and a controller that stops (supervision)
// ends the session with the arm held.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "../repo_file.hpp"
#include "calib/drive_capability.hpp"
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

struct EstimateCell {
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

// The excursion's motion, sampled finely: it goes exactly `amplitude` out and back to rest,
// never past its ends, within the velocity limit and jerk 20 a, and its largest acceleration is
// the level, both ways, for levels that stop at the far end and levels that turn there, up to
// what excursion_reach() says; just above that no excursion is planned.
TEST(ExcursionPlan, ReachesItsLevelWithinItsAmplitudeAndLimits) {
    for (const double v_max : {2.618, 7.854}) {
        const double reach = calib::excursion_reach(calib::kExcitationAmplitude, v_max);
        EXPECT_GT(reach, calib::kExcitationJerkRatio * v_max) << v_max;  // beyond what stopping reaches
        for (const double amplitude : {calib::kExcitationAmplitude, -calib::kExcitationAmplitude}) {
            for (const double level : {5.0, 30.0, 0.9 * calib::kExcitationJerkRatio * v_max,
                                       1.3 * calib::kExcitationJerkRatio * v_max, reach}) {
                if (level > reach) continue;
                calib::ExcursionLegs legs;
                ASSERT_TRUE(calib::plan_excursion(0.3, amplitude, v_max, level, legs)) << v_max << ' ' << level;
                double lowest = 1e9, highest = -1e9, peak_a = 0.0, peak_v = 0.0, peak_j = 0.0, last_a = 0.0;
                const double dt = 1e-5;
                for (double t = 0.0; t <= legs.duration() + 0.01; t += dt) {
                    double p = 0.0, v = 0.0, a = 0.0;
                    legs.sample(t, p, v, a);
                    lowest = std::min(lowest, p);
                    highest = std::max(highest, p);
                    peak_a = std::max(peak_a, std::abs(a));
                    peak_v = std::max(peak_v, std::abs(v));
                    if (t > 0.0) peak_j = std::max(peak_j, std::abs(a - last_a) / dt);
                    last_a = a;
                }
                double p = 0.0, v = 0.0, a = 0.0;
                legs.sample(legs.duration() + 1.0, p, v, a);
                EXPECT_NEAR(p, 0.3, 1e-6);
                EXPECT_NEAR(v, 0.0, 1e-6);
                EXPECT_NEAR(lowest, std::min(0.3, 0.3 + amplitude), 1e-6) << v_max << ' ' << level;
                EXPECT_NEAR(highest, std::max(0.3, 0.3 + amplitude), 1e-6) << v_max << ' ' << level;
                EXPECT_LE(peak_v, v_max * (1.0 + 1e-9));
                // At the reach the plateau is a point, which the sampling sees within a jerk step.
                EXPECT_NEAR(peak_a, level, calib::kExcitationJerkRatio * level * dt) << v_max << ' ' << level;
                EXPECT_LE(peak_j, calib::kExcitationJerkRatio * level * (1.0 + 1e-6));
                EXPECT_TRUE(legs.turns || level <= calib::kExcitationJerkRatio * v_max) << level;
                EXPECT_TRUE(!legs.turns || level > 5.0) << level;
            }
        }
        calib::ExcursionLegs legs;
        EXPECT_FALSE(calib::plan_excursion(0.3, calib::kExcitationAmplitude, v_max, 1.01 * reach, legs));
    }
}

class LimitsSessionTest : public ::testing::Test, public EstimateCell {};

// J1-J3 at the three poses on the 250 kg-estimate cell with its torque limits x `torque_scale`:
// what the session identified per pose and what the drive model implies there, for the
// direction the session went. Computed once per scale (the tests below share them).
struct Identified {
    calib::LimitsResult result;
    double capability[3][3] = {};  // [joint][pose], rad/s^2
    bool bounded[3][3] = {};
};

const Identified& identified_250kg(double torque_scale) {
    static std::map<double, Identified> cache;
    if (const auto it = cache.find(torque_scale); it != cache.end()) return it->second;
    EstimateCell run;
    run.load();
    run.cell.config.robot.drives.torque *= torque_scale;
    run.world = std::make_unique<sim::SimCell>(run.cell, *run.model, run.egm);
    run.link = std::make_unique<calib::SimControllerLink>(*run.world);
    calib::LimitsPlan plan;
    plan.joints = {0, 1, 2};
    plan.poses = {0, 1, 2};
    Identified out;
    calib::LimitsSession session(run.cell, *run.link, run.egm);
    out.result = session.run(plan);
    std::string error;
    auto peer = sim::SimModel::load(run.cell, error);
    const std::vector<calib::ExcitationPose> poses = calib::excitation_poses(run.cell.config);
    for (const calib::Excursion& e : out.result.excursions) {
        if (out.capability[e.joint][e.pose] > 0.0) continue;
        const calib::DriveCapability c = calib::drive_capability(
            run.cell, *peer, run.egm, poses[static_cast<std::size_t>(e.pose)].q, e.joint, e.amplitude);
        out.capability[e.joint][e.pose] = c.acceleration;
        out.bounded[e.joint][e.pose] = c.bounded;
    }
    return cache.emplace(torque_scale, std::move(out)).first->second;
}

TEST(LimitsIdentification, J1ToJ3IdentifyWithin15PercentOfTheirDrivesAtEachPose) {
    const Identified& id = identified_250kg(1.0);
    ASSERT_TRUE(id.result.ok) << id.result.error;
    for (const calib::JointResult& jr : id.result.joints) {
        ASSERT_TRUE(jr.identified) << "J" << jr.joint + 1 << ": " << jr.note;
        for (int p = 0; p < 3; ++p) {
            const double found = jr.per_pose[static_cast<std::size_t>(p)], drive = id.capability[jr.joint][p];
            std::printf("J%d pose %d: identified %.2f rad/s^2, drive model %.2f%s\n", jr.joint + 1, p, found, drive,
                        id.bounded[jr.joint][p] ? "" : " (not bounded up to 20 v_max)");
            if (id.bounded[jr.joint][p]) {
                EXPECT_NEAR(found, drive, 0.15 * drive) << "J" << jr.joint + 1 << " pose " << p;
            } else {
                // The drives follow every level the excitation reaches: the session says so.
                EXPECT_NE(jr.note.find("a lower bound"), std::string::npos) << jr.note;
            }
        }
    }
    // It stepped up from the first level, never jumped: the levels tried rise until one fails.
    EXPECT_EQ(id.result.excursions.front().acceleration, calib::kFirstLevel);
    EXPECT_GT(id.result.lookahead, 0.010);
    EXPECT_LT(id.result.lookahead, 0.040);
}

TEST(LimitsIdentification, TorqueLimitsTimesPoint7IdentifyAtTheRatioTheDrivesImply) {
    const Identified& full = identified_250kg(1.0);
    const Identified& weak = identified_250kg(0.7);
    ASSERT_TRUE(full.result.ok) << full.result.error;
    // The session ends normally (no supervision stop): the excited joint's load on the others
    // stays within the abort band.
    ASSERT_TRUE(weak.result.ok) << weak.result.error;
    for (std::size_t k = 0; k < weak.result.joints.size(); ++k) {
        const calib::JointResult& w = weak.result.joints[k];
        const calib::JointResult& f = full.result.joints[k];
        for (int p = 0; p < 3; ++p) {
            const double found = w.per_pose[static_cast<std::size_t>(p)];
            const double drive = weak.capability[w.joint][p];
            if (found == 0.0) {
                // Below the first level: the drive model says so too.
                EXPECT_LT(drive, calib::kFirstLevel) << "J" << w.joint + 1 << " pose " << p;
                continue;
            }
            if (!full.bounded[w.joint][p]) continue;  // no unscaled figure to scale
            const double ratio = found / f.per_pose[static_cast<std::size_t>(p)];
            const double implied = drive / full.capability[w.joint][p];
            std::printf("J%d pose %d: x0.7 torque identifies %.3f x, the drive model %.3f x\n", w.joint + 1, p, ratio,
                        implied);
            EXPECT_NEAR(ratio, implied, 0.15 * implied) << "J" << w.joint + 1 << " pose " << p;
        }
        // Per joint (the least over the poses): J1 carries no gravity, and only its friction and
        // the derating keep it from 0.7 x. J2 and J3 hold gravity, which does not scale: there
        // the drive model's ratio above is the expectation, not 0.7.
        if (w.joint == 0) {
            ASSERT_TRUE(w.identified && f.identified) << w.note << f.note;
            const double ratio = w.acceleration / f.acceleration;
            std::printf("J1: x0.7 torque identifies %.3f x (%.2f against %.2f rad/s^2)\n", ratio, w.acceleration,
                        f.acceleration);
            EXPECT_NEAR(ratio, 0.7, 0.15 * 0.7);
        }
    }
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
