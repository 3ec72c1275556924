#pragma once
// CRC-32C (Castagnoli): reflected polynomial 0x82F63B78, initial value and final XOR 0xFFFFFFFF.
// Table-driven: constexpr tables, slicing-by-8 (8 bytes per step) with a byte-wise tail
// (src/core/crc32c.cpp). Check value: "123456789" -> 0xE3069283. Firmware-grade: no allocation.
#include <array>
#include <cstddef>
#include <cstdint>

namespace parry {

inline constexpr std::uint32_t kCrc32cPolynomial = 0x82F63B78u;  // reflected 0x1EDC6F41

[[nodiscard]] constexpr std::array<std::uint32_t, 256> make_crc32c_table() {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
        std::uint32_t c = i;
        for (int bit = 0; bit < 8; ++bit) c = (c & 1u) != 0 ? (c >> 1) ^ kCrc32cPolynomial : c >> 1;
        table[i] = c;
    }
    return table;
}

inline constexpr std::array<std::uint32_t, 256> kCrc32cTable = make_crc32c_table();

// Streaming form: start from kCrc32cInit, feed any number of chunks, finish with crc32c_final.
inline constexpr std::uint32_t kCrc32cInit = 0xFFFFFFFFu;

[[nodiscard]] std::uint32_t crc32c_update(std::uint32_t state, const unsigned char* data, std::size_t size);

[[nodiscard]] constexpr std::uint32_t crc32c_final(std::uint32_t state) { return state ^ 0xFFFFFFFFu; }

[[nodiscard]] std::uint32_t crc32c(const void* data, std::size_t size);

}  // namespace parry
