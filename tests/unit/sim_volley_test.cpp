// Volleys in the simulated cell (tools/sim/volley, sim_cell's ball bodies, sim_runner): the
// options' errors, the seeded gaps, two physical balls in flight together each judged as it is
// alone, and a lock-step volley run with the scripted sensor (one record per ball, two balls in
// flight at once, the same throws as single ones).
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "../sim_cell_fixture.hpp"
#include "parry/kinematics.hpp"
#include "sim/scripted_sensor.hpp"
#include "sim/sim_runner.hpp"
#include "sim/volley.hpp"

namespace {

using namespace parry;
using parry::sim::Outcome;
using parry::testing::HoldHome;

sim::VolleyConfig read(std::initializer_list<std::pair<const char*, const char*>> options, std::string& error) {
    sim::VolleyConfig v;
    for (const auto& [option, value] : options) {
        error = sim::read_volley_option(option, value, v);
        if (!error.empty()) return v;
    }
    error = sim::volley_config_error(v, false);
    return v;
}

// The error names the option, or is empty.
void expect_error(std::initializer_list<std::pair<const char*, const char*>> options, const char* names) {
    std::string error;
    (void)read(options, error);
    EXPECT_NE(error.find(names), std::string::npos) << "'" << error << "' should name " << names;
}

TEST(VolleyOptions, OutOfRangeValuesAreRefusedNamingTheOption) {
    expect_error({{"--volley", "0"}}, "--volley '0'");
    expect_error({{"--volley", "5"}}, "--volley '5'");  // kMaxVolley ball bodies
    expect_error({{"--volley", "2.5"}}, "--volley '2.5'");
    expect_error({{"--volley", "two"}}, "--volley 'two'");
    expect_error({{"--volley", "2"}, {"--interval", "-1"}}, "--interval '-1'");
    expect_error({{"--volley", "2"}, {"--interval", "0.05"}}, "--interval '0.05'");  // below kMinLaunchGap
    expect_error({{"--volley", "2"}, {"--interval", "1"}, {"--interval-jitter", "-0.1"}}, "--interval-jitter '-0.1'");
    expect_error({{"--volley", "2"}, {"--interval", "nan"}}, "--interval 'nan'");
}

TEST(VolleyOptions, ContradictionsAreRefusedNamingTheOption) {
    expect_error({{"--volley", "2"}}, "--interval");  // K > 1 needs a gap
    expect_error({{"--interval", "0.5"}}, "--volley");
    expect_error({{"--volley", "2"}, {"--interval", "0.5"}, {"--interval-jitter", "0.45"}}, "--interval-jitter");
    sim::VolleyConfig v;
    ASSERT_EQ(sim::read_volley_option("--volley", "2", v), "");
    ASSERT_EQ(sim::read_volley_option("--interval", "0.5", v), "");
    EXPECT_NE(sim::volley_config_error(v, true).find("--idle"), std::string::npos);
}

TEST(VolleyOptions, ConsistentOptionsAreTaken) {
    std::string error;
    const sim::VolleyConfig v = read({{"--volley", "3"}, {"--interval", "1.0"}, {"--interval-jitter", "0.9"}}, error);
    EXPECT_EQ(error, "");
    EXPECT_EQ(v.size, 3);
    EXPECT_DOUBLE_EQ(v.interval, 1.0);
    EXPECT_DOUBLE_EQ(v.jitter, 0.9);
    (void)read({{"--volley", "1"}}, error);
    EXPECT_EQ(error, "");  // one ball needs no interval
}

TEST(VolleyGaps, SeededGapsStayWithinTheJitterAndAboveTheMinimum) {
    sim::VolleyConfig v;
    v.size = 4;
    v.interval = 1.0;
    v.jitter = 0.9;
    sim::VolleyGaps a(v, 7), b(v, 7), c(v, 8);
    double low = 1e9, high = -1e9;
    bool differs = false;
    for (int volley = 0; volley < 500; ++volley) {
        const std::vector<double> offsets = a.next_offsets();
        ASSERT_EQ(offsets.size(), 4u);
        EXPECT_EQ(offsets, b.next_offsets());  // the same seed, the same gaps
        differs = differs || offsets != c.next_offsets();
        EXPECT_EQ(offsets[0], 0.0);
        for (std::size_t k = 1; k < offsets.size(); ++k) {
            const double gap = offsets[k] - offsets[k - 1];
            EXPECT_GE(gap, sim::kMinLaunchGap);
            EXPECT_GE(gap, 0.1 - 1e-12);
            EXPECT_LE(gap, 1.9 + 1e-12);
            low = std::min(low, gap);
            high = std::max(high, gap);
        }
    }
    EXPECT_TRUE(differs);
    // 1500 uniform gaps over [0.1, 1.9]: both ends are reached within a few hundredths.
    EXPECT_LT(low, 0.13);
    EXPECT_GT(high, 1.87);
    v.jitter = 0.0;
    EXPECT_EQ(sim::VolleyGaps(v, 1).next_offsets(), (std::vector<double>{0.0, 1.0, 2.0, 3.0}));
    v.size = 1;
    EXPECT_EQ(sim::VolleyGaps(v, 1).next_offsets(), (std::vector<double>{0.0}));
}

using SimVolleyTest = parry::testing::SimCellFixture;

TEST_F(SimVolleyTest, AModelHoldsOneToFourBalls) {
    std::string error;
    EXPECT_EQ(sim::SimModel::load(cell, error, 0), nullptr);
    EXPECT_NE(error.find("1 to 4 balls"), std::string::npos) << error;
    EXPECT_EQ(sim::SimModel::load(cell, error, 5), nullptr);
    auto model = load(4);
    ASSERT_NE(model, nullptr);
    EXPECT_EQ(model->ball_count, 4);
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(model->ball_of_geom(model->balls[static_cast<std::size_t>(k)].geom), k);
        EXPECT_DOUBLE_EQ(model->model()->body_mass[model->balls[static_cast<std::size_t>(k)].body], sim::kBallMass);
    }
    // One ball: the model of a single-ball cell, unchanged.
    EXPECT_EQ(sim::generate_mjcf(cell), sim::generate_mjcf(cell, 1));
    EXPECT_EQ(sim::generate_mjcf(cell).find("ball_2"), std::string::npos);
}

