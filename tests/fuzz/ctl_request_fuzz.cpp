// parryd's reading of a parryctl request datagram: any local client can send any bytes to the
// socket, of any length.
#include <cstddef>
#include <cstdint>

#include "parry/ctl_protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    parry::ctl::Request request{};
    (void)parry::ctl::parse_request(data, size, request);
    return 0;
}
