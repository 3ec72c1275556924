#include "camera/replay_source.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <new>

#include "parry/monotonic_clock.hpp"

namespace parry::camera {
namespace {

void sleep_until(double when) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(std::floor(when));
    ts.tv_nsec = static_cast<long>((when - std::floor(when)) * 1e9);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
}

// A frame larger than this is no camera's (2 x 2208 x 1242 BGR is 16.5 MB).
constexpr std::uint64_t kMaxFrameBytes = 64ull * 1024 * 1024;

}  // namespace

CameraStatus ReplaySource::file_error(CameraStatus status, const char* what) {
    ErrorText e;
    e.set("recording %s: %s", path_, what);
    return fail(status, e);
}

CameraStatus ReplaySource::open(const char* path, bool paced) {
    close();
    std::snprintf(path_, sizeof path_, "%s", path);
    paced_ = paced;
    file_ = std::fopen(path, "rb");
    if (file_ == nullptr) {
        ErrorText e;
        e.set("recording %s: cannot open: %s", path_, std::strerror(errno));
        return fail(CameraStatus::kFileError, e);
    }
    if (std::fread(&header_, sizeof header_, 1, file_) != 1) {
        close();
        return file_error(CameraStatus::kCorrupt, "shorter than its 48-byte header: not a parry recording");
    }
    if (std::memcmp(header_.magic, kRecordingMagic, sizeof kRecordingMagic) != 0) {
        close();
        return file_error(CameraStatus::kCorrupt, "does not start with PARRYREC: not a parry recording");
    }
    if (header_.version != kRecordingVersion) {
        ErrorText e;
        e.set("recording %s: version %u, this firmware reads version %u", path_, header_.version, kRecordingVersion);
        close();
        return fail(CameraStatus::kCorrupt, e);
    }
    const std::uint64_t bytes = static_cast<std::uint64_t>(header_.stride) * header_.height;
    if (!known_pixel_format(header_.format) || header_.width == 0 || header_.width % 2 != 0 || header_.height == 0 ||
        header_.stride < header_.width * static_cast<std::uint32_t>(bytes_per_pixel(PixelFormat(header_.format))) ||
        bytes > kMaxFrameBytes) {
        ErrorText e;
        e.set("recording %s: header says format %u, %ux%u, stride %u: not a valid stereo image", path_, header_.format,
              header_.width, header_.height, header_.stride);
        close();
        return fail(CameraStatus::kCorrupt, e);
    }
    frame_bytes_ = static_cast<std::uint32_t>(bytes);
    pixels_.reset(new (std::nothrow) std::uint8_t[frame_bytes_]);
    if (!pixels_) {
        close();
        return file_error(CameraStatus::kFileError, "no memory for one frame");
    }
    return CameraStatus::kOk;
}

CameraStatus ReplaySource::next(StereoFrameView& frame, double) {
    if (file_ == nullptr) return file_error(CameraStatus::kNotOpen, "next() before a successful open()");
    RecordingFrame record{};
    const std::size_t got = std::fread(&record, 1, sizeof record, file_);
    if (got == 0 && std::feof(file_) != 0) return CameraStatus::kEndOfStream;
    ErrorText e;
    if (got != sizeof record) {
        e.set("recording %s: frame %llu is cut short in its record header", path_,
              static_cast<unsigned long long>(frames_read_));
        return fail(CameraStatus::kCorrupt, e);
    }
    if (record.magic != kRecordingFrameMagic || record.bytes != frame_bytes_ || !std::isfinite(record.capture_time)) {
        e.set("recording %s: frame %llu has a damaged record (magic %08x, %u bytes, expected %u)", path_,
              static_cast<unsigned long long>(frames_read_), record.magic, record.bytes, frame_bytes_);
        return fail(CameraStatus::kCorrupt, e);
    }
    if (std::fread(pixels_.get(), 1, frame_bytes_, file_) != frame_bytes_) {
        e.set("recording %s: frame %llu is cut short in its pixels", path_,
              static_cast<unsigned long long>(frames_read_));
        return fail(CameraStatus::kCorrupt, e);
    }
    ++frames_read_;
    if (paced_) {
        if (!started_) {
            started_ = true;
            first_capture_ = record.capture_time;
            first_wall_ = monotonic_now();
        } else {
            sleep_until(first_wall_ + (record.capture_time - first_capture_));
        }
    }
    frame.data = pixels_.get();
    frame.width = static_cast<int>(header_.width);
    frame.height = static_cast<int>(header_.height);
    frame.stride = static_cast<int>(header_.stride);
    frame.format = static_cast<PixelFormat>(header_.format);
    frame.capture_time = record.capture_time;
    frame.sequence = record.sequence;
    return CameraStatus::kOk;
}

void ReplaySource::close() {
    if (file_ != nullptr) std::fclose(file_);
    file_ = nullptr;
    started_ = false;
    frames_read_ = 0;
}

}  // namespace parry::camera
