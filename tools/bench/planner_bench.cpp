#include "bench/planner_bench.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/ideal_intercept.hpp"
#include "cell/cell_setup.hpp"
#include "dynamics/rnea.hpp"
#include "parry/kinematics.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_query.hpp"
#include "plan/baselines/epase.hpp"
#include "plan/baselines/rrt_connect.hpp"
#include "plan/baselines/toppra.hpp"
#include "plan/insat_planner.hpp"
#include "plan/spline_check.hpp"
#include "plan/tunnel_planner.hpp"
#include "report/chart.hpp"
#include "table/sample_throws.hpp"

namespace parry::bench {
namespace {

constexpr double kOnlineBudget = 2.0;  // s, the paper's budget for online planners
// Hardware protocol: the paper's perception time and system overhead come off the flight time.
constexpr double kHardwarePerception = 0.0829;  // s
constexpr double kHardwareOverhead = 0.050;     // s

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct Options {
    int throws = 200;
    std::string protocol = "sim";
    std::uint64_t seed = 1;
    std::string out;
    std::string table = "build/tables/sim.parry";
    std::string cell = "board/sim/cell.toml";
};

// What a planner hands back for one throw.
// q, q', q'' of a trajectory at time t (for the joint torques).
using StateAt = std::function<void(double t, JointVector& q, JointVector& qd, JointVector& qdd)>;

struct Trajectory {
    double duration = 0.0;
    StateAt state;
};

struct Plan {
    bool found = false;
    double query = 0.0;      // s
    double execution = 0.0;  // s
    // s after the start from which the shield stays within half the pose tolerances of its final
    // pose (the table's certified block_time for ours; sampled for the online planners).
    double block = 0.0;
    JointVector final_q = JointVector::Zero();
    StateAt state;
};

StateAt spline_state(plan::SplineTrajectory s) {
    return [s = std::move(s)](double t, JointVector& q, JointVector& qd, JointVector& qdd) {
        q = s.at(t);
        qd = s.at(t, 1);
        qdd = s.at(t, 2);
    };
}

StateAt timed_state(plan::TimedPath path) {
    return [path = std::move(path)](double t, JointVector& q, JointVector& qd, JointVector& qdd) {
        const auto it = std::upper_bound(path.time.begin(), path.time.end(), t);
        const std::size_t i = std::min(path.time.size() - 1,
                                       static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - path.time.begin())));
        const double span = path.time[i] - path.time[i - 1];
        const double w = span > 0.0 ? std::clamp((t - path.time[i - 1]) / span, 0.0, 1.0) : 1.0;
        q = (1.0 - w) * path.q[i - 1] + w * path.q[i];
        qd = (1.0 - w) * path.qd[i - 1] + w * path.qd[i];
        qdd = path.qdd[i - 1];  // constant s'' over the grid interval
    };
}

struct Outcome {
    bool found = false, blocked = false, blocked_zero_query = false;
    bool misses = false;  // found, but its final shield pose does not stop the ball
    bool late = false;    // found and stops it, but not in time
    double query = 0.0, execution = 0.0, block = 0.0;
    JointVector rms_torque = JointVector::Zero();  // Nm, over the trajectory
};

struct Column {
    std::string name;
    std::string label;  // short, for the charts
    std::string paper_found, paper_blocked, paper_query, paper_execution;
    std::function<Plan(const BallisticPath&, const plan::TunnelGoals&)> planner;
    std::vector<Outcome> outcomes;
};

struct Stats {
    double mean = 0.0, sd = 0.0, max = 0.0;
};
Stats stats_of(const std::vector<double>& v) {
    Stats s;
    if (v.empty()) return s;
    for (double x : v) s.mean += x;
    s.mean /= static_cast<double>(v.size());
    for (double x : v) {
        s.sd += (x - s.mean) * (x - s.mean);
        s.max = std::max(s.max, x);
    }
    s.sd = std::sqrt(s.sd / static_cast<double>(v.size()));
    return s;
}

// The paper's percentage in a figure like "68.9 %" or "27.27 % (27.27)"; NaN for "-".
double paper_percent(const std::string& figure) {
    char* end = nullptr;
    const double value = std::strtod(figure.c_str(), &end);
    return end != figure.c_str() ? value : std::nan("");
}

