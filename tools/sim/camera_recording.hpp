#pragma once
// Writes a recording in include/parry/camera_frame.hpp's file layout (header, then one record
// per frame); parryd's ReplaySource plays it back.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "parry/camera_frame.hpp"

namespace parry::sim {

class CameraRecordingWriter {
public:
    // `width` is the whole side-by-side image. nullptr with `error` set on failure.
    static std::unique_ptr<CameraRecordingWriter> create(const std::string& path, int width, int height,
                                                         PixelFormat format, double fps, double exposure,
                                                         std::string& error);
    ~CameraRecordingWriter();
    CameraRecordingWriter(const CameraRecordingWriter&) = delete;
    CameraRecordingWriter& operator=(const CameraRecordingWriter&) = delete;

    // False with `error` set when the frame has the wrong size or the write fails.
    bool write(const std::uint8_t* pixels, std::size_t bytes, std::uint64_t sequence, double capture_time,
               std::string& error);
    // Flushes and closes; false with `error` set if that fails.
    bool finish(std::string& error);

private:
    CameraRecordingWriter() = default;

    std::string path_;
    std::FILE* file_ = nullptr;
    std::size_t frame_bytes_ = 0;
};

}  // namespace parry::sim
