#pragma once
// The value a V4L2 integer control is set to for a [camera] key: the nearest value the device
// takes (its minimum plus a whole number of steps, within its range), and whether the key was
// outside the range (then the caller warns). Firmware-grade, no I/O: V4l2Source does the ioctls.
#include <cmath>

namespace parry::camera {

struct ControlRange {
    long minimum = 0;
    long maximum = 0;
    long step = 1;
};

[[nodiscard]] inline long control_value(double wanted, const ControlRange& range, bool& clamped) {
    const double lo = static_cast<double>(range.minimum), hi = static_cast<double>(range.maximum);
    clamped = !(wanted >= lo && wanted <= hi);
    const double inside = wanted < lo || !(wanted == wanted) ? lo : (wanted > hi ? hi : wanted);
    const long step = range.step > 0 ? range.step : 1;
    long value = range.minimum + std::lround((inside - lo) / static_cast<double>(step)) * step;
    while (value > range.maximum) value -= step;
    return value < range.minimum ? range.minimum : value;
}

// V4L2_CID_EXPOSURE_ABSOLUTE counts 100 us.
inline constexpr double kExposureUnit = 100e-6;  // s

}  // namespace parry::camera