// Table I (finds, blocks, with the paper's blocks as markers) as STEM.png and Table II's J1-J3
// RMS torques as STEM-torque.png (.svg: report_chart_extension); `run` names the run.
void write_charts(const std::vector<Column>& columns, const std::string& run, const std::string& stem) {
    BarChart rates;
    rates.title = "Table I: planners finding and blocking";
    rates.run = run;
    rates.x_label = "planner";
    rates.y_label = "throws (%)";
    rates.reference = "paper: Table I, blocks (red)";
    ChartSeries finds{"finds a solution", {}, ""}, blocks{"blocks", {}, ""};
    ChartSeries paper{"paper: blocks", {}, "#c80000"};
    BarChart torque;
    torque.title = "Table II: RMS joint torque";
    torque.run = run;
    torque.x_label = "planner";
    torque.y_label = "RMS torque (Nm)";
    torque.reference = "paper: Table II";
    std::vector<ChartSeries> joints;
    for (int j = 0; j < 3; ++j) joints.push_back({"J" + std::to_string(j + 1), {}, ""});
    for (const Column& column : columns) {
        rates.categories.push_back(column.label);
        torque.categories.push_back(column.label);
        double found = 0.0, blocked = 0.0;
        JointVector sum = JointVector::Zero();
        int moving = 0;
        for (const Outcome& o : column.outcomes) {
            found += o.found ? 1.0 : 0.0;
            blocked += o.blocked ? 1.0 : 0.0;
            if (o.found && o.execution > 0.0) {
                sum += o.rms_torque;
                ++moving;
            }
        }
        const double n = static_cast<double>(std::max<std::size_t>(1, column.outcomes.size()));
        finds.values.push_back(100.0 * found / n);
        blocks.values.push_back(100.0 * blocked / n);
        paper.values.push_back(paper_percent(column.paper_blocked));
        for (int j = 0; j < 3; ++j)
            joints[static_cast<std::size_t>(j)].values.push_back(moving > 0 ? sum[j] / moving : std::nan(""));
    }
    rates.bars = {finds, blocks};
    rates.markers = {paper};
    torque.bars = joints;
    draw_report_charts({{stem, rates}, {stem + "-torque", torque}}, "parry-bench planners");
}

// The physical ceiling of these throws (ideal_intercept.hpp), the ball known exactly from its launch
// (the hardware protocol's first sight; the sim protocol has no camera here), its path sampled
// every millisecond to D_i.
std::string ceiling_section(const CellSetup& cell, const TableView& table, const std::vector<SampleThrow>& throws,
                            const std::vector<TableAnswer>& answers) {
    constexpr double kStep = 0.001;  // s
    const IdealInterceptor ideal(cell, &table);
    int ceiling = 0, table_ceiling = 0;
    std::vector<double> floors;
    for (std::size_t k = 0; k < throws.size(); ++k) {
        std::vector<sim::BallState> flight;
        for (double t = 0.0; t <= answers[k].location.inner.time + 0.05; t += kStep)
            flight.push_back({throws[k].path.position(t), throws[k].path.velocity(t)});
        const IdealIntercept r = ideal.evaluate(flight, kStep, 0.0);
        ceiling += r.blockable;
        table_ceiling += r.table_blockable;
        if (r.floor >= 0.0) floors.push_back(r.floor);
    }
    const double n = static_cast<double>(std::max<std::size_t>(throws.size(), 1));
    const Stats f = stats_of(floors);
    char text[1024];
    std::snprintf(text, sizeof text,
                  "\n# The physical ceiling\n\nAn ideal controller that knows each ball exactly from its launch and "
                  "starts then from rest at home, under the cell's velocity, acceleration and jerk limits, with no "
                  "perception, query or overhead time (tools/bench/ideal_intercept.hpp):\n\n"
                  "| bound | throws it blocks |\n|---|---|\n"
                  "| ceiling: any plate pose along the path between the domes, normal within 30 deg of the ball's "
                  "direction, arriving at any speed, obstacles ignored | %.1f %% |\n"
                  "| table ceiling: the best of the table's trajectories | %.1f %% |\n\n"
                  "The ceiling's reach time of its best pose: %.3f ± %.3f s (max %.3f).\n",
                  100.0 * ceiling / n, 100.0 * table_ceiling / n, f.mean, f.sd, f.max);
    return text;
}

bool parse(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (i + 1 >= argc) {
            std::fprintf(stderr, "parry-bench planners: %s needs a value\n", arg.c_str());
            return false;
        }
        const std::string value = argv[++i];
        if (arg == "--throws")
            o.throws = std::atoi(value.c_str());
        else if (arg == "--protocol")
            o.protocol = value;
        else if (arg == "--seed")
            o.seed = std::strtoull(value.c_str(), nullptr, 10);
        else if (arg == "--out")
            o.out = value;
        else if (arg == "--table")
            o.table = value;
        else if (arg == "--cell")
            o.cell = value;
        else {
            std::fprintf(stderr, "parry-bench planners: unknown option %s\n", arg.c_str());
            return false;
        }
    }
    if (o.protocol != "sim" && o.protocol != "hardware") {
        std::fprintf(stderr, "parry-bench planners: --protocol '%s' must be sim or hardware\n", o.protocol.c_str());
        return false;
    }
    if (o.throws <= 0) {
        std::fprintf(stderr, "parry-bench planners: --throws must be positive\n");
        return false;
    }
    return true;
}

