// The online query end to end on a real table: the tiny test cell is planned, written, mapped
// the way the firmware maps it, and every answer is checked against the host-side content and
// against the robot's own kinematics.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>
#include <string>

#include "cell/cell_setup.hpp"
#include "parry/bspline.hpp"
#include "parry/kinematics.hpp"
#include "parry/table_query.hpp"
#include "table/sample_throws.hpp"
#include "table/table_builder.hpp"

namespace {

using Eigen::Vector3d;

struct Fixture {
    parry::CellSetup cell;
    parry::TableContent content;
    parry::TableView view;
};

// Throws from 3-12 m, up to 0.9 rad off the front.
parry::ThrowDistribution wide_throws() {
    parry::ThrowDistribution wide;
    wide.min_distance = 3.0;
    wide.max_distance = 12.0;
    wide.max_azimuth = 0.9;
    return wide;
}

const Fixture& fixture() {
    static Fixture* f = [] {
        auto* fx = new Fixture;
        std::string error;
        if (!parry::load_cell_setup("tests/cells/tiny.toml", fx->cell, error)) {
            ADD_FAILURE() << error;
            return fx;
        }
        parry::BuildSummary summary;
        const std::string path = "/tmp/parry-table-query-test-" + std::to_string(getpid()) + ".parry";
        parry::BuildOptions options;
        options.insat = false;  // the query is under test, not the planner: keep the build to seconds
        EXPECT_TRUE(parry::build_table(fx->cell, options, fx->content, summary, error)) << error;
        EXPECT_TRUE(parry::write_table(fx->content, path, error)) << error;
        parry::ErrorText load_error;
        EXPECT_EQ(fx->view.open(path.c_str(), fx->cell.cell_hash, load_error), parry::LoadStatus::kOk)
            << load_error.c_str();
        std::remove(path.c_str());
        return fx;
    }();
    return *f;
}

TEST(TableQuery, AnswersMatchTheBuiltContentForRandomThrows) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.view.is_open());
    const parry::TableQuery query(f.view);
    const auto throws = parry::sample_throws(f.cell.inner, wide_throws(), 4000, 99);
    const Eigen::Isometry3d T_base_world = f.cell.T_world_base.inverse();
    int trajectories = 0, unreachable = 0, none = 0;
    for (const auto& t : throws) {
        const parry::TableAnswer answer = query.query_world(t.path);
        // Located with the host's own grids, not the table's copy of them.
        const parry::TunnelLocation where = parry::locate_tunnel(f.cell.outer, f.cell.inner, t.path);
        ASSERT_EQ(answer.location.status, where.status);
        if (where.status != parry::LocateStatus::kFound) {
            EXPECT_EQ(answer.status, parry::AnswerStatus::kNoTunnel);
            ++none;
            continue;
        }
        const std::size_t tunnel =
            static_cast<std::size_t>(where.outer_cell) * f.cell.inner.cell_count + where.inner_cell;
        const auto& expected = f.content.tunnel_trajectory[tunnel];
        if (!expected) {
            ASSERT_EQ(answer.status, parry::AnswerStatus::kUnreachable);
            EXPECT_EQ(static_cast<std::uint32_t>(answer.reason), f.content.tunnel_reason[tunnel]);
            // A real throw flew through it, so the builder must not have called it pinched.
            EXPECT_NE(answer.reason, parry::table::Unreachable::kPinched)
                << "outer " << where.outer_cell << " inner " << where.inner_cell;
            ++unreachable;
            continue;
        }
        ASSERT_EQ(answer.status, parry::AnswerStatus::kTrajectory);
        ++trajectories;
        EXPECT_EQ(answer.trajectory->duration, expected->duration);
        ASSERT_EQ(answer.trajectory->control_point_count, expected->control_points.size());
        for (std::size_t i = 0; i < expected->control_points.size(); ++i) {
            for (int j = 0; j < parry::kJointCount; ++j) {
                EXPECT_EQ(answer.control_points[i].q[j], expected->control_points[i][j]);
            }
        }
        // The same path given in the base frame gets the same answer.
        parry::BallisticPath in_base;
        in_base.p0 = T_base_world * t.path.p0;
        in_base.v0 = T_base_world.linear() * t.path.v0;
        in_base.gravity = T_base_world.linear() * t.path.gravity;
        const parry::TableAnswer from_base = query.query_base(in_base);
        EXPECT_EQ(from_base.trajectory_id, answer.trajectory_id);
        EXPECT_NEAR(from_base.ball_at_shield_time, answer.ball_at_shield_time, 1e-9);
        // The deadline: the ball is on the shield's plane then, and had not reached it at D_o.
        const Vector3d c(answer.trajectory->shield_position[0], answer.trajectory->shield_position[1],
                         answer.trajectory->shield_position[2]);
        const Vector3d n(answer.trajectory->shield_normal[0], answer.trajectory->shield_normal[1],
                         answer.trajectory->shield_normal[2]);
        ASSERT_TRUE(std::isfinite(answer.ball_at_shield_time));
        EXPECT_NEAR(n.dot(t.path.position(answer.ball_at_shield_time) - c), 0.0, 1e-9);
        EXPECT_GT(n.dot(t.path.position(where.outer.time) - c), -1e-9);
        EXPECT_GE(answer.ball_at_shield_time, where.outer.time);
        EXPECT_LE(answer.ball_at_shield_time, where.inner.time + 1e-9);
    }
    EXPECT_GT(trajectories, 1000);
    EXPECT_GT(unreachable, 20);
    EXPECT_GT(none, 20);
}

