#include "camera/v4l2_source.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "camera/v4l2_controls.hpp"

namespace parry::camera {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
    int r = 0;
    do {
        r = ::ioctl(fd, request, arg);
    } while (r == -1 && errno == EINTR);
    return r;
}

}  // namespace

CameraStatus V4l2Source::device_error(const char* call) {
    ErrorText e;
    e.set("camera %s: %s failed: %s", device_, call, std::strerror(errno));
    close();
    return fail(CameraStatus::kDeviceError, e);
}

void V4l2Source::warn(const char* format, ...) {
    const std::size_t used = std::strlen(warnings_);
    if (used + 3 >= sizeof warnings_) return;
    if (used > 0) std::snprintf(warnings_ + used, sizeof warnings_ - used, "; ");
    const std::size_t at = std::strlen(warnings_);
    va_list args;
    va_start(args, format);
    std::vsnprintf(warnings_ + at, sizeof warnings_ - at, format, args);
    va_end(args);
}

void V4l2Source::set_control(unsigned id, const char* name, double wanted, const char* key) {
    v4l2_queryctrl query{};
    query.id = id;
    if (xioctl(fd_, VIDIOC_QUERYCTRL, &query) != 0 || (query.flags & V4L2_CTRL_FLAG_DISABLED) != 0) {
        warn("camera %s has no control %s: [camera] %s not applied", device_, name, key);
        return;
    }
    bool clamped = false;
    const long value = control_value(wanted, {query.minimum, query.maximum, query.step}, clamped);
    if (clamped) {
        warn("camera %s: [camera] %s gives %s %.0f, outside the device's %d..%d: set to %ld", device_, key, name,
             wanted, query.minimum, query.maximum, value);
    }
    v4l2_control control{};
    control.id = id;
    control.value = static_cast<std::int32_t>(value);
    if (xioctl(fd_, VIDIOC_S_CTRL, &control) != 0) {
        warn("camera %s: setting %s to %ld failed: %s", device_, name, value, std::strerror(errno));
    }
}

CameraStatus V4l2Source::open(const CameraConfig& config) {
    close();
    warnings_[0] = '\0';
    std::snprintf(device_, sizeof device_, "%s", config.device);
    latency_ = config.capture_latency;
    fd_ = ::open(device_, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        ErrorText e;
        e.set("camera %s: cannot open the V4L2 device: %s (is the camera plugged in? [camera] device)", device_,
              std::strerror(errno));
        return fail(CameraStatus::kDeviceError, e);
    }
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) return device_error("VIDIOC_QUERYCAP (not a V4L2 device?)");
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
    if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0 || (caps & V4L2_CAP_STREAMING) == 0) {
        ErrorText e;
        e.set("camera %s (%s): not a streaming video capture device", device_, reinterpret_cast<const char*>(cap.card));
        close();
        return fail(CameraStatus::kDeviceError, e);
    }
    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    format.fmt.pix.width = static_cast<std::uint32_t>(2 * config.width);
    format.fmt.pix.height = static_cast<std::uint32_t>(config.height);
    format.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
    format.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &format) != 0) return device_error("VIDIOC_S_FMT");
    if (format.fmt.pix.width != static_cast<std::uint32_t>(2 * config.width) ||
        format.fmt.pix.height != static_cast<std::uint32_t>(config.height) ||
        format.fmt.pix.pixelformat != V4L2_PIX_FMT_YUYV) {
        ErrorText e;
        e.set("camera %s: asked for %dx%d YUYV (2 x [camera] width x height), the device offers %ux%u %.4s", device_,
              2 * config.width, config.height, format.fmt.pix.width, format.fmt.pix.height,
              reinterpret_cast<const char*>(&format.fmt.pix.pixelformat));
        close();
        return fail(CameraStatus::kFormatError, e);
    }
    width_ = static_cast<int>(format.fmt.pix.width);
    height_ = static_cast<int>(format.fmt.pix.height);
    stride_ = static_cast<int>(format.fmt.pix.bytesperline);
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(config.fps * 1000.0 + 0.5);
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) != 0) return device_error("VIDIOC_S_PARM");
    const v4l2_fract got = parm.parm.capture.timeperframe;
    if (got.numerator == 0 || got.denominator * 1.0 / got.numerator < 0.99 * config.fps) {
        ErrorText e;
        e.set("camera %s: asked for %g fps, the device runs at %u/%u", device_, config.fps, got.denominator,
              got.numerator);
        close();
        return fail(CameraStatus::kFormatError, e);
    }
    // Manual exposure first: with the automatic one on, the device ignores an absolute time.
    v4l2_control manual{};
    manual.id = V4L2_CID_EXPOSURE_AUTO;
    manual.value = V4L2_EXPOSURE_MANUAL;
    if (xioctl(fd_, VIDIOC_S_CTRL, &manual) != 0) {
        warn("camera %s: exposure_auto cannot be set to manual (%s): the exposure may stay automatic", device_,
             std::strerror(errno));
    }
    set_control(V4L2_CID_EXPOSURE_ABSOLUTE, "exposure_time_absolute", config.exposure / kExposureUnit, "exposure");
    if (config.gain >= 0.0) set_control(V4L2_CID_GAIN, "gain", config.gain, "gain");
    v4l2_requestbuffers request{};
    request.count = kBufferCount;
    request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    request.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &request) != 0) return device_error("VIDIOC_REQBUFS");
    if (request.count < 2) {
        errno = ENOMEM;
        return device_error("VIDIOC_REQBUFS (fewer than 2 buffers)");
    }
    buffer_count_ = static_cast<int>(request.count < kBufferCount ? request.count : kBufferCount);
    for (int i = 0; i < buffer_count_; ++i) {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = static_cast<std::uint32_t>(i);
        if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) return device_error("VIDIOC_QUERYBUF");
        void* start = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
        if (start == MAP_FAILED) return device_error("mmap");
        buffers_[i] = {start, b.length};
        if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) return device_error("VIDIOC_QBUF");
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0) return device_error("VIDIOC_STREAMON");
    streaming_ = true;
    return CameraStatus::kOk;
}