// The cell, its table and every planner of the comparison, with what they share.
struct Bench {
    Bench(const CellSetup& cell_setup, const TableView& view)
        : cell(cell_setup),
          query(view),
          tunnels(cell,
                  [] {
                      plan::TunnelPlannerOptions o;
                      o.insat = false;  // only its goals are used here
                      return o;
                  }()),
          clearance([this](const JointVector& q) { return tunnels.clearance(q); }),
          check(tunnels.segment_settings()),
          limits(cell.limits()),
          home(cell.config.robot.home),
          rrt(limits, clearance, check),
          fitter(limits),
          insat(limits, clearance, check),
          cores(static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))),
          epase(limits, clearance, check, plan::InsatSettings{}, cores) {}
    Bench(const Bench&) = delete;  // the planners hold references into it
    Bench& operator=(const Bench&) = delete;

    const CellSetup& cell;
    const TableQuery query;
    const plan::TunnelPlanner tunnels;
    const plan::ClearanceFunction clearance;
    const plan::SegmentCheckSettings& check;
    const JointLimits& limits;
    const JointVector home;
    const plan::RrtConnectPlanner rrt;
    const plan::TrajectoryOptimizer fitter;
    const plan::InsatPlanner insat;
    const int cores;
    const plan::EpasePlanner epase;
    // Latency breakdown of the successful full-strength RRT-Connect attempts, in ms.
    std::vector<double> rrt_plan_ms, rrt_simplify_ms, rrt_parameterise_ms;

    using Attempt = std::function<std::optional<Trajectory>(const JointVector& goal, double budget)>;

    // The same criterion as the table's block_time (tunnel_planner.cpp), by sampling backward
    // from the end every millisecond: generous to the online planners (no motion bound between
    // samples).
    double sampled_block_time(const StateAt& state, double duration, const JointVector& goal) const {
        constexpr double kStep = 0.001;  // s
        const double position_tolerance = 0.5 * cell.config.planner.pose_tolerance_position;
        const double angle_tolerance = 0.5 * cell.config.planner.pose_tolerance_angle;
        const Eigen::Vector3d plate_offset(0.0, 0.0, cell.config.shield.offset);
        const Eigen::Isometry3d final_pose = plate_pose(goal);
        const Eigen::Vector3d final_center = final_pose * plate_offset;
        JointVector q, qd, qdd;
        for (double t = duration; t > 0.0; t -= kStep) {
            state(t, q, qd, qdd);
            const Eigen::Isometry3d pose = plate_pose(q);
            const double angle = Eigen::AngleAxisd(final_pose.linear().transpose() * pose.linear()).angle();
            if ((pose * plate_offset - final_center).norm() > position_tolerance || angle > angle_tolerance)
                return std::min(duration, t + kStep);
        }
        return 0.0;
    }

    Eigen::Isometry3d plate_pose(const JointVector& q) const {
        return cell.T_world_base * forward_tool0(cell.geometry(), q);
    }

    // Online planners: the tunnel's goals in order of their time-optimal lower bound, the first
    // success within the budget wins.
    Plan online(const plan::TunnelGoals& goals, const Attempt& attempt) const {
        Plan p;
        const auto started = Clock::now();
        if (goals.covered_at_home) {
            p.found = true;
            p.final_q = home;
            p.query = seconds_since(started);
            return p;
        }
        std::vector<plan::GoalCandidate> order = goals.candidates;
        for (auto& c : order) c.duration = plan::lower_bound_duration(c.goal - home, limits);
        std::stable_sort(order.begin(), order.end(),
                         [](const auto& a, const auto& b) { return a.duration < b.duration; });
        for (const auto& c : order) {
            if (!(clearance(c.goal) >= check.min_clearance)) continue;  // no planner reaches a colliding goal
            const double left = kOnlineBudget - seconds_since(started);
            if (left <= 0.0) break;
            if (auto trajectory = attempt(c.goal, left)) {
                p.found = true;
                p.execution = trajectory->duration;
                p.block = sampled_block_time(trajectory->state, trajectory->duration, c.goal);
                p.state = std::move(trajectory->state);
                p.final_q = c.goal;
                break;
            }
        }
        p.query = seconds_since(started);
        return p;
    }

    // Shared by the geometric baselines: TOPP-RA along the smooth interpolation, or along the
    // polyline itself when the smooth one leaves free space.
    std::optional<Trajectory> parameterise(const std::vector<JointVector>& path) const {
        plan::TimedPath timed = plan::parameterise_spline(path, limits);
        bool free = timed.ok();
        for (std::size_t i = 1; free && i < timed.q.size(); ++i)
            free = plan::check_segment(timed.q[i - 1], timed.q[i], clearance, check).free;
        if (!free) timed = plan::parameterise_polyline(path, limits);
        if (!timed.ok()) return std::nullopt;
        const double duration = timed.duration();
        return Trajectory{duration, timed_state(std::move(timed))};
    }

    // The same geometric path, timed under our velocity, acceleration AND jerk limits: INSAT's
    // B-spline optimiser through its vertices (duration bisection, limits by the convex hull),
    // the first collision-free iterate. This is what makes the execution times comparable with
    // ours; TOPP-RA above ignores the jerk limit, which only favours the baselines.
    std::optional<Trajectory> parameterise_jerk_limited(const std::vector<JointVector>& path) const {
        const auto fitted = fitter.optimize(path, nullptr);
        for (const auto& s : fitted.iterates) {
            if (plan::check_spline(s, clearance, check).free) return Trajectory{s.duration, spline_state(s)};
        }
        return std::nullopt;
    }

    std::optional<Trajectory> rrt_full(const JointVector& goal, double budget) {
        const plan::GeometricPlan g = rrt.plan(home, goal, budget, true);
        if (!g.solved) return std::nullopt;
        const auto parameterise_started = Clock::now();
        std::optional<Trajectory> trajectory = parameterise(g.path);
        if (!trajectory) return std::nullopt;
        rrt_plan_ms.push_back(g.plan_time * 1e3);
        rrt_simplify_ms.push_back(g.simplify_time * 1e3);
        rrt_parameterise_ms.push_back(seconds_since(parameterise_started) * 1e3);
        return trajectory;
    }
    std::optional<Trajectory> rrt_full_jerk(const JointVector& goal, double budget) const {
        const plan::GeometricPlan g = rrt.plan(home, goal, budget, true);
        if (!g.solved) return std::nullopt;
        return parameterise_jerk_limited(g.path);
    }
    std::optional<Trajectory> rrt_paper(const JointVector& goal, double budget) const {
        const plan::GeometricPlan g = rrt.plan(home, goal, budget, false);
        if (!g.solved) return std::nullopt;
        return parameterise_jerk_limited(g.path);
    }
    std::optional<Trajectory> epase_toppra(const JointVector& goal, double budget) const {
        const plan::SearchPlan s = epase.plan(home, goal, budget);
        if (!s.solved) return std::nullopt;
        return parameterise(s.path);
    }
    std::optional<Trajectory> epase_jerk(const JointVector& goal, double budget) const {
        const plan::SearchPlan s = epase.plan(home, goal, budget);
        if (!s.solved) return std::nullopt;
        return parameterise_jerk_limited(s.path);
    }
    std::optional<Trajectory> insat_online(const JointVector& goal, double budget) const {
        const auto r = insat.plan(home, goal, 1 << 20, budget);
        if (!r.trajectory) return std::nullopt;
        return Trajectory{r.trajectory->duration, spline_state(*r.trajectory)};
    }

    // Ours: the table's answer, the query timed over repeats (one is close to the clock's resolution).
    Plan table_answer(const BallisticPath& path) const {
        Plan p;
        constexpr int kRepeats = 200;
        TableAnswer a;
        const auto started = Clock::now();
        for (int r = 0; r < kRepeats; ++r) a = query.query_world(path);
        p.query = seconds_since(started) / kRepeats;
        p.found = a.status == AnswerStatus::kTrajectory;
        if (p.found) {
            p.execution = a.trajectory->duration;
            p.block = a.trajectory->block_time;
            for (int j = 0; j < kJointCount; ++j) p.final_q[j] = a.trajectory->goal[j];
            plan::SplineTrajectory s;
            s.duration = a.trajectory->duration;
            for (int i = 0; i < a.trajectory->control_point_count; ++i) {
                JointVector q;
                for (int j = 0; j < kJointCount; ++j) q[j] = a.control_points[i].q[j];
                s.control_points.push_back(q);
            }
            p.state = spline_state(std::move(s));
        }
        return p;
    }
};