// A throw from 6 m at `target` (world), 0.5 s of flight.
sim::Throw throw_at(const CellSetup& cell, const Eigen::Vector3d& target) {
    sim::Throw t;
    t.launch.position = Eigen::Vector3d(6.0, target.y(), target.z() + 0.5);
    t.flight_time = 0.5;
    t.launch.velocity =
        sim::aim(t.launch.position, target, t.flight_time, sim::drag_constant(cell.config.ball_radius, sim::kBallMass));
    return t;
}

struct Verdict {
    Outcome outcome;
    bool shield, arm, fixed;
    double decided_at;  // s after its launch
};

// Throws `throws[k]` into ball k, `stagger` s apart, at the shield held at home; each ball's verdict.
std::vector<Verdict> judge(sim::SimCell& world, const std::vector<sim::Throw>& throws, double stagger,
                           const JointVector& home, int* both_in_flight = nullptr) {
    const HoldHome hold(home);
    std::vector<double> launched(throws.size(), -1.0);
    const double start = world.time();
    for (int i = 0; i < 400; ++i) {
        for (std::size_t k = 0; k < throws.size(); ++k) {
            if (launched[k] < 0.0 && world.time() >= start + static_cast<double>(k) * stagger - 1e-9) {
                launched[k] = world.time();
                world.launch(throws[k], static_cast<int>(k));
            }
        }
        hold.cycle(world);
        if (both_in_flight != nullptr && world.ball_in_flight(0) && world.ball_in_flight(1) &&
            world.adjudicator(0).outcome() == Outcome::kPending && world.adjudicator(1).outcome() == Outcome::kPending)
            ++*both_in_flight;
    }
    std::vector<Verdict> out;
    for (std::size_t k = 0; k < throws.size(); ++k) {
        const sim::Adjudicator& a = world.adjudicator(static_cast<int>(k));
        out.push_back(
            {a.outcome(), a.shield_touched(), a.arm_touched(), a.static_touched(), a.decided_at() - launched[k]});
    }
    return out;
}

TEST_F(SimVolleyTest, TwoPhysicalBallsInFlightTogetherEachGetTheVerdictTheyGetAlone) {
    const Eigen::Vector3d centre =
        (cell.T_world_base * forward_tool0(cell.geometry(), cell.config.robot.home)).translation();
    // 2 cm past the plate's edge into D_i (a hit, untouched), and through its centre (blocked): the
    // second ball's touches are its own.
    const std::vector<sim::Throw> throws = {throw_at(cell, Eigen::Vector3d(0.2, centre.y() - 0.22, centre.z())),
                                            throw_at(cell, Eigen::Vector3d(0.2, centre.y(), centre.z()))};
    std::vector<Verdict> alone;
    for (const sim::Throw& t : throws) {
        auto model = load();
        sim::SimCell world(cell, *model, motion);
        alone.push_back(judge(world, {t}, 0.0, cell.config.robot.home).front());
    }
    ASSERT_EQ(alone[0].outcome, Outcome::kHit);
    ASSERT_EQ(alone[1].outcome, Outcome::kBlocked);
    auto model = load(2);
    sim::SimCell world(cell, *model, motion);
    int together = 0;
    const std::vector<Verdict> volley = judge(world, throws, 0.1, cell.config.robot.home, &together);
    EXPECT_GT(together, 50);  // cycles with both balls in the air, undecided
    for (std::size_t k = 0; k < throws.size(); ++k) {
        EXPECT_EQ(volley[k].outcome, alone[k].outcome) << k;
        EXPECT_EQ(volley[k].shield, alone[k].shield) << k;
        EXPECT_EQ(volley[k].arm, alone[k].arm) << k;
        EXPECT_EQ(volley[k].fixed, alone[k].fixed) << k;
        EXPECT_NEAR(volley[k].decided_at, alone[k].decided_at, 0.005) << k;
    }
    EXPECT_TRUE(world.impact(0).shield_impulse.isZero());  // the hit never touched the shield
    EXPECT_GT(world.impact(1).shield_impulse.norm(), 0.5);
}

