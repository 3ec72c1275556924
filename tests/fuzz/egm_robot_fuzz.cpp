// parryd's EGM decoder on arbitrary bytes: the EgmRobot datagrams that arrive on its UDP port.
// Any status is fine; a crash, an out-of-bounds access or undefined behaviour is not.
// fuzz-dict: tests/fuzz/egm.dict
#include <cstddef>
#include <cstdint>

#include "parry/egm_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    parry::EgmRobot robot;
    (void)parry::decode_egm_robot(data, size, robot);
    return 0;
}