// The columns of Table I, each with the paper's figures beside it.
std::vector<Column> make_columns(Bench& bench) {
    // An online planner's column: the Bench member that makes one attempt (const or not).
    auto online = [&bench](auto attempt) {
        return [&bench, attempt](const BallisticPath&, const plan::TunnelGoals& g) {
            return bench.online(g, [&bench, attempt](const JointVector& goal, double budget) {
                return (bench.*attempt)(goal, budget);
            });
        };
    };
    std::vector<Column> columns;
    columns.push_back(
        {"ours (table)",
         "ours",
         "70.33 %",
         "68.9 %",
         "0.109 ± 0.033",
         "0.31 ± 0.2",
         [&bench](const BallisticPath& path, const plan::TunnelGoals&) { return bench.table_answer(path); },
         {}});
    columns.push_back({"RRT-Connect + simplifier + TOPP-RA (v, a limits; NO jerk limit)",
                       "RRT+TOPPRA",
                       "59.81 %",
                       "27.27 % (27.27)",
                       "17.5 ± 31.7",
                       "1.3 ± 0.97",
                       online(&Bench::rrt_full),
                       {}});
    columns.push_back({"RRT-Connect + simplifier + jerk-limited B-spline (our v, a, j limits)",
                       "RRT+jerk",
                       "-",
                       "-",
                       "-",
                       "-",
                       online(&Bench::rrt_full_jerk),
                       {}});
    columns.push_back({"RRT-Connect, paper's variant (raw path + B-spline fit)",
                       "RRT paper",
                       "59.81 %",
                       "27.27 % (27.27)",
                       "17.5 ± 31.7",
                       "1.3 ± 0.97",
                       online(&Bench::rrt_paper),
                       {}});
    columns.push_back({"ePA*SE (reduced, see below) + TOPP-RA (NO jerk limit)",
                       "EPS+TOPPRA",
                       "50.71 %",
                       "9.57 % (11)",
                       "231 ± 377",
                       "1.8 ± 0.87",
                       online(&Bench::epase_toppra),
                       {}});
    columns.push_back({"ePA*SE (reduced, see below) + jerk-limited B-spline",
                       "EPS+jerk",
                       "-",
                       "-",
                       "-",
                       "-",
                       online(&Bench::epase_jerk),
                       {}});
    columns.push_back({"online INSAT (no table)", "INSAT", "-", "-", "-", "-", online(&Bench::insat_online), {}});
    return columns;
}

