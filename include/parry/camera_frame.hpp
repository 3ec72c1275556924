#pragma once
// Stereo camera frames as parryd's camera sources hand them out, and the two byte layouts that
// carry them between processes: the shared memory the simulated cell writes (lock-step capable)
// and the recording file `parry-sim camera --record` and `parryd --record-frames` write and the
// replay source reads.
//
// A stereo frame is ONE image with both eyes side by side (left eye in columns 0..W/2-1), the
// way a ZED 2i appears as a UVC camera. Pixels are YUYV (4 bytes per 2 pixels, from V4L2) or
// BGR24 (3 bytes per pixel, from the simulator). capture_time is the middle of the exposure, in
// seconds of CLOCK_MONOTONIC (V4L2) or of the simulator's clock (shm, replay of a simulation).
//
// Everything here is firmware-grade (no exceptions, no RTTI, no heap) and little-endian.
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace parry {

enum class PixelFormat : std::uint32_t {
    kYuyv = 1,   // Y0 U Y1 V per pixel pair (V4L2_PIX_FMT_YUYV), BT.601 video range
    kBgr24 = 2,  // B G R per pixel, full range
};

[[nodiscard]] constexpr int bytes_per_pixel(PixelFormat format) { return format == PixelFormat::kYuyv ? 2 : 3; }
[[nodiscard]] constexpr bool known_pixel_format(std::uint32_t value) { return value == 1 || value == 2; }
[[nodiscard]] constexpr const char* pixel_format_name(PixelFormat format) {
    return format == PixelFormat::kYuyv ? "YUYV" : format == PixelFormat::kBgr24 ? "BGR24" : "?";
}

// A frame borrowed from a camera source: valid until the source's next call.
struct StereoFrameView {
    const std::uint8_t* data = nullptr;
    int width = 0;   // px of the whole side-by-side image (2 x the eye width)
    int height = 0;  // px
    int stride = 0;  // bytes per row
    PixelFormat format = PixelFormat::kBgr24;
    double capture_time = 0.0;   // s, mid-exposure
    std::uint64_t sequence = 0;  // frame number from the source, increasing (gaps = dropped frames)

    [[nodiscard]] int eye_width() const { return width / 2; }
};

// ---- shared memory (POSIX shm_open name from [camera] shm_name) ----
//
// The file is a CameraShmHeader followed at data_offset by slot_count slots of slot_capacity
// bytes. Frames are numbered from 1; frame N lives in slot (N - 1) % slot_count.
// Writer, per frame N: slot.sequence = 2N - 1 (odd: being written), fields and pixels,
// slot.sequence = 2N (release), then published = N (release).
// Reader: n = published (acquire), reads slot (n - 1) % slot_count; the frame is intact if
// slot.sequence == 2n both before and after the reader used the pixels (a seqlock).
// Lock-step: after using frame n the reader stores acknowledged = n (release); a deterministic
// simulator waits for acknowledged >= N before rendering frame N + 1 (it never overwrites a
// frame in use then). The reader always acknowledges; only the writer decides to wait.
inline constexpr std::uint32_t kCameraShmMagic = 0x4d414350u;  // "PCAM"
inline constexpr std::uint32_t kCameraShmVersion = 1;
inline constexpr int kCameraShmMaxSlots = 4;

struct CameraShmSlot {
    std::atomic<std::uint64_t> sequence;  // seqlock word, see above
    double capture_time;
    std::uint32_t width;
    std::uint32_t height;
    std::uint32_t stride;
    std::uint32_t format;  // PixelFormat
    std::uint64_t bytes;   // height * stride
};

struct CameraShmHeader {
    std::uint32_t magic;
    std::uint32_t version;
    std::uint32_t slot_count;                 // 1..kCameraShmMaxSlots
    std::uint32_t header_bytes;               // sizeof(CameraShmHeader), a layout check
    std::uint64_t slot_capacity;              // bytes per slot
    std::uint64_t data_offset;                // bytes from the start of the mapping to slot 0
    std::atomic<std::uint64_t> published;     // newest complete frame, 0 = none yet
    std::atomic<std::uint64_t> acknowledged;  // newest frame the reader has finished with
    CameraShmSlot slots[kCameraShmMaxSlots];
};

static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "shm counters must be lock-free");
static_assert(sizeof(std::atomic<std::uint64_t>) == 8, "shm layout");

