#pragma once
// A UVC stereo camera through V4L2 (a ZED 2i without its SDK): YUYV, both eyes side by side
// (2x672x376 at 100 fps, 2x1280x720 at 60 fps, ...), mmap streaming buffers. The frame's
// capture_time is the driver's CLOCK_MONOTONIC buffer timestamp minus [camera]
// capture_latency, i.e. the middle of the exposure (a driver without monotonic buffer
// timestamps gets the dequeue time instead). The exposure ([camera] exposure, manual) and the
// gain ([camera] gain, when given) are set as UVC controls; a control the device lacks, refuses
// or cannot take the value of is a warning (warnings()), not a failure.
#include <cstddef>

#include "camera/camera_source.hpp"
#include "parry/cell_config.hpp"

namespace parry::camera {

class V4l2Source final : public CameraSource {
public:
    static constexpr int kBufferCount = 4;

    V4l2Source() = default;
    ~V4l2Source() override { close(); }
    V4l2Source(const V4l2Source&) = delete;
    V4l2Source& operator=(const V4l2Source&) = delete;

    // Opens config.device and sets 2*width x height YUYV at config.fps; fails unless the device
    // takes exactly that. Then the controls; what did not go as asked is in warnings().
    [[nodiscard]] CameraStatus open(const CameraConfig& config);
    [[nodiscard]] const char* warnings() const { return warnings_; }
    [[nodiscard]] CameraStatus next(StereoFrameView& frame, double timeout) override;
    void done(const StereoFrameView& frame) override;
    [[nodiscard]] bool intact(const StereoFrameView&) const override { return true; }
    void close() override;

private:
    CameraStatus device_error(const char* call);
    void set_control(unsigned id, const char* name, double wanted, const char* key);
    void warn(const char* format, ...) __attribute__((format(printf, 2, 3)));
    void requeue();

    struct Buffer {
        void* start = nullptr;
        std::size_t length = 0;
    };
    char device_[256] = {};
    int fd_ = -1;
    Buffer buffers_[kBufferCount];
    int buffer_count_ = 0;
    int held_ = -1;  // the dequeued buffer lent to the caller
    bool streaming_ = false;
    int width_ = 0;
    int height_ = 0;
    int stride_ = 0;
    double latency_ = 0.0;
    char warnings_[512] = {};
};

}  // namespace parry::camera