// The protocol's throws, about 350 ms from first sight to impact (hardware) or the paper's
// simulation, 6-12 m and about 1.07 s of flight.
ThrowDistribution protocol_distribution(bool hardware) {
    ThrowDistribution distribution;
    distribution.min_distance = 6.0;
    distribution.max_distance = hardware ? 8.0 : 12.0;
    distribution.min_speed = hardware ? 17.0 : 6.0;
    distribution.max_speed = hardware ? 23.0 : 12.0;
    return distribution;
}

// Throws that cross both domes (the paper verified each of its 200 does), with the table's answer.
void sample_crossing_throws(const Bench& bench, const Options& options, std::vector<SampleThrow>& throws,
                            std::vector<TableAnswer>& answers) {
    const ThrowDistribution distribution = protocol_distribution(options.protocol == "hardware");
    for (std::uint64_t batch = 0; static_cast<int>(throws.size()) < options.throws && batch < 100; ++batch) {
        for (const SampleThrow& t :
             sample_throws(bench.cell.inner, distribution, options.throws, options.seed * 1000 + batch)) {
            if (static_cast<int>(throws.size()) >= options.throws) break;
            const TableAnswer a = bench.query.query_world(t.path);
            if (a.location.status != LocateStatus::kFound) continue;
            throws.push_back(t);
            answers.push_back(a);
        }
    }
}

// RMS joint torques along a found trajectory: RNEA with the shield as a point mass at the plate's
// centre, in link_6's frame.
JointVector rms_torque(const CellSetup& cell, const Plan& p) {
    constexpr double kTorqueStep = 0.002;  // s
    const Eigen::Vector3d shield_com =
        cell.robot.link6_to_tool0 *
        Eigen::Vector3d(0.0, 0.0, cell.config.shield.offset - 0.5 * cell.config.shield.thickness);
    JointVector q, qd, qdd, sum = JointVector::Zero();
    int samples = 0;
    for (double t = 0.0; t <= p.execution; t += kTorqueStep, ++samples) {
        p.state(t, q, qd, qdd);
        const JointVector tau =
            dynamics::inverse_dynamics(cell.robot, q, qd, qdd, 9.81, cell.config.shield.mass, shield_com);
        sum += tau.cwiseAbs2();
    }
    return (sum / samples).cwiseSqrt();
}

// Whether a plan blocks its throw: its final plate stops the ball before D_i, and the plate is
// in place (query + shield in place + the protocol's overhead) before the ball crosses it.
Outcome judge(const CellSetup& cell, const Plan& p, const SampleThrow& thrown, const TableAnswer& answer,
              double overhead) {
    Outcome o;
    o.found = p.found;
    o.query = p.query;
    o.execution = p.execution;
    o.block = p.block;
    if (p.found && p.state && p.execution > 0.0) o.rms_torque = rms_torque(cell, p);
    if (!p.found) return o;
    const double half_side = 0.5 * cell.config.shield.side;
    const Eigen::Isometry3d T_world_tool0 = cell.T_world_base * forward_tool0(cell.geometry(), p.final_q);
    const Eigen::Vector3d normal = T_world_tool0.linear().col(2);
    const Eigen::Vector3d center = T_world_tool0.translation() + cell.config.shield.offset * normal;
    const double t = plane_crossing_time(thrown.path, center, normal, 0.0);
    bool stops = std::isfinite(t) && t <= answer.location.inner.time + 1e-9;
    if (stops) {
        const Eigen::Vector3d d = thrown.path.position(t) - center;
        stops = std::abs(d.dot(T_world_tool0.linear().col(0))) <= half_side &&
                std::abs(d.dot(T_world_tool0.linear().col(1))) <= half_side;
    }
    o.blocked_zero_query = stops && overhead + p.block < t;
    o.blocked = stops && overhead + p.query + p.block < t;
    o.misses = !stops;
    o.late = stops && !o.blocked;
    return o;
}

