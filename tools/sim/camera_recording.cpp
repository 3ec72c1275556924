#include "sim/camera_recording.hpp"

#include <cerrno>
#include <cstring>

namespace parry::sim {

std::unique_ptr<CameraRecordingWriter> CameraRecordingWriter::create(const std::string& path, int width, int height,
                                                                     PixelFormat format, double fps, double exposure,
                                                                     std::string& error) {
    std::unique_ptr<CameraRecordingWriter> w(new CameraRecordingWriter());
    w->path_ = path;
    w->file_ = std::fopen(path.c_str(), "wb");
    if (w->file_ == nullptr) {
        error = path + ": cannot create: " + std::strerror(errno);
        return nullptr;
    }
    const auto stride = static_cast<std::uint32_t>(width * bytes_per_pixel(format));
    const RecordingHeader header = recording_header(format, static_cast<std::uint32_t>(width),
                                                    static_cast<std::uint32_t>(height), stride, fps, exposure);
    w->frame_bytes_ = static_cast<std::size_t>(header.stride) * header.height;
    if (std::fwrite(&header, sizeof header, 1, w->file_) != 1) {
        error = path + ": cannot write: " + std::strerror(errno);
        return nullptr;
    }
    return w;
}

CameraRecordingWriter::~CameraRecordingWriter() {
    if (file_ != nullptr) std::fclose(file_);
}

bool CameraRecordingWriter::write(const std::uint8_t* pixels, std::size_t bytes, std::uint64_t sequence,
                                  double capture_time, std::string& error) {
    if (bytes != frame_bytes_) {
        error = path_ + ": a frame of " + std::to_string(bytes) + " bytes, the recording's are " +
                std::to_string(frame_bytes_);
        return false;
    }
    const RecordingFrame record{kRecordingFrameMagic, static_cast<std::uint32_t>(bytes), sequence, capture_time};
    if (std::fwrite(&record, sizeof record, 1, file_) != 1 || std::fwrite(pixels, 1, bytes, file_) != bytes) {
        error = path_ + ": cannot write: " + std::strerror(errno);
        return false;
    }
    return true;
}

bool CameraRecordingWriter::finish(std::string& error) {
    const bool ok = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok) error = path_ + ": cannot close: " + std::strerror(errno);
    return ok;
}

}  // namespace parry::sim
