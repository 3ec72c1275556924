// The camera frame layouts' checks of include/parry/camera_frame.hpp.
#include "parry/camera_frame.hpp"

#include <cmath>

namespace parry {

bool read_camera_shm_layout(const CameraShmHeader& h, std::uint64_t mapped_bytes, CameraShmLayout& layout) {
    layout.slot_count = h.slot_count;
    layout.slot_capacity = h.slot_capacity;
    layout.data_offset = h.data_offset;
    return h.magic == kCameraShmMagic && h.version == kCameraShmVersion && h.header_bytes == sizeof(CameraShmHeader) &&
           layout.slot_count >= 1 && layout.slot_count <= kCameraShmMaxSlots &&
           layout.data_offset >= sizeof(CameraShmHeader) && layout.data_offset <= mapped_bytes &&
           layout.slot_capacity <= (mapped_bytes - layout.data_offset) / layout.slot_count;
}

CameraShmFrameInfo read_camera_shm_frame(const CameraShmSlot& slot) {
    CameraShmFrameInfo f;
    f.capture_time = slot.capture_time;
    f.width = slot.width;
    f.height = slot.height;
    f.stride = slot.stride;
    f.format = slot.format;
    f.bytes = slot.bytes;
    return f;
}

bool camera_shm_frame_valid(const CameraShmFrameInfo& f, std::uint64_t slot_capacity) {
    constexpr std::uint32_t kMaxSide = 1u << 30;
    if (!known_pixel_format(f.format) || f.width == 0 || f.width % 2 != 0 || f.height == 0 || f.width > kMaxSide ||
        f.height > kMaxSide || f.stride > kMaxSide || !std::isfinite(f.capture_time)) {
        return false;
    }
    const auto row_bytes = static_cast<std::uint64_t>(f.width) *
                           static_cast<std::uint64_t>(bytes_per_pixel(static_cast<PixelFormat>(f.format)));
    return f.stride >= row_bytes && f.bytes >= static_cast<std::uint64_t>(f.stride) * f.height &&
           f.bytes <= slot_capacity;
}

RecordingHeader recording_header(PixelFormat format, std::uint32_t width, std::uint32_t height, std::uint32_t stride,
                                 double fps, double exposure) {
    RecordingHeader header{};
    for (std::size_t i = 0; i < sizeof header.magic; ++i) header.magic[i] = kRecordingMagic[i];
    header.version = kRecordingVersion;
    header.format = static_cast<std::uint32_t>(format);
    header.width = width;
    header.height = height;
    header.stride = stride;
    header.fps = fps;
    header.exposure = exposure;
    return header;
}

}  // namespace parry