// The limits' floor: per throw, the fastest any trajectory to any collision-free goal of its
// tunnel can be (the slowest joint's time-optimal S-curve under v, a and j, obstacles and the
// ball ignored); per table trajectory, the same bound for its own goal.
struct Floors {
    std::vector<double> any_goal, our_goal, our_execution;

    void add(const Bench& bench, const plan::TunnelGoals& goals, const TableAnswer& a) {
        if (!goals.covered_at_home) {
            double fastest = std::numeric_limits<double>::infinity();
            for (const plan::GoalCandidate& c : goals.candidates)
                if (bench.clearance(c.goal) >= bench.check.min_clearance)
                    fastest = std::min(fastest, plan::lower_bound_duration(c.goal - bench.home, bench.limits));
            if (std::isfinite(fastest)) any_goal.push_back(fastest);
        }
        if (a.status == AnswerStatus::kTrajectory && a.trajectory->duration > 0.0) {
            JointVector goal;
            for (int j = 0; j < kJointCount; ++j) goal[j] = a.trajectory->goal[j];
            our_goal.push_back(plan::lower_bound_duration(goal - bench.home, bench.limits));
            our_execution.push_back(a.trajectory->duration);
        }
    }

    [[nodiscard]] std::string section() const {
        const Stats any = stats_of(any_goal), own = stats_of(our_goal), ours = stats_of(our_execution);
        const auto below = [](const std::vector<double>& v, double limit) {
            return 100.0 *
                   static_cast<double>(std::count_if(v.begin(), v.end(), [&](double x) { return x <= limit; })) /
                   static_cast<double>(std::max<std::size_t>(v.size(), 1));
        };
        char line[1024];
        std::snprintf(line, sizeof line,
                      "\n# The limits' floor\n\nThe slowest joint's time-optimal rest-to-rest S-curve under the cell's "
                      "velocity, acceleration and jerk limits: no trajectory of any planner to that goal is faster, "
                      "obstacles ignored.\n\n"
                      "| | throws | mean ± sd (s) | max (s) | at most 0.25 s |\n|---|---|---|---|---|\n"
                      "| floor, fastest collision-free goal of the tunnel | %zu | %.3f ± %.3f | %.3f | %.1f %% |\n"
                      "| floor, the goal of our table trajectory | %zu | %.3f ± %.3f | %.3f | %.1f %% |\n"
                      "| our table trajectory, same throws | %zu | %.3f ± %.3f | %.3f | %.1f %% |\n",
                      any_goal.size(), any.mean, any.sd, any.max, below(any_goal, 0.25), our_goal.size(), own.mean,
                      own.sd, own.max, below(our_goal, 0.25), our_execution.size(), ours.mean, ours.sd, ours.max,
                      below(our_execution, 0.25));
        return line;
    }
};
// Table I (finds, blocks, times, with the paper's figures), the CSV of every outcome, and what
// limits each planner's block rate.
struct TableOne {
    std::string md, csv, limits_md;
};
TableOne table_one(const std::vector<Column>& columns, const std::vector<TableAnswer>& answers, const Options& options,
                   double mean_flight, int argc, char** argv) {
    const bool hardware = options.protocol == "hardware";
    const double n = static_cast<double>(answers.size());
    TableOne out;
    char line[1024];
    std::string command = "build/parry-bench";
    for (int i = 0; i < argc; ++i) command += std::string(" ") + argv[i];
    out.md += "Measured with `" + command + "`, on the table built by `build/parry-table build " + options.cell +
              " -o " + options.table + " --jobs 2` (deterministic: the same cell and tools give the same bytes).\n\n";
    std::snprintf(
        line, sizeof line,
        "# Table I — %s protocol, %zu throws (seed %llu), mean time to D_i %.3f s, online budget %.1f s%s\n\n",
        options.protocol.c_str(), answers.size(), static_cast<unsigned long long>(options.seed), mean_flight,
        kOnlineBudget, hardware ? ", perception 82.9 ms + overhead 50 ms subtracted" : "");
    out.md += line;
    out.md +=
        "| planner | finds a solution | successfully blocks | blocks, zero query time | query time (ms) mean ± sd "
        "(max) | execution time (s) mean ± sd | shield in place (s) mean ± sd | paper: found / blocks / query ms / "
        "execution s |\n";
    out.md += "|---|---|---|---|---|---|---|---|\n";
    out.csv = "planner,throw,found,blocked,blocked_zero_query,misses,late,query_s,execution_s,block_s\n";
    out.limits_md =
        "\n# What limits the block rate\n\nPer planner, of the throws it does not block: no solution found, found but "
        "the final shield pose does not stop the ball (geometry), found and stops it but the shield is not in place in "
        "time. Collisions are not a category: every trajectory counted as found is collision-free (certified "
        "check).\n\n"
        "| planner | not blocked | no solution | misses the ball | too late |\n|---|---|---|---|---|\n";
    for (const Column& column : columns) {
        int found = 0, blocked = 0, zero = 0, misses = 0, late = 0;
        std::vector<double> queries, executions, blocks;
        for (std::size_t k = 0; k < column.outcomes.size(); ++k) {
            const Outcome& o = column.outcomes[k];
            found += o.found;
            blocked += o.blocked;
            zero += o.blocked_zero_query;
            misses += o.misses;
            late += o.late;
            queries.push_back(o.query * 1e3);
            if (o.found) {
                executions.push_back(o.execution);
                blocks.push_back(o.block);
            }
            std::snprintf(line, sizeof line, "\"%s\",%zu,%d,%d,%d,%d,%d,%.9f,%.6f,%.6f\n", column.name.c_str(), k,
                          o.found, o.blocked, o.blocked_zero_query, o.misses, o.late, o.query, o.execution, o.block);
            out.csv += line;
        }
        const Stats q = stats_of(queries), e = stats_of(executions), b = stats_of(blocks);
        std::snprintf(line, sizeof line,
                      "| %s | %.2f %% | %.2f %% | %.2f %% | %.4f ± %.4f (%.4f) | %.3f ± %.3f | %.3f ± %.3f | %s / %s / "
                      "%s / %s |\n",
                      column.name.c_str(), 100.0 * found / n, 100.0 * blocked / n, 100.0 * zero / n, q.mean, q.sd,
                      q.max, e.mean, e.sd, b.mean, b.sd, column.paper_found.c_str(), column.paper_blocked.c_str(),
                      column.paper_query.c_str(), column.paper_execution.c_str());
        out.md += line;
        std::snprintf(line, sizeof line, "| %s | %d | %d | %d | %d |\n", column.name.c_str(),
                      static_cast<int>(column.outcomes.size()) - blocked,
                      static_cast<int>(column.outcomes.size()) - found, misses, late);
        out.limits_md += line;
    }
    // Why the table has no trajectory for a throw: the tunnel's unreachable reason.
    int reasons[8] = {};
    for (const TableAnswer& a : answers)
        if (a.status != AnswerStatus::kTrajectory) ++reasons[static_cast<unsigned>(a.reason) & 7u];
    out.limits_md += "\nOurs, throws without a table trajectory, by the tunnel's reason:";
    for (unsigned r = 1; r < 8; ++r) {
        if (reasons[r] == 0) continue;
        std::snprintf(line, sizeof line, " %s %d;", table::unreachable_name(static_cast<table::Unreachable>(r)),
                      reasons[r]);
        out.limits_md += line;
    }
    out.limits_md += "\n";
    out.md +=
        "\nExecution time: the trajectory's duration, rest to rest (the paper's figure). Shield in place: the time "
        "from which the shield stays within half the pose tolerances of its final pose (ours: the table's "
        "certified block_time; online planners: sampled every 1 ms); a block needs query + shield in place" +
        std::string(hardware ? " + perception + overhead" : "") + " < the ball's time to the shield plane.\n";
    out.md +=
        "TOPP-RA (as a user would run it) has no jerk limit, ours has: its rows are faster than physically "
        "allowed on this robot's assumed limits. The rows marked jerk-limited time the same kind of path under "
        "our v, a AND j limits (the even comparison).\n";
    return out;
}

