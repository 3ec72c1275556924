// The camera shared memory as parryd's ShmSource checks it, on an arbitrary mapping (the input is
// the whole segment, header and pixels: the writer is another process). A layout and a frame the
// checks accept must describe pixels inside the mapping: every row of every accepted frame is
// read here, so an accepted frame reaching past the mapping is an ASan report.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>

#include "parry/camera_frame.hpp"

// Where the reads go, so the optimiser keeps them (and ASan checks them).
volatile unsigned fuzz_sink;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < sizeof(parry::CameraShmHeader)) return 0;  // ShmSource refuses these before mapping
    // The mapping is page-aligned; the header holds atomics: copy to storage aligned for it.
    auto* mapping =
        static_cast<std::uint8_t*>(::operator new (size, std::align_val_t{alignof(parry::CameraShmHeader)}));
    std::memcpy(mapping, data, size);
    const auto& header = *reinterpret_cast<const parry::CameraShmHeader*>(mapping);
    parry::CameraShmLayout layout;
    if (parry::read_camera_shm_layout(header, size, layout)) {
        unsigned sum = 0;
        for (std::uint32_t s = 0; s < layout.slot_count; ++s) {
            const parry::CameraShmFrameInfo frame = parry::read_camera_shm_frame(header.slots[s]);
            if (!parry::camera_shm_frame_valid(frame, layout.slot_capacity)) continue;
            const std::uint8_t* pixels = mapping + layout.data_offset + s * layout.slot_capacity;
            const std::size_t row_bytes =
                frame.width *
                static_cast<std::size_t>(parry::bytes_per_pixel(static_cast<parry::PixelFormat>(frame.format)));
            for (std::uint32_t y = 0; y < frame.height; ++y) {
                const std::uint8_t* row = pixels + static_cast<std::size_t>(y) * frame.stride;
                sum += row[0] + row[row_bytes - 1];
            }
        }
        fuzz_sink = sum;
    }
    ::operator delete (mapping, std::align_val_t{alignof(parry::CameraShmHeader)});
    return 0;
}