TEST(TableQuery, EveryStoredTrajectoryStartsAtHomeAndPutsTheShieldWhereTheRecordSays) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.view.is_open());
    const auto& home = f.cell.config.robot.home;
    const double offset = f.cell.config.shield.offset;
    for (std::uint32_t id = 0; id < f.view.trajectory_count(); ++id) {
        const parry::table::TrajectoryRecord& record = *f.view.trajectory(id);
        const parry::BsplineView spline{record.degree, record.control_point_count, &f.view.control_points(record)->q,
                                        record.duration};
        ASSERT_TRUE(spline.valid());
        EXPECT_LT((parry::evaluate(spline, 0.0) - home).cwiseAbs().maxCoeff(), 1e-12);
        const parry::JointVector end = parry::evaluate(spline, record.duration);
        const parry::JointVector goal = Eigen::Map<const parry::JointVector>(record.goal);
        EXPECT_LT((end - goal).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_TRUE(f.cell.config.robot.limits.contains(goal));
        const Eigen::Isometry3d T_world_tool0 = f.cell.T_world_base * parry::forward_tool0(f.cell.geometry(), goal);
        const Vector3d normal = T_world_tool0.linear().col(2);
        const Vector3d plate = T_world_tool0.translation() + offset * normal;
        EXPECT_LT(
            (plate - Vector3d(record.shield_position[0], record.shield_position[1], record.shield_position[2])).norm(),
            1e-9);
        EXPECT_LT((normal - Vector3d(record.shield_normal[0], record.shield_normal[1], record.shield_normal[2])).norm(),
                  1e-9);
        EXPECT_LE(record.duration, f.cell.config.planner.max_duration);
    }
}

// block_time is a promise the firmware commits on: from then to the end the shield is within half
// the pose tolerances of its final pose. Checked by dense sampling with the arm's kinematics.
TEST(TableQuery, FromItsBlockTimeEveryShieldStaysWithinHalfThePoseTolerances) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.view.is_open());
    const double offset = f.cell.config.shield.offset;
    const double position_tolerance = 0.5 * f.cell.config.planner.pose_tolerance_position;
    const double angle_tolerance = 0.5 * f.cell.config.planner.pose_tolerance_angle;
    int moving = 0, early = 0;
    for (std::uint32_t id = 0; id < f.view.trajectory_count(); ++id) {
        const parry::table::TrajectoryRecord& record = *f.view.trajectory(id);
        const parry::BsplineView spline{record.degree, record.control_point_count, &f.view.control_points(record)->q,
                                        record.duration};
        ASSERT_GE(record.block_time, 0.0);
        ASSERT_LE(record.block_time, record.duration);
        auto plate = [&](double t) {
            return f.cell.T_world_base * parry::forward_tool0(f.cell.geometry(), parry::evaluate(spline, t));
        };
        const Eigen::Isometry3d final_pose = plate(record.duration);
        const Vector3d final_center = final_pose * Vector3d(0.0, 0.0, offset);
        constexpr int kSamples = 400;
        for (int k = 0; k <= kSamples; ++k) {
            const double t = record.block_time + (record.duration - record.block_time) * k / kSamples;
            const Eigen::Isometry3d pose = plate(t);
            EXPECT_LE((pose * Vector3d(0.0, 0.0, offset) - final_center).norm(), position_tolerance)
                << "trajectory " << id << " t " << t;
            EXPECT_LE(Eigen::AngleAxisd(final_pose.linear().transpose() * pose.linear()).angle(), angle_tolerance)
                << "trajectory " << id << " t " << t;
        }
        if (record.duration > 0.05) {
            ++moving;
            early += record.block_time < record.duration ? 1 : 0;
        }
    }
    // Straight moves get a block time before their end: most of the table's trajectories.
    EXPECT_GT(early, moving / 2);
}

