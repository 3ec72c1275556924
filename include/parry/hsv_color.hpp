#pragma once
// The ball's colour on OpenCV's HSV scales (H 0..180, S and V 0..255), as [camera] hsv_lower and
// hsv_upper give it: the cell loader checks ball_rgb against the band, parry-calib hsv draws it.

namespace parry {

// RGB 0..255 to HSV on OpenCV's 8-bit scales (H 0..180, S and V 0..255), as cv::cvtColor does.
void rgb_to_opencv_hsv(const double (&rgb)[3], double (&hsv)[3]);

// Inside [lower, upper] per channel; a hue band with lower > upper wraps through 180 = 0.
[[nodiscard]] bool hsv_in_band(const double (&hsv)[3], const double (&lower)[3], const double (&upper)[3]);

}  // namespace parry
