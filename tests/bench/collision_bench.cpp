// Primitive-pair distances (parry/collision_distance), whole-robot clearance queries and motion
// certificates (parry/collision_model).
// For comparison: FCL took 0.5–3.6 µs per primitive pair on this project's machines, which is why
// the table builder uses these hand-written distances.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../repo_file.hpp"
#include "cell/cell_setup.hpp"
#include "parry/collision_distance.hpp"
#include "parry/collision_model.hpp"

namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using parry::geom::Shape;

constexpr int kPool = 1024;     // distinct random inputs, cycled, so branches are not learnt
constexpr int kPosePool = 256;  // robot poses (8 frames each): stays in cache like FK output

std::mt19937_64& rng() {
    static std::mt19937_64 g(42);
    return g;
}
double uni(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng()); }
Vector3d vec(double s) { return Vector3d(uni(-s, s), uni(-s, s), uni(-s, s)); }
Matrix3d rotation() {
    std::normal_distribution<double> n(0.0, 1.0);
    Eigen::Quaterniond q(n(rng()), n(rng()), n(rng()), n(rng()));
    q.normalize();
    return q.toRotationMatrix();
}

// Shapes of robot-link size scattered in a 1.2 m cube: a mix of separated and overlapping pairs.
Shape make(char kind) {
    switch (kind) {
        case 's': return parry::geom::sphere(vec(0.6), uni(0.03, 0.1));
        case 'c': {
            const Vector3d a = vec(0.6);
            return parry::geom::capsule(a, a + vec(0.3), uni(0.03, 0.17));
        }
        case 'r':  // the shield plate: 0.30 square, rectangle swept by half its thickness
            return parry::geom::rectangle(vec(0.6), rotation(), 0.15, 0.15, 0.005);
        default:  // 'b'
            return parry::geom::box(vec(0.6), rotation(), Vector3d(uni(0.05, 0.3), uni(0.05, 0.3), uni(0.05, 0.3)),
                                    0.02);
    }
}

template <char A, char B>
void BM_Pair(benchmark::State& state) {
    std::vector<Shape> a(kPool);
    std::vector<Shape> b(kPool);
    for (int i = 0; i < kPool; ++i) {
        a[i] = make(A);
        b[i] = make(B);
    }
    int i = 0;
    int zero = 0;
    for (auto _ : state) {
        const double d = parry::geom::distance(a[i], b[i]);
        benchmark::DoNotOptimize(d);
        zero += d == 0.0;
        i = (i + 1) & (kPool - 1);
    }
    state.counters["overlap%"] = 100.0 * zero / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Pair<'s', 's'>)->Name("pair/sphere-sphere");
BENCHMARK(BM_Pair<'s', 'c'>)->Name("pair/sphere-capsule");
BENCHMARK(BM_Pair<'c', 'c'>)->Name("pair/capsule-capsule");
BENCHMARK(BM_Pair<'s', 'b'>)->Name("pair/sphere-box");
BENCHMARK(BM_Pair<'c', 'b'>)->Name("pair/capsule-box");
BENCHMARK(BM_Pair<'c', 'r'>)->Name("pair/capsule-rectangle");
BENCHMARK(BM_Pair<'r', 'b'>)->Name("pair/rectangle-box(GJK)");
BENCHMARK(BM_Pair<'b', 'b'>)->Name("pair/box-box(GJK)");

void BM_HalfSpace(benchmark::State& state) {
    std::vector<Shape> a(kPool);
    for (int i = 0; i < kPool; ++i) a[i] = make("scrb"[i % 4]);
    const parry::geom::HalfSpace floor{Vector3d::UnitZ(), -0.3};
    int i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(parry::geom::distance(a[i], floor));
        i = (i + 1) & (kPool - 1);
    }
}
BENCHMARK(BM_HalfSpace)->Name("pair/any-floor");

// ---------------------------------------------------------------- whole robot
Isometry3d joint(double x, double y, double z, const Vector3d& axis, double angle) {
    Isometry3d T = Isometry3d::Identity();
    T.translation() = Vector3d(x, y, z);
    T.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    return T;
}

struct Poses {
    Isometry3d p[8];
};

Poses fk(const double q[6]) {  // IRB 1600-6/1.2, irb1600.md §1.2
    Poses o;
    o.p[0] = Isometry3d::Identity();
    o.p[1] = joint(0, 0, 0, Vector3d::UnitZ(), q[0]);
    o.p[2] = o.p[1] * joint(0.150, 0, 0.4865, Vector3d::UnitY(), q[1]);
    o.p[3] = o.p[2] * joint(0, 0, 0.475, Vector3d::UnitY(), q[2]);
    o.p[4] = o.p[3] * joint(0.300, 0, 0, Vector3d::UnitX(), q[3]);
    o.p[5] = o.p[4] * joint(0.300, 0, 0, Vector3d::UnitY(), q[4]);
    o.p[6] = o.p[5] * joint(0.065, 0, 0, Vector3d::UnitX(), q[5]);
    Isometry3d f = Isometry3d::Identity();
    f.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    o.p[7] = o.p[6] * f;
    return o;
}

