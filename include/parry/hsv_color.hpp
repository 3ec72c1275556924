#pragma once
// The ball's colour on OpenCV's HSV scales (H 0..180, S and V 0..255), as [camera] hsv_lower and
// hsv_upper give it: the cell loader checks ball_rgb against the band, parry-calib hsv draws it.

namespace parry {

// RGB 0..255 to HSV on OpenCV's 8-bit scales (H 0..180, S and V 0..255), as cv::cvtColor does.
inline void rgb_to_opencv_hsv(const double (&rgb)[3], double (&hsv)[3]) {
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

// Inside [lower, upper] per channel; a hue band with lower > upper wraps through 180 = 0.
[[nodiscard]] inline bool hsv_in_band(const double (&hsv)[3], const double (&lower)[3], const double (&upper)[3]) {
    const bool hue =
        lower[0] <= upper[0] ? (hsv[0] >= lower[0] && hsv[0] <= upper[0]) : (hsv[0] >= lower[0] || hsv[0] <= upper[0]);
    return hue && hsv[1] >= lower[1] && hsv[1] <= upper[1] && hsv[2] >= lower[2] && hsv[2] <= upper[2];
}

}  // namespace parry
