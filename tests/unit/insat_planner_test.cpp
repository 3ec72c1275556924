// INSAT in the sim cell: a goal whose straight joint-space move sweeps the shield through the
// pole is reached by a detour that the certified checker passes and that an independent fine
// sampling of the clearance confirms; every limit holds at dense samples. Building a table with
// INSAT twice gives the same bytes.
#include <gtest/gtest.h>

#include <cstring>

#include "../repo_file.hpp"
#include "../support/sim_cell_setup.hpp"
#include "cell/cell_setup.hpp"
#include "plan/insat_planner.hpp"
#include "plan/spline_check.hpp"
#include "plan/tunnel_planner.hpp"
#include "table/table_builder.hpp"
#include "table/table_file.hpp"

namespace {

using parry::JointVector;

struct Fixture {
    const parry::CellSetup& cell;
    std::unique_ptr<parry::plan::TunnelPlanner> tunnels;
};

const Fixture& sim_cell() {
    static const Fixture* fixture = [] {
        auto* fx = new Fixture{parry::testing::sim_cell_setup(), nullptr};
        parry::plan::TunnelPlannerOptions options;
        options.insat = false;
        fx->tunnels = std::make_unique<parry::plan::TunnelPlanner>(fx->cell, options);
        return fx;
    }();
    return *fixture;
}

TEST(InsatPlanner, FindsACertifiedDetourAroundThePoleWhereTheStraightLineCollides) {
    const Fixture& fx = sim_cell();
    const parry::plan::TunnelPlanner& v1 = *fx.tunnels;
    const parry::plan::ClearanceFunction clearance = [&](const JointVector& q) { return v1.clearance(q); };
    const JointVector home = fx.cell.config.robot.home;
    // An IK solution of a shield pose beyond the pole (a target of one of the sim table's
    // all-colliding tunnels).
    JointVector goal;
    goal << 0.62, 0.89, 0.45, 0.07, -1.51, -1.72;
    ASSERT_GT(clearance(goal), 0.0);
    const auto straight = parry::plan::check_segment(home, goal, clearance, v1.segment_settings());
    ASSERT_FALSE(straight.free) << "the straight move must collide for this test to mean anything";
    Eigen::Isometry3d frames[parry::kArmFrameCount];
    parry::forward_links(fx.cell.geometry(), home + straight.first_contact * (goal - home), frames);
    EXPECT_NE(std::strstr(fx.cell.collision->describe(fx.cell.collision->closest_pair_arm(frames)).c_str(), "pole"),
              nullptr);

    const parry::JointLimits& limits = fx.cell.limits();
    const parry::plan::InsatPlanner insat(limits, clearance, v1.segment_settings());
    const parry::plan::InsatResult result = insat.plan(home, goal);
    ASSERT_TRUE(result.trajectory.has_value()) << result.stats.expansions << " expansions";
    const parry::plan::SplineTrajectory& s = *result.trajectory;
    std::printf("INSAT: %d expansions, %d trajectory optimisations, duration %.3f s, path %.3f rad\n",
                result.stats.expansions, result.stats.trajopts, s.duration, s.path_length);
    EXPECT_TRUE(parry::plan::check_spline(s, clearance, v1.segment_settings()).free);
    EXPECT_LT((s.at(0.0) - home).norm(), 1e-12);
    EXPECT_LT((s.at(s.duration) - goal).norm(), 1e-12);
    // Independent of the certificate: 20 000 samples, every one clear, every limit held.
    for (int k = 0; k <= 20000; ++k) {
        const double t = s.duration * k / 20000.0;
        ASSERT_GT(clearance(s.at(t)), 0.0) << "t " << t;
        const JointVector v = s.at(t, 1), a = s.at(t, 2), jerk = s.at(t, 3), q = s.at(t);
        for (int j = 0; j < parry::kJointCount; ++j) {
            ASSERT_LE(std::abs(v[j]), limits.velocity[j] * (1 + 1e-9));
            ASSERT_LE(std::abs(a[j]), limits.acceleration[j] * (1 + 1e-9));
            ASSERT_LE(std::abs(jerk[j]), limits.jerk[j] * (1 + 1e-9));
            ASSERT_GE(q[j], limits.lower[j] - 1e-9);
            ASSERT_LE(q[j], limits.upper[j] + 1e-9);
        }
    }
}

TEST(InsatPlanner, TableWithInsatIsDeterministic) {
    parry::CellSetup cell;
    std::string error;
    ASSERT_TRUE(parry::load_cell_setup(parry::testing::repo_file("tests/cells/tiny.toml"), cell, error)) << error;
    std::vector<unsigned char> bytes[2];
    parry::BuildSummary summary;
    for (int run = 0; run < 2; ++run) {
        parry::BuildOptions options;
        options.jobs = 2;
        // One shard (tunnels 819..839, behind the pole, where INSAT recovers some of the
        // all-colliding ones) and a small search budget keep the test to seconds; the full table
        // belongs in `make table`.
        options.shard_index = 39;
        options.shard_count = 48;
        options.insat_expansion_budget = 12;
        parry::TableContent content;
        ASSERT_TRUE(parry::build_table(cell, options, content, summary, error)) << error;
        ASSERT_TRUE(parry::encode_table(content, bytes[run], error)) << error;
    }
    std::printf("tiny cell shard 39/48: %zu tunnels, INSAT ran on %zu and recovered %zu\n", summary.tunnels,
                summary.insat_tunnels, summary.insat_recovered);
    EXPECT_GT(summary.insat_recovered, 0u) << "the shard must exercise INSAT";
    EXPECT_EQ(bytes[0], bytes[1]);
}

}  // namespace
