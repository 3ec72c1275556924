#pragma once
// The boxes a user draws by hand around the ball in a recorded frame, one per eye, as
// `parry-calib hsv --roi` takes them: the bounding box, in whole pixels, of the ball's disc swept
// over the exposure (what the blurred ball covers), in each eye's own image.
#include <array>
#include <optional>

#include "sim/stereo_camera.hpp"

namespace parry::sim {

struct EyeBox {
    int x = 0, y = 0;  // px, the top-left pixel
    int w = 0, h = 0;  // px
};

// nullopt when the whole ball is not inside both eyes at `capture_time` (a box a user could not
// draw whole).
[[nodiscard]] std::optional<std::array<EyeBox, 2>> ball_boxes(const StereoCamera& camera, const BallPath& ball,
                                                              double capture_time, double ball_radius);

}  // namespace parry::sim
