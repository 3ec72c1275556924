#pragma once
// Plays a recording (camera_frame.hpp's file layout, written by `parry-sim camera --record`)
// at its recorded timestamps: frame k is handed out (t_k - t_0) after the first one, on
// CLOCK_MONOTONIC. With paced = false it hands frames out as fast as they are asked for.
// The frames keep their recorded capture_time. One frame buffer is allocated by open().
#include <cstdint>
#include <cstdio>
#include <memory>

#include "camera/camera_source.hpp"

namespace parry::camera {

class ReplaySource final : public CameraSource {
public:
    ReplaySource() = default;
    ~ReplaySource() override { close(); }
    ReplaySource(const ReplaySource&) = delete;
    ReplaySource& operator=(const ReplaySource&) = delete;

    [[nodiscard]] CameraStatus open(const char* path, bool paced);
    [[nodiscard]] CameraStatus next(StereoFrameView& frame, double timeout) override;
    void done(const StereoFrameView&) override {}
    [[nodiscard]] bool intact(const StereoFrameView&) const override { return true; }
    void close() override;

    [[nodiscard]] const RecordingHeader& header() const { return header_; }

private:
    CameraStatus file_error(CameraStatus status, const char* what);

    char path_[256] = {};
    std::FILE* file_ = nullptr;
    RecordingHeader header_{};
    std::unique_ptr<std::uint8_t[]> pixels_;
    std::uint32_t frame_bytes_ = 0;
    bool paced_ = true;
    bool started_ = false;
    double first_capture_ = 0.0;
    double first_wall_ = 0.0;  // CLOCK_MONOTONIC when the first frame was handed out
    std::uint64_t frames_read_ = 0;
};

}  // namespace parry::camera