void V4l2Source::requeue() {
    if (held_ < 0 || fd_ < 0) return;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<std::uint32_t>(held_);
    held_ = -1;
    (void)xioctl(fd_, VIDIOC_QBUF, &b);  // a failure shows as the next DQBUF's error
}

CameraStatus V4l2Source::next(StereoFrameView& frame, double timeout) {
    if (!streaming_) {
        ErrorText e;
        e.set("camera %s: next() before a successful open()", device_);
        return fail(CameraStatus::kNotOpen, e);
    }
    requeue();
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(timeout * 1000.0));
    if (r == 0) return CameraStatus::kTimeout;
    if (r < 0) return errno == EINTR ? CameraStatus::kTimeout : device_error("poll");
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
        if (errno == EAGAIN) return CameraStatus::kTimeout;
        return device_error("VIDIOC_DQBUF");
    }
    held_ = static_cast<int>(b.index);
    if (b.bytesused < static_cast<std::uint32_t>(stride_ * height_)) {
        ErrorText e;
        e.set("camera %s: a frame of %u bytes, expected %d", device_, b.bytesused, stride_ * height_);
        return fail(CameraStatus::kFormatError, e);
    }
    frame.data = static_cast<const std::uint8_t*>(buffers_[held_].start);
    frame.width = width_;
    frame.height = height_;
    frame.stride = stride_;
    frame.format = PixelFormat::kYuyv;
    double stamp = static_cast<double>(b.timestamp.tv_sec) + 1e-6 * static_cast<double>(b.timestamp.tv_usec);
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
        // Not the monotonic clock (an old or odd driver): the dequeue time is the best we have.
        timespec now{};
        clock_gettime(CLOCK_MONOTONIC, &now);
        stamp = static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
    }
    frame.capture_time = stamp - latency_;
    frame.sequence = b.sequence;
    return CameraStatus::kOk;
}

void V4l2Source::done(const StereoFrameView&) { requeue(); }

void V4l2Source::close() {
    if (fd_ >= 0 && streaming_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        (void)xioctl(fd_, VIDIOC_STREAMOFF, &type);
    }
    streaming_ = false;
    held_ = -1;
    for (int i = 0; i < buffer_count_; ++i) {
        if (buffers_[i].start != nullptr) ::munmap(buffers_[i].start, buffers_[i].length);
        buffers_[i] = {};
    }
    buffer_count_ = 0;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
}

}  // namespace parry::camera