// A square plate at the pose of `goal` stops a ball whose centre crosses the plate's plane
// inside the square shrunk by the ball's radius: checked with the arm's own kinematics, in the
// plate's own axes (tool0 x, y), independently of the query's inscribed-circle test.
bool plate_stops(const Fixture& f, const parry::table::TrajectoryRecord& record, const parry::BallisticPath& path,
                 double t) {
    const parry::JointVector goal = Eigen::Map<const parry::JointVector>(record.goal);
    const Eigen::Isometry3d T = f.cell.T_world_base * parry::forward_tool0(f.cell.geometry(), goal);
    const Vector3d plate = T.translation() + f.cell.config.shield.offset * T.linear().col(2);
    const Vector3d d = path.position(t) - plate;
    const double limit = 0.5 * f.cell.config.shield.side - f.cell.config.ball_radius;
    return std::abs(d.dot(T.linear().col(2))) < 1e-6 && std::abs(d.dot(T.linear().col(0))) <= limit &&
           std::abs(d.dot(T.linear().col(1))) <= limit;
}

// Cells a and b of `grid` are neighbours (or equal) on one face: their centres are at most one
// cell apart along each of the face's axes (from the geometry, not the query's index arithmetic).
bool adjacent(const parry::DomeGrid& grid, std::int32_t a, std::int32_t b) {
    const int f = grid.face_of_cell(a);
    if (f != grid.face_of_cell(b)) return false;
    const Vector3d d = grid.cell_center(a) - grid.cell_center(b);
    return std::abs(d[parry::face_u_axis(f)]) < 1.5 * grid.cell_du(f) &&
           std::abs(d[parry::face_v_axis(f)]) < 1.5 * grid.cell_dv(f);
}

TEST(TableQuery, TheFastestAlternativeStopsTheBallInTimeAndNoNeighbourIsFaster) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.view.is_open());
    const parry::TableQuery query(f.view);
    const auto throws = parry::sample_throws(f.cell.inner, wide_throws(), 1500, 7);
    const parry::DomeGrid& outer = f.cell.outer;
    const parry::DomeGrid& inner = f.cell.inner;
    int found = 0, for_unreachable = 0;
    for (const auto& t : throws) {
        const parry::TableAnswer answer = query.query_world(t.path);
        if (answer.location.status != parry::LocateStatus::kFound) continue;
        const double ready_after = 0.05;
        const parry::Alternative alt = query.fastest_alternative(answer, t.path, ready_after);
        // Brute force over every tunnel of the table.
        double best = 1e9;
        for (std::int32_t o = 0; o < outer.cell_count; ++o) {
            if (!adjacent(outer, o, answer.location.outer_cell)) continue;
            for (std::int32_t i = 0; i < inner.cell_count; ++i) {
                if (!adjacent(inner, i, answer.location.inner_cell)) continue;
                const std::uint32_t entry = f.view.tunnel_entry(o, i);
                if (!parry::table::is_trajectory(entry) || entry == answer.trajectory_id) continue;
                const parry::table::TrajectoryRecord* found_record = f.view.trajectory(entry);
                ASSERT_NE(found_record, nullptr);
                const auto& record = *found_record;
                const Vector3d c(record.shield_position[0], record.shield_position[1], record.shield_position[2]);
                const Vector3d n(record.shield_normal[0], record.shield_normal[1], record.shield_normal[2]);
                const double crossing = parry::plane_crossing_time(t.path, c, n, answer.location.outer.time);
                if (!(crossing >= ready_after + record.block_time)) continue;
                const Vector3d off = t.path.position(crossing) - c;
                if ((off - off.dot(n) * n).norm() > 0.5 * f.cell.config.shield.side - f.cell.config.ball_radius)
                    continue;
                best = std::min(best, record.block_time);
            }
        }
        if (!alt.found) {
            EXPECT_EQ(best, 1e9) << "a neighbour stops the ball but none was found";
            continue;
        }
        ++found;
        if (answer.status != parry::AnswerStatus::kTrajectory) ++for_unreachable;
        EXPECT_EQ(alt.block_time, best);
        const parry::table::TrajectoryRecord* alt_record = f.view.trajectory(alt.trajectory_id);
        ASSERT_NE(alt_record, nullptr);
        const auto& record = *alt_record;
        EXPECT_EQ(f.view.tunnel_entry(alt.outer_cell, alt.inner_cell), alt.trajectory_id);
        EXPECT_GE(alt.ball_at_shield_time, ready_after + record.block_time);
        EXPECT_TRUE(plate_stops(f, record, t.path, alt.ball_at_shield_time))
            << "alternative " << alt.trajectory_id << " does not stop the ball";
    }
    EXPECT_GT(found, 100);
    EXPECT_GT(for_unreachable, 5);
}

}  // namespace