// Table II: RMS joint torques of the found trajectories, with the paper's rows.
std::string table_two(const std::vector<Column>& columns) {
    std::string md =
        "\n# Table II — RMS joint torque (Nm), mean ± sd over the found trajectories (RNEA, paper-model inertials + "
        "the shield)\n\n";
    md += "| planner | J1 | J2 | J3 | J4 | J5 | J6 |\n|---|---|---|---|---|---|---|\n";
    char line[256];
    for (const Column& column : columns) {
        std::snprintf(line, sizeof line, "| %s |", column.name.c_str());
        md += line;
        for (int j = 0; j < kJointCount; ++j) {
            std::vector<double> v;
            for (const Outcome& o : column.outcomes)
                if (o.found && o.execution > 0.0) v.push_back(o.rms_torque[j]);
            const Stats s = stats_of(v);
            std::snprintf(line, sizeof line, " %.3g ± %.2g |", s.mean, s.sd);
            md += line;
        }
        md += "\n";
    }
    md += "| paper: RRT-C | 102 ± 40 | 130.2 ± 49 | 43.6 ± 24 | 0.35 ± 1.3 | 0.13 ± 0.35 | 0.015 ± 0.12 |\n";
    md += "| paper: ePA*SE | 61.4 ± 38 | 131 ± 52 | 39.5 ± 14 | 0.34 ± 1.3 | 0.11 ± 0.25 | 0.012 ± 0.09 |\n";
    md += "| paper: ours | 11 ± 11 | 24.5 ± 21 | 16.2 ± 16 | 0.031 ± 0.02 | 0.036 ± 0.03 | 0.0003 ± 0.0003 |\n";
    return md;
}

