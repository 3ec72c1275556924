#include "calib/recording_reader.hpp"

#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "parry/camera_frame.hpp"

namespace parry::calib {

bool read_recording(const std::string& path, std::vector<RecordedFrame>& out, std::string& error) {
    out.clear();
    const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
    if (!file) {
        error = path + ": cannot open: " + std::strerror(errno);
        return false;
    }
    RecordingHeader header{};
    if (std::fread(&header, sizeof header, 1, file.get()) != 1 ||
        std::memcmp(header.magic, kRecordingMagic, sizeof header.magic) != 0) {
        error = path + ": not a parry camera recording (no PARRYREC header)";
        return false;
    }
    if (header.version != kRecordingVersion) {
        error = path + ": recording version " + std::to_string(header.version) + ", this tool reads version " +
                std::to_string(kRecordingVersion);
        return false;
    }
    if (!known_pixel_format(header.format) || header.width == 0 || header.height == 0 || header.width > 8192 ||
        header.height > 8192 || header.width % 2 != 0) {
        error = path + ": header: unknown pixel format or implausible size " + std::to_string(header.width) + "x" +
                std::to_string(header.height);
        return false;
    }
    const auto format = static_cast<PixelFormat>(header.format);
    const std::size_t row = static_cast<std::size_t>(header.width) * bytes_per_pixel(format);
    if (header.stride < row) {
        error = path + ": header: stride " + std::to_string(header.stride) + " below the row's " + std::to_string(row) +
                " bytes";
        return false;
    }
    const std::size_t frame_bytes = static_cast<std::size_t>(header.stride) * header.height;
    std::vector<std::uint8_t> pixels(frame_bytes);
    for (std::size_t index = 1;; ++index) {
        RecordingFrame record{};
        const std::size_t got = std::fread(&record, 1, sizeof record, file.get());
        if (got == 0) break;
        const std::string where = path + ": frame " + std::to_string(index) + ": ";
        if (got != sizeof record || record.magic != kRecordingFrameMagic || record.bytes != frame_bytes) {
            error = where + "corrupt frame record (cut short, or a bad marker or size)";
            return false;
        }
        if (std::fread(pixels.data(), 1, frame_bytes, file.get()) != frame_bytes) {
            error = where + "cut short inside its pixels";
            return false;
        }
        const int type = format == PixelFormat::kYuyv ? CV_8UC2 : CV_8UC3;
        const cv::Mat raw(static_cast<int>(header.height), static_cast<int>(header.width), type, pixels.data(),
                          header.stride);
        RecordedFrame frame;
        frame.sequence = record.sequence;
        frame.capture_time = record.capture_time;
        frame.exposure = header.exposure;
        if (format == PixelFormat::kYuyv)
            cv::cvtColor(raw, frame.bgr, cv::COLOR_YUV2BGR_YUYV);
        else
            frame.bgr = raw.clone();
        out.push_back(std::move(frame));
    }
    if (out.empty()) {
        error = path + ": no frames";
        return false;
    }
    return true;
}

}  // namespace parry::calib