// The input's lists and the spans into them.
struct RobotInput {
    std::vector<parry::LinkPrimitive> primitives;
    std::vector<parry::Obstacle> obstacles;
    parry::CollisionModelInput in;
};

std::unique_ptr<RobotInput> robot_input(int obstacles) {
    // The project's own robot: primitives as the URDF carries them.
    parry::RobotModel robot;
    std::string error;
    if (!parry::load_robot_model(parry::testing::repo_file("board/robots/irb1600_6_12.urdf"), robot, error)) {
        std::fprintf(stderr, "collision_bench: %s\n", error.c_str());
        std::exit(1);
    }
    auto input = std::make_unique<RobotInput>();
    parry::CollisionModelInput& in = input->in;
    input->primitives = parry::link_primitives(robot);
    in.robot = input->primitives;
    in.margin = 0.02;
    in.T_world_base.translation() = Vector3d(0, 0, 0.45);
    in.pedestal_height = 0.45;
    in.pedestal_half_xy = Eigen::Vector2d(0.3, 0.3);
    for (int k = 0; k < obstacles; ++k) {
        parry::Obstacle o;
        o.kind = parry::ObstacleKind::kCylinder;
        std::snprintf(o.name, sizeof o.name, "pole_%d", k);
        const double a = 0.8 + 1.6 * k;
        o.center = Vector3d(1.0 * std::cos(a), 1.0 * std::sin(a), 0.0);
        o.radius = 0.04;
        o.height = 3.0;
        input->obstacles.push_back(o);
    }
    in.obstacles = input->obstacles;
    return input;
}

std::unique_ptr<parry::CollisionModel> built(const parry::CollisionModelInput& in) {
    auto m = std::make_unique<parry::CollisionModel>();
    parry::ErrorText error;
    if (m->build(in, error) != parry::CollisionModelStatus::kOk) {
        std::fprintf(stderr, "collision_bench: %s\n", error.c_str());
        std::exit(1);
    }
    return m;
}

std::vector<Poses> random_poses() {
    const double lo[6] = {-3.14, -1.1, -4.1, -3.49, -2.0, -6.98};
    const double hi[6] = {3.14, 1.92, 0.96, 3.49, 2.0, 6.98};
    std::vector<Poses> v(kPosePool);
    for (Poses& p : v) {
        double q[6];
        for (int j = 0; j < 6; ++j) q[j] = uni(lo[j], hi[j]);
        p = fk(q);
    }
    return v;
}

enum class Query { kClearance, kInCollision, kCapped };

void BM_Robot(benchmark::State& state) {
    const int obstacles = static_cast<int>(state.range(0));
    const Query query = static_cast<Query>(state.range(1));
    const std::unique_ptr<RobotInput> input = robot_input(obstacles);
    parry::CollisionModelInput in = input->in;
    if (state.range(2) == 0) {  // self pairs + floor only: the "~20 pair" case
        in.pedestal_height = 0.0;
    }
    const std::unique_ptr<parry::CollisionModel> model = built(in);
    const parry::CollisionModel& m = *model;
    std::vector<Poses> poses = random_poses();
    if (state.range(3) == 1) {  // collision-free poses only (what most table-builder checks see)
        std::vector<Poses> free;
        while (static_cast<int>(free.size()) < kPosePool) {
            for (const Poses& p : poses) {
                if (m.clearance(p.p) > 0.0 && static_cast<int>(free.size()) < kPosePool) {
                    free.push_back(p);
                }
            }
            poses = random_poses();
        }
        poses = free;
    }
    int i = 0;
    int colliding = 0;
    for (auto _ : state) {
        double c = 0.0;
        switch (query) {
            case Query::kClearance: c = m.clearance(poses[i].p); break;
            case Query::kInCollision: c = m.in_collision(poses[i].p) ? 0.0 : 1.0; break;
            case Query::kCapped: c = m.clearance_capped(poses[i].p, 0.02); break;
        }
        benchmark::DoNotOptimize(c);
        colliding += c <= 0.0;
        i = (i + 1) & (kPosePool - 1);
    }
    state.counters["pairs"] = static_cast<double>(m.pairs().size());
    state.counters["colliding%"] = 100.0 * colliding / static_cast<double>(state.iterations());
}
// args: obstacles, query kind, pedestal on/off, poses (0 random joint values, 1 collision-free)
BENCHMARK(BM_Robot)->Name("robot/clearance/self+floor")->Args({0, 0, 0, 0});
BENCHMARK(BM_Robot)->Name("robot/clearance/self+floor/free_poses")->Args({0, 0, 0, 1});
BENCHMARK(BM_Robot)->Name("robot/clearance/self+floor+pedestal+2poles")->Args({2, 0, 1, 0});
BENCHMARK(BM_Robot)->Name("robot/clearance/self+floor+pedestal+2poles/free_poses")->Args({2, 0, 1, 1});
BENCHMARK(BM_Robot)->Name("robot/clearance/self+floor+pedestal+8poles/free_poses")->Args({8, 0, 1, 1});
BENCHMARK(BM_Robot)->Name("robot/in_collision/self+floor+pedestal+2poles")->Args({2, 1, 1, 0});
BENCHMARK(BM_Robot)->Name("robot/in_collision/self+floor+pedestal+2poles/free_poses")->Args({2, 1, 1, 1});
BENCHMARK(BM_Robot)->Name("robot/capped(0.02)/self+floor+pedestal+2poles/free_poses")->Args({2, 2, 1, 1});

