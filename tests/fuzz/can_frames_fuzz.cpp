// The CAN frame decoders on arbitrary frames (what a SocketCAN read() hands parryd: a struct
// can_frame whose every byte the bus controls), and the round trip: a frame a decoder accepts
// re-encodes to the same identifier, length and data bytes.
#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "parry/can_frames.hpp"

namespace {

bool same_frame(const can_frame& a, const can_frame& b) {
    return a.can_id == b.can_id && a.len == b.len && std::memcmp(a.data, b.data, a.len) == 0;
}

template <typename Message>
void decode_and_reencode(const can_frame& frame) {
    Message message;
    if (parry::can::decode(frame, message) != parry::can::DecodeStatus::kOk) return;
    can_frame again{};
    if (parry::can::encode(message, again) != parry::can::EncodeStatus::kOk || !same_frame(frame, again)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    can_frame frame{};
    std::memcpy(&frame, data, size < sizeof frame ? size : sizeof frame);
    decode_and_reencode<parry::can::Command>(frame);
    decode_and_reencode<parry::can::Status>(frame);
    decode_and_reencode<parry::can::ThrowResult>(frame);
    // The counter supervision sees every byte value as a counter.
    parry::can::CounterMonitor monitor;
    for (std::size_t i = sizeof frame; i < size; ++i) (void)monitor.observe(data[i]);
    return 0;
}
