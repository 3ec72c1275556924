#include "table/sample_throws.hpp"

#include <cmath>
#include <random>

namespace parry {

std::vector<SampleThrow> sample_throws(const DomeGrid& inner, const ThrowDistribution& d, int count,
                                       std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    std::vector<SampleThrow> throws;
    throws.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
        SampleThrow t;
        t.distance = uniform(d.min_distance, d.max_distance);
        const double azimuth = uniform(-d.max_azimuth, d.max_azimuth);
        t.path.p0 =
            Eigen::Vector3d(inner.center.x() + t.distance * std::cos(azimuth),
                            inner.center.y() + t.distance * std::sin(azimuth), uniform(d.min_height, d.max_height));
        const Eigen::Vector3d aim =
            inner.center + Eigen::Vector3d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)).cwiseProduct(inner.half);
        const Eigen::Vector3d span = aim - t.path.p0;
        const double flight = span.head<2>().norm() / uniform(d.min_speed, d.max_speed);
        t.path.v0 = (span - 0.5 * t.path.gravity * flight * flight) / flight;
        throws.push_back(t);
    }
    return throws;
}

}  // namespace parry