[[nodiscard]] constexpr std::uint64_t camera_shm_bytes(std::uint64_t data_offset, std::uint32_t slots,
                                                       std::uint64_t slot_capacity) {
    return data_offset + slots * slot_capacity;
}
inline constexpr std::uint64_t kCameraShmDataOffset = 4096;  // page-aligned pixels
static_assert(sizeof(CameraShmHeader) <= kCameraShmDataOffset, "shm header fits before the pixels");

// The reader's checks of what another process wrote. The writer may be buggy or hostile, so the
// reader copies each value once (the shared bytes can change under it), checks the copy and uses
// only the copy.
struct CameraShmLayout {
    std::uint32_t slot_count = 0;
    std::uint64_t slot_capacity = 0;
    std::uint64_t data_offset = 0;
};
// A segment of this version whose every slot lies inside the `mapped_bytes` mapping; false
// leaves `layout` unspecified. Sizes are compared by division: no product can wrap.
[[nodiscard]] bool read_camera_shm_layout(const CameraShmHeader& h, std::uint64_t mapped_bytes,
                                          CameraShmLayout& layout);

struct CameraShmFrameInfo {
    double capture_time = 0.0;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t stride = 0;
    std::uint32_t format = 0;
    std::uint64_t bytes = 0;
};
// One copy of a slot's fields (read between the two seqlock loads).
[[nodiscard]] CameraShmFrameInfo read_camera_shm_frame(const CameraShmSlot& slot);
// A frame a StereoFrameView can describe: a known format, an even non-zero width whose rows fit
// in the stride, every row inside the slot, sizes that fit an int, a finite timestamp.
[[nodiscard]] bool camera_shm_frame_valid(const CameraShmFrameInfo& f, std::uint64_t slot_capacity);

// ---- the recording file ----
//
//   RecordingHeader (48 bytes), then frames until end of file, each a RecordingFrame (24 bytes)
//   followed by `bytes` pixel bytes (height * stride of the header). A file cut short inside a
//   frame is reported as corrupt at that frame.
inline constexpr char kRecordingMagic[8] = {'P', 'A', 'R', 'R', 'Y', 'R', 'E', 'C'};
inline constexpr std::uint32_t kRecordingVersion = 1;
inline constexpr std::uint32_t kRecordingFrameMagic = 0x4d415246u;  // "FRAM"

struct RecordingHeader {
    char magic[8];
    std::uint32_t version;
    std::uint32_t format;  // PixelFormat
    std::uint32_t width;   // whole side-by-side image, px
    std::uint32_t height;
    std::uint32_t stride;  // bytes per row
    std::uint32_t reserved;
    double fps;       // nominal; the frames' own timestamps rule
    double exposure;  // s, what the frames were exposed with (informative)
};
static_assert(sizeof(RecordingHeader) == 48, "recording header layout");

struct RecordingFrame {
    std::uint32_t magic;  // kRecordingFrameMagic
    std::uint32_t bytes;  // pixel bytes that follow
    std::uint64_t sequence;
    double capture_time;  // s
};
static_assert(sizeof(RecordingFrame) == 24, "recording frame layout");

// The header of a recording of frames of this shape, as every writer starts its file.
[[nodiscard]] RecordingHeader recording_header(PixelFormat format, std::uint32_t width, std::uint32_t height,
                                               std::uint32_t stride, double fps, double exposure);

}  // namespace parry
