#pragma once
// Reads a whole camera recording (include/parry/camera_frame.hpp's file layout, what `parry-sim
// camera --record` writes and `[camera] source = "replay"` plays) into BGR images, both eyes
// side by side. YUYV recordings (a real camera's) are converted with OpenCV (BT.601).
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace parry::calib {

struct RecordedFrame {
    std::uint64_t sequence = 0;
    double capture_time = 0.0;  // s
    double exposure = 0.0;      // s, the recording header's
    cv::Mat bgr;                // CV_8UC3, the whole side-by-side image
};

// False with `error` naming the file and what is wrong (not a recording, another version, an
// unknown pixel format, a frame cut short or with a bad marker: which one).
[[nodiscard]] bool read_recording(const std::string& path, std::vector<RecordedFrame>& out, std::string& error);

}  // namespace parry::calib