// Lock-step volleys of 2 balls 0.5 s apart.
sim::RunConfig pairs(int volleys) {
    sim::RunConfig config;
    config.throws = volleys;
    config.lockstep = true;
    config.lockstep_handover = 0.0;
    config.seed = 4;
    config.volley.size = 2;
    config.volley.interval = 0.5;
    config.volley.requested = config.volley.interval_given = true;
    return config;
}

TEST_F(SimVolleyTest, ALockStepScriptedVolleyRunRecordsEveryBallOnItsOwn) {
    auto model = load(2);
    sim::SimCell world(cell, *model, motion, sim::ArmModel::kKinematic);
    sim::ScriptedSensor sensor(cell);
    const sim::RunConfig config = pairs(3);
    sim::SimRunner::Hooks hooks;
    std::vector<std::string> lines;
    hooks.perception = [&](const std::string& line) {
        lines.push_back(line);
        EXPECT_TRUE(sensor.perceive(line));
    };
    int together = 0;
    hooks.after_cycle = [&](const sim::SimCell& c) { together += c.ball_in_flight(0) && c.ball_in_flight(1); };
    sim::SimRunner runner(cell, world, sensor, config, hooks);
    ASSERT_TRUE(runner.run());
    const std::vector<sim::ThrowRecord>& records = runner.records();
    ASSERT_EQ(records.size(), 6u);
    EXPECT_GT(together, 0);
    sim::Launcher single(cell.config, config.distribution, config.seed);
    for (std::size_t i = 0; i < records.size(); ++i) {
        const sim::ThrowRecord& r = records[i];
        EXPECT_EQ(r.volley, static_cast<int>(i / 2));
        EXPECT_EQ(r.ball_index, static_cast<int>(i % 2));
        EXPECT_EQ(r.ball_id, static_cast<int>(i) + 1);
        // The throws a seed draws, in volleys or not.
        const sim::Throw t = single.next();
        EXPECT_EQ(r.shot.launch.position, t.launch.position) << i;
        EXPECT_EQ(r.shot.launch.velocity, t.launch.velocity) << i;
        if (r.ball_index == 0) {
            EXPECT_TRUE(std::isnan(r.interval));
        } else {
            // Launched at the first cycle at or after its offset.
            EXPECT_GE(r.interval, 0.5 - 1e-9);
            EXPECT_LT(r.interval, 0.5 + sim::kEgmCycle + 1e-9);
            EXPECT_NEAR(r.launched_at - records[i - 1].launched_at, r.interval, 1e-12);
        }
        // Each ball judged on its own: decided in its own flight, its own shield touch.
        EXPECT_NE(r.outcome, Outcome::kPending) << i;
        EXPECT_LT(r.decided_after, r.shot.flight_time + 0.5) << i;
        EXPECT_NE(lines[i].find(" ball " + std::to_string(i + 1) + "\n"), std::string::npos) << lines[i];
    }
    // The second ball of a volley flies while the first is still undecided.
    for (std::size_t i = 0; i < records.size(); i += 2) {
        EXPECT_LT(records[i + 1].launched_at, records[i].launched_at + records[i].decided_after) << i;
    }
}

TEST_F(SimVolleyTest, AVolleyThatCannotBeDrawnIsRefusedNamingItsBall) {
    sim::RunConfig config = pairs(1);
    config.launch_filter = [](sim::Throw&, const std::vector<sim::BallState>&) { return false; };
    // A flight of one step: 10000 cheap draws, every one rejected.
    config.distribution.flight_time_min = config.distribution.flight_time_max = sim::kFlightStep;
    try {
        (void)sim::plan_throws(cell.config, config);
        FAIL() << "a volley no draw can make was planned";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("ball 1 of volley 1 cannot be drawn"), std::string::npos) << e.what();
    }
}

}  // namespace
