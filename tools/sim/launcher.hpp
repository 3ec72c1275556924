#pragma once
// The projectile launcher of the simulated cell: seeded throws from configurable distributions,
// each aimed (under drag, ball_flight.hpp) at a point of the protected object and kept only if
// its path crosses both domes through cut faces: it enters D_o through a cut outer face and then
// D_i through a cut inner face (ball centre; the domes of [domes] in the cell, dome.hpp).
//
// The paper's two protocols (MISSION.md):
//   sim       launch 6-12 m from the domes' centre (horizontal), from the front and the sides,
//             flight 0.6-1.2 s to the target;
//   hardware  launch 6-8 m, from the front, about 350 ms from first sight (the launch) to impact:
//             flight 0.30-0.40 s.
// Same seed, same distribution, same cell: the same throws, in the same order.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cell/cell_setup.hpp"
#include "sim/ball_flight.hpp"

namespace parry::sim {

enum class Protocol : std::uint8_t { kSim = 0, kHardware = 1 };
[[nodiscard]] const char* protocol_name(Protocol protocol);

struct LaunchDistribution {                               // every range uniform, [min, max]
    double distance_min = 6.0, distance_max = 12.0;       // m, horizontal, from the domes' centre
    double azimuth_min = -1.31, azimuth_max = 1.31;       // rad about world z, 0 = from +x
    double height_min = 0.3, height_max = 2.0;            // m above the floor
    double flight_time_min = 0.6, flight_time_max = 1.2;  // s, launch to target
};
[[nodiscard]] LaunchDistribution protocol_distribution(Protocol protocol);

// Where a sampled flight first enters each dome.
struct DomeCrossing {
    bool crosses_both = false;  // enters D_o, then D_i, both through cut faces, starting outside D_o
    int outer_face = -1;
    int inner_face = -1;
    double outer_time = 0.0;  // s after the first sample (sample resolution)
    double inner_time = 0.0;
};
[[nodiscard]] DomeCrossing dome_crossing(const std::vector<BallState>& flight, double dt, const CellConfig& cell);

struct Throw {
    int index = 0;
    BallState launch;  // world, at the throw's time 0
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    double flight_time = 0.0;  // s, launch to target
    double distance = 0.0;     // m, horizontal launch distance from the domes' centre
    DomeCrossing crossing;
    int draws = 0;              // samples drawn until this one crossed both domes (and passed the filter)
    double first_sight = -1.0;  // s after launch the camera first sees the whole ball; -1: never or no camera
};

// Annotates a throw that crosses both domes (its flight sampled every kFlightStep from launch to
// target) and says whether to keep it; a rejected one is drawn again.
using LaunchFilter = std::function<bool(Throw& shot, const std::vector<BallState>& flight)>;

inline constexpr double kFlightStep = 0.001;  // s, the ball's integration step (= physics step)

// The launch velocity that brings a drag flight from `from` to `target` in `flight_time`
// (rounded to whole kFlightStep steps): Newton on the end point, from the drag-free solution.
[[nodiscard]] Eigen::Vector3d aim(const Eigen::Vector3d& from, const Eigen::Vector3d& target, double flight_time,
                                  double drag);

class Launcher {
public:
    Launcher(const CellConfig& cell, const LaunchDistribution& distribution, std::uint64_t seed,
             LaunchFilter filter = {});
    // The next throw. Throws std::runtime_error if 10000 draws in a row miss a dome crossing (the
    // distribution cannot reach the domes).
    [[nodiscard]] Throw next();
    [[nodiscard]] double drag() const { return drag_; }
    // Throws that crossed both domes but the filter rejected, so far.
    [[nodiscard]] int filtered() const { return filtered_; }

private:
    double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
    const CellConfig& cell_;
    LaunchDistribution distribution_;
    std::mt19937_64 gen_;
    double drag_;
    LaunchFilter filter_;
    int index_ = 0;
    int filtered_ = 0;
};

}  // namespace parry::sim
