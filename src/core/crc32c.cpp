// CRC-32C of include/parry/crc32c.hpp: slicing-by-8 with a byte-wise tail.
#include "parry/crc32c.hpp"

#include <bit>
#include <cstring>

namespace parry {

namespace {

// Slicing-by-8: table k advances a byte that is followed by k zero bytes.
constexpr std::array<std::array<std::uint32_t, 256>, 8> make_crc32c_slices() {
    std::array<std::array<std::uint32_t, 256>, 8> slices{};
    slices[0] = make_crc32c_table();
    for (std::size_t k = 1; k < 8; ++k) {
        for (std::size_t i = 0; i < 256; ++i) {
            const std::uint32_t prev = slices[k - 1][i];
            slices[k][i] = (prev >> 8) ^ slices[0][prev & 0xFFu];
        }
    }
    return slices;
}

constexpr std::array<std::array<std::uint32_t, 256>, 8> kCrc32cSlices = make_crc32c_slices();

constexpr std::uint32_t crc32c_of_literal(const char* text) {
    std::uint32_t state = kCrc32cInit;
    for (; *text != '\0'; ++text) {
        state = (state >> 8) ^ kCrc32cTable[(state ^ static_cast<unsigned char>(*text)) & 0xFFu];
    }
    return crc32c_final(state);
}

}  // namespace

static_assert(crc32c_of_literal("123456789") == 0xE3069283u, "CRC-32C check value");

std::uint32_t crc32c_update(std::uint32_t state, const unsigned char* data, std::size_t size) {
    std::size_t i = 0;
    if constexpr (std::endian::native == std::endian::little) {
        const auto& t = kCrc32cSlices;
        for (; i + 8 <= size; i += 8) {
            std::uint32_t lo;
            std::uint32_t hi;
            std::memcpy(&lo, data + i, 4);
            std::memcpy(&hi, data + i + 4, 4);
            lo ^= state;
            state = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
                    t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
        }
    }
    for (; i < size; ++i) {
        state = (state >> 8) ^ kCrc32cTable[(state ^ data[i]) & 0xFFu];
    }
    return state;
}

std::uint32_t crc32c(const void* data, std::size_t size) {
    return crc32c_final(crc32c_update(kCrc32cInit, static_cast<const unsigned char*>(data), size));
}

}  // namespace parry
