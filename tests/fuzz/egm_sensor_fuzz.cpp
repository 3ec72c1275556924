// The simulated robot controller's EGM decoder (EgmSensor datagrams from parryd, or from anything
// else that reaches the simulator's port), and the round trip through the firmware's encoder: a
// decoded message re-encodes to bytes that decode and re-encode to the same bytes.
// fuzz-dict: tests/fuzz/egm.dict
// fuzz-sources: tools/sim/egm_robot_codec.cpp
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "parry/egm_codec.hpp"
#include "sim/egm_robot_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    parry::EgmSensor sensor;
    if (parry::sim::decode_egm_sensor(data, size, sensor) != parry::EgmDecodeStatus::kOk) return 0;
    static unsigned char first[4096];
    static unsigned char second[4096];
    std::size_t first_size = 0;
    std::size_t second_size = 0;
    if (parry::encode_egm_sensor(sensor, first, sizeof first, first_size) != parry::EgmEncodeStatus::kOk) return 0;
    parry::EgmSensor again;
    if (parry::sim::decode_egm_sensor(first, first_size, again) != parry::EgmDecodeStatus::kOk ||
        parry::encode_egm_sensor(again, second, sizeof second, second_size) != parry::EgmEncodeStatus::kOk ||
        first_size != second_size || std::memcmp(first, second, first_size) != 0) {
        std::abort();  // the encoder wrote something its own peer reads differently
    }
    return 0;
}