// Where the full-strength RRT-Connect spends its time, and why the reduced ePA*SE matches ours.
std::string baseline_notes(const Bench& bench) {
    auto median = [](std::vector<double> v) {
        if (v.empty()) return 0.0;
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    char line[512];
    std::snprintf(line, sizeof line,
                  "\nRRT-Connect (full strength), successful attempts (%zu): median plan %.3f ms, simplify + certified "
                  "re-check %.3f ms, TOPP-RA + collision re-check %.3f ms\n",
                  bench.rrt_plan_ms.size(), median(bench.rrt_plan_ms), median(bench.rrt_simplify_ms),
                  median(bench.rrt_parameterise_ms));
    std::string md = line;
    md +=
        "\nePA*SE is REDUCED (tools/plan/baselines/epase.hpp): weighted A* on INSAT's lattice with each expansion's "
        "edges checked in parallel (one thread per core, " +
        std::to_string(bench.cores) +
        " here), not ePA*SE's edge-level OPEN list with its independence check; it returns the path wA* returns, only "
        "its wall time can differ. Where it matches ours, this is why: its first expansion tries the snap-to-goal "
        "edge, "
        "the straight joint-space segment from home to the goal, and wherever that is free (every tunnel the table "
        "serves with a straight move, i.e. all but the INSAT detours) it finds our very segment in one expansion "
        "(query time in Table I); on the sim protocol the ball flies about 1 s, so those ms and its jerk-free TOPP-RA "
        "timing never "
        "decide a block. It only differs behind the pole and, on the hardware protocol, in time.\n";
    return md;
}

}  // namespace

int run_planner_bench(int argc, char** argv) {
    Options options;
    if (!parse(argc, argv, options)) return 2;
    CellSetup cell;
    std::string error;
    if (!load_cell_setup(options.cell, cell, error)) {
        std::fprintf(stderr, "parry-bench: %s\n", error.c_str());
        return 1;
    }
    TableView view;
    ErrorText load_error;
    if (view.open(options.table.c_str(), cell.cell_hash, load_error) != LoadStatus::kOk) {
        std::fprintf(stderr, "parry-bench: %s: %s (build it with `make table`)\n", options.table.c_str(),
                     load_error.c_str());
        return 1;
    }
    plan::RrtConnectPlanner::seed(static_cast<std::uint32_t>(options.seed));
    Bench bench(cell, view);
    std::vector<Column> columns = make_columns(bench);
    std::vector<SampleThrow> throws;
    std::vector<TableAnswer> answers;
    sample_crossing_throws(bench, options, throws, answers);

    const double overhead = options.protocol == "hardware" ? kHardwarePerception + kHardwareOverhead : 0.0;
    double flight_sum = 0.0;
    Floors floors;
    for (std::size_t k = 0; k < throws.size(); ++k) {
        const TableAnswer& a = answers[k];
        flight_sum += a.location.inner.time;
        const plan::TunnelGoals goals = bench.tunnels.goals(a.location.outer_cell, a.location.inner_cell);
        floors.add(bench, goals, a);
        for (Column& column : columns)
            column.outcomes.push_back(judge(cell, column.planner(throws[k].path, goals), throws[k], a, overhead));
        if ((k + 1) % 20 == 0) std::fprintf(stderr, "  %zu/%zu throws\n", k + 1, throws.size());
    }

    const TableOne one =
        table_one(columns, answers, options, flight_sum / static_cast<double>(throws.size()), argc, argv);
    const std::string md = one.md + table_two(columns) + baseline_notes(bench) + one.limits_md + floors.section() +
                           ceiling_section(cell, view, throws, answers);
    std::printf("%s", md.c_str());
    if (!options.out.empty()) {
        mkdir(options.out.c_str(), 0755);
        const std::string stem = options.out + "/planners-" + options.protocol;
        std::ofstream(stem + ".md") << md;
        std::ofstream(stem + ".csv") << one.csv;
        std::printf("\nwrote %s.md and %s.csv\n", stem.c_str(), stem.c_str());
        write_charts(columns,
                     options.protocol + " protocol, " + std::to_string(throws.size()) + " throws, seed " +
                         std::to_string(options.seed) + ", commit " + source_commit(),
                     stem);
    }
    return 0;
}

}  // namespace parry::bench