// Unpruned reference: every pair evaluated (what a naive loop would cost).
void BM_RobotUnpruned(benchmark::State& state) {
    const std::unique_ptr<parry::CollisionModel> model = built(robot_input(2)->in);
    const parry::CollisionModel& m = *model;
    const std::vector<Poses> poses = random_poses();
    Shape posed[parry::kMaxRobotPrimitives];
    const int n = static_cast<int>(m.pairs().size());
    int i = 0;
    for (auto _ : state) {
        m.posed_primitives(poses[i].p, posed);
        double best = 1e300;
        for (int k = 0; k < n; ++k) best = std::min(best, m.pair_distance(posed, k));
        benchmark::DoNotOptimize(best);
        i = (i + 1) & (kPosePool - 1);
    }
    state.counters["pairs"] = n;
}
BENCHMARK(BM_RobotUnpruned)->Name("robot/unpruned_all_pairs/self+floor+pedestal+2poles");

// Posing the 9 robot primitives alone (the fixed cost of every query).
void BM_RobotPoseOnly(benchmark::State& state) {
    const std::unique_ptr<parry::CollisionModel> model = built(robot_input(0)->in);
    const parry::CollisionModel& m = *model;
    const std::vector<Poses> poses = random_poses();
    Shape posed[parry::kMaxRobotPrimitives];
    int i = 0;
    for (auto _ : state) {
        m.posed_primitives(poses[i].p, posed);
        benchmark::DoNotOptimize(posed[3].a);
        i = (i + 1) & (kPosePool - 1);
    }
}
BENCHMARK(BM_RobotPoseOnly)->Name("robot/pose_primitives_only");

// ---------------------------------------------------------------- motion certificates
// A typical online re-aim in the sim cell: 0.3 s from home to a goal up to 0.3 rad away on the
// main axes and 0.6 rad on the wrist, smoothstep in time (within every speed limit), certified
// at the cell's max_joint_step.
void BM_CertifyMotion(benchmark::State& state) {
    parry::CellSetup cell;
    std::string error;
    if (!parry::load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) {
        std::fprintf(stderr, "collision_bench: %s\n", error.c_str());
        std::exit(1);
    }
    constexpr double kDuration = 0.3;
    const parry::JointVector home = cell.config.robot.home;
    std::vector<parry::JointVector> goals(kPosePool);
    for (parry::JointVector& goal : goals) {
        for (int j = 0; j < parry::kJointCount; ++j) goal[j] = home[j] + (j < 3 ? uni(-0.3, 0.3) : uni(-0.6, 0.6));
    }
    const double step = cell.config.collision.max_joint_step;
    int i = 0;
    int certified = 0;
    int samples = 0;
    for (auto _ : state) {
        const parry::JointVector delta = goals[i] - home;
        const auto position_at = [&](double t) {
            const double u = std::clamp(t / kDuration, 0.0, 1.0);
            return parry::JointVector(home + u * u * (3.0 - 2.0 * u) * delta);
        };
        const parry::CertifyResult r = cell.collision->certify_motion(position_at, kDuration, step, 0.0, 1000);
        benchmark::DoNotOptimize(r.time);
        certified += r.status == parry::CertifyStatus::kCertified;
        samples += r.samples;
        i = (i + 1) & (kPosePool - 1);
    }
    state.counters["certified%"] = 100.0 * certified / static_cast<double>(state.iterations());
    state.counters["samples"] = samples / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CertifyMotion)->Name("robot/certify_motion/sim_cell/0.3s_move")->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
