#include "sim/launcher.hpp"

#include <cmath>
#include <stdexcept>

#include "parry/dome.hpp"
#include "sim/sim_model.hpp"

namespace parry::sim {

const char* protocol_name(Protocol protocol) { return protocol == Protocol::kSim ? "sim" : "hardware"; }

LaunchDistribution protocol_distribution(Protocol protocol) {
    LaunchDistribution d;
    if (protocol == Protocol::kHardware) {
        d.distance_min = 6.0;
        d.distance_max = 8.0;
        d.azimuth_min = -0.5;
        d.azimuth_max = 0.5;
        d.height_min = 1.0;
        d.height_max = 2.0;
        d.flight_time_min = 0.30;
        d.flight_time_max = 0.40;
    }
    return d;
}

namespace {

bool inside(const Eigen::Vector3d& p, const Eigen::Vector3d& center, const Eigen::Vector3d& half) {
    return ((p - center).cwiseAbs() - half).maxCoeff() < 0.0;
}

// The face crossed last between `before` (outside) and `after` (inside).
int entry_face(const Eigen::Vector3d& before, const Eigen::Vector3d& after, const Eigen::Vector3d& center,
               const Eigen::Vector3d& half) {
    int face = -1;
    double latest = -1.0;
    for (int a = 0; a < 3; ++a) {
        const double b = std::abs(before[a] - center[a]);
        if (b <= half[a]) continue;
        const double fraction = (b - half[a]) / (b - std::abs(after[a] - center[a]));
        if (fraction > latest) {
            latest = fraction;
            face = 2 * a + (before[a] - center[a] > 0.0 ? 0 : 1);
        }
    }
    return face;
}

}  // namespace

DomeCrossing dome_crossing(const std::vector<BallState>& flight, double dt, const CellConfig& cell) {
    DomeCrossing c;
    const DomeConfig& d = cell.domes;
    if (flight.empty() || inside(flight.front().position, d.center, d.outer_half)) return c;
    bool in_outer = false;
    for (std::size_t i = 1; i < flight.size(); ++i) {
        const Eigen::Vector3d& p = flight[i].position;
        const Eigen::Vector3d& before = flight[i - 1].position;
        if (p.z() < cell.ball_radius) return c;  // on the floor first
        if (!in_outer && inside(p, d.center, d.outer_half)) {
            in_outer = true;
            c.outer_face = entry_face(before, p, d.center, d.outer_half);
            c.outer_time = static_cast<double>(i) * dt;
        }
        if (in_outer && inside(p, d.center, d.inner_half)) {
            c.inner_face = entry_face(before, p, d.center, d.inner_half);
            c.inner_time = static_cast<double>(i) * dt;
            c.crosses_both = c.outer_face >= 0 && c.inner_face >= 0 && (d.outer_faces & (1u << c.outer_face)) &&
                             (d.inner_faces & (1u << c.inner_face));
            return c;
        }
    }
    return c;
}

Eigen::Vector3d aim(const Eigen::Vector3d& from, const Eigen::Vector3d& target, double flight_time, double drag) {
    const int steps = std::max(1, static_cast<int>(std::lround(flight_time / kFlightStep)));
    const double T = steps * kFlightStep;
    auto end_point = [&](const Eigen::Vector3d& v) {
        BallState s{from, v};
        for (int i = 0; i < steps; ++i) s = ball_step(s, kFlightStep, drag);
        return s.position;
    };
    Eigen::Vector3d v = (target - from) / T + Eigen::Vector3d(0.0, 0.0, 0.5 * kGravity * T);
    for (int iteration = 0; iteration < 20; ++iteration) {
        const Eigen::Vector3d miss = end_point(v) - target;
        if (miss.norm() < 1e-9) break;
        Eigen::Matrix3d J;
        for (int a = 0; a < 3; ++a) {
            Eigen::Vector3d dv = Eigen::Vector3d::Zero();
            dv[a] = 1e-6;
            J.col(a) = (end_point(v + dv) - end_point(v - dv)) / 2e-6;
        }
        v -= J.partialPivLu().solve(miss);
    }
    return v;
}

Launcher::Launcher(const CellConfig& cell, const LaunchDistribution& distribution, std::uint64_t seed,
                   LaunchFilter filter)
    : cell_(cell),
      distribution_(distribution),
      gen_(seed),
      drag_(drag_constant(cell.ball_radius, kBallMass)),
      filter_(std::move(filter)) {}

Throw Launcher::next() {
    const LaunchDistribution& d = distribution_;
    const AxisBox& object = cell_.protected_object;
    for (int draw = 1; draw <= 10000; ++draw) {
        Throw t;
        t.distance = uniform(d.distance_min, d.distance_max);
        const double azimuth = uniform(d.azimuth_min, d.azimuth_max);
        const double height = uniform(d.height_min, d.height_max);
        t.flight_time =
            static_cast<double>(std::lround(uniform(d.flight_time_min, d.flight_time_max) / kFlightStep)) * kFlightStep;
        for (int a = 0; a < 3; ++a) t.target[a] = object.center[a] + uniform(-object.half[a], object.half[a]);
        t.launch.position = Eigen::Vector3d(cell_.domes.center.x() + t.distance * std::cos(azimuth),
                                            cell_.domes.center.y() + t.distance * std::sin(azimuth), height);
        t.launch.velocity = aim(t.launch.position, t.target, t.flight_time, drag_);
        const int steps = static_cast<int>(std::lround(t.flight_time / kFlightStep));
        const std::vector<BallState> flight = ball_flight(t.launch, kFlightStep, steps, drag_);
        t.crossing = dome_crossing(flight, kFlightStep, cell_);
        if (!t.crossing.crosses_both) continue;
        if (filter_ && !filter_(t, flight)) {
            ++filtered_;
            continue;
        }
        t.index = index_++;
        t.draws = draw;
        return t;
    }
    throw std::runtime_error("launcher: 10000 draws without a throw crossing both domes; check the distribution");
}

}  // namespace parry::sim
