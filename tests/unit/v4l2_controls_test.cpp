// control_value against a brute-force oracle: over seeded random ranges, steps and wanted values,
// the value is on the device's grid (minimum + k * step, inside the range), the grid point nearest
// to the wanted value clamped into the range, and `clamped` says whether it had to be.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera/v4l2_controls.hpp"

namespace {

using parry::camera::control_value;
using parry::camera::ControlRange;

TEST(V4l2Controls, NearestGridValueInsideTheRange) {
    std::mt19937_64 rng(3);
    std::uniform_int_distribution<long> minimum(-50, 50), span(0, 400), step(1, 7);
    std::uniform_real_distribution<double> wanted(-200.0, 600.0);
    for (int i = 0; i < 20000; ++i) {
        ControlRange r;
        r.minimum = minimum(rng);
        r.step = step(rng);
        r.maximum = r.minimum + span(rng);
        const double w = wanted(rng);
        bool clamped = false;
        const long v = control_value(w, r, clamped);
        const double inside = std::fmin(std::fmax(w, static_cast<double>(r.minimum)), static_cast<double>(r.maximum));
        long best = r.minimum;
        for (long g = r.minimum; g <= r.maximum; g += r.step) {
            if (std::fabs(static_cast<double>(g) - inside) < std::fabs(static_cast<double>(best) - inside)) best = g;
        }
        ASSERT_GE(v, r.minimum);
        ASSERT_LE(v, r.maximum);
        ASSERT_EQ((v - r.minimum) % r.step, 0);
        ASSERT_LE(std::fabs(static_cast<double>(v) - inside), std::fabs(static_cast<double>(best) - inside) + 1e-9)
            << "wanted " << w << " range " << r.minimum << ".." << r.maximum << " step " << r.step;
        ASSERT_EQ(clamped, w < static_cast<double>(r.minimum) || w > static_cast<double>(r.maximum));
    }
}

TEST(V4l2Controls, ExposureInHundredMicroseconds) {
    bool clamped = true;
    // A UVC camera's usual exposure_time_absolute range, 3..2047 (0.3 ms .. 204.7 ms).
    EXPECT_EQ(control_value(0.002 / parry::camera::kExposureUnit, {3, 2047, 1}, clamped), 20);
    EXPECT_FALSE(clamped);
    EXPECT_EQ(control_value(0.0001 / parry::camera::kExposureUnit, {3, 2047, 1}, clamped), 3);
    EXPECT_TRUE(clamped);
    EXPECT_EQ(control_value(NAN, {3, 2047, 1}, clamped), 3);
    EXPECT_TRUE(clamped);
}

}  // namespace
