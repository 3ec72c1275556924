#pragma once
// Seeded sample projectiles for demos and benchmarks: launched from a band of distances in front
// of the cell and aimed at a random point of the inner dome, like a person throwing at the robot.
#include <cstdint>
#include <vector>

#include "parry/dome.hpp"

namespace parry {

struct ThrowDistribution {
    double min_distance = 6.0, max_distance = 8.0;  // m, horizontal, from the dome centre
    double max_azimuth = 0.5;                       // rad, either side of +x
    double min_height = 0.8, max_height = 1.8;      // m, launch height above the floor
    double min_speed = 15.0, max_speed = 25.0;      // m/s, mean horizontal speed to the aim point
};

struct SampleThrow {
    BallisticPath path;  // world
    double distance = 0.0;
};

[[nodiscard]] std::vector<SampleThrow> sample_throws(const DomeGrid& inner, const ThrowDistribution& distribution,
                                                     int count, std::uint64_t seed);

}  // namespace parry
