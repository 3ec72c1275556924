// The ball's colour band, include/parry/hsv_color.hpp.
#include "parry/hsv_color.hpp"

namespace parry {

void rgb_to_opencv_hsv(const double (&rgb)[3], double (&hsv)[3]) {
    const double r = rgb[0], g = rgb[1], b = rgb[2];
    const double v = r > g ? (r > b ? r : b) : (g > b ? g : b);
    const double m = r < g ? (r < b ? r : b) : (g < b ? g : b);
    const double delta = v - m;
    double h = 0.0;
    if (delta > 0.0) {
        if (v == r)
            h = 60.0 * (g - b) / delta;
        else if (v == g)
            h = 120.0 + 60.0 * (b - r) / delta;
        else
            h = 240.0 + 60.0 * (r - g) / delta;
        if (h < 0.0) h += 360.0;
    }
    hsv[0] = h / 2.0;
    hsv[1] = v > 0.0 ? 255.0 * delta / v : 0.0;
    hsv[2] = v;
}

bool hsv_in_band(const double (&hsv)[3], const double (&lower)[3], const double (&upper)[3]) {
    const bool hue =
        lower[0] <= upper[0] ? (hsv[0] >= lower[0] && hsv[0] <= upper[0]) : (hsv[0] >= lower[0] || hsv[0] <= upper[0]);
    return hue && hsv[1] >= lower[1] && hsv[1] <= upper[1] && hsv[2] >= lower[2] && hsv[2] <= upper[2];
}

}  // namespace parry
