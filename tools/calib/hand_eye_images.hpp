#pragma once
// The hand-eye samples of a folder of board images and their robot poses (flange_pose.hpp): each
// image read (8-bit grey or colour, PNG or any format OpenCV reads), the board found and its pose
// solved (board_detection.hpp); an image whose board is not found, or whose corners reproject
// worse than kMaxReprojectionRms, is kept with the reason and gives no sample.
#include <string>
#include <vector>

#include "calib/board_detection.hpp"
#include "calib/flange_pose.hpp"
#include "calib/hand_eye.hpp"

namespace parry::calib {

inline constexpr double kMaxReprojectionRms = 1.0;  // px: corners that fit no flat board of the spec

struct ImageSample {
    FlangePose pose;
    BoardView view;
    bool usable = false;
    std::string reason;    // when not usable
    HandEyeSample sample;  // when usable
};

// False with `error` for a poses file that cannot be read or parsed, or that lists no image.
// A single unreadable image is not an error: its ImageSample says why.
[[nodiscard]] bool read_image_samples(const std::string& images_dir, const std::string& poses_path,
                                      const BoardSpec& board, const CameraIntrinsics& eye,
                                      std::vector<ImageSample>& out, std::string& error);

}  // namespace parry::calib
