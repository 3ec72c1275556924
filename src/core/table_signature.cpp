#include "parry/table_signature.hpp"

namespace parry {

bool signature_file_path(const char* table_path, char* out, std::size_t capacity) {
    const int n = std::snprintf(out, capacity, "%s%s", table_path, kSignatureSuffix);
    return n > 0 && static_cast<std::size_t>(n) < capacity;
}

void format_signature_file(const unsigned char (&signature)[kEd25519SignatureBytes], char (&out)[kSignatureFileBytes]) {
    constexpr char kHex[] = "0123456789abcdef";
    std::size_t at = 0;
    for (std::size_t i = 0; i + 1 < sizeof kSignaturePrefix; ++i) out[at++] = kSignaturePrefix[i];
    for (const unsigned char byte : signature) {
        out[at++] = kHex[byte >> 4];
        out[at++] = kHex[byte & 0x0Fu];
    }
    out[at] = '\n';
}

bool parse_signature_file(const char* text, std::size_t size, unsigned char (&signature)[kEd25519SignatureBytes]) {
    constexpr std::size_t kPrefix = sizeof kSignaturePrefix - 1;
    if (size != kSignatureFileBytes || std::memcmp(text, kSignaturePrefix, kPrefix) != 0 || text[size - 1] != '\n') {
        return false;
    }
    const auto nibble = [](char c) {
        if (c >= '0' && c <= '9') return c - '0';
        if (c >= 'a' && c <= 'f') return c - 'a' + 10;
        return -1;
    };
    for (std::size_t i = 0; i < kEd25519SignatureBytes; ++i) {
        const int high = nibble(text[kPrefix + 2 * i]);
        const int low = nibble(text[kPrefix + 2 * i + 1]);
        if (high < 0 || low < 0) return false;
        signature[i] = static_cast<unsigned char>(high << 4 | low);
    }
    return true;
}

}  // namespace parry

namespace parry::detail {

long read_small_file(const char* path, char* buffer, std::size_t capacity) {
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return -1;
    std::size_t got = 0;
    char extra = 0;
    for (;;) {
        char* into = got < capacity ? buffer + got : &extra;
        const std::size_t room = got < capacity ? capacity - got : 1;
        const ssize_t n = ::read(fd, into, room);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const int saved = errno;
            ::close(fd);
            errno = saved;
            return -1;
        }
        if (n == 0) break;
        got += static_cast<std::size_t>(n);
        if (got > capacity) break;
    }
    ::close(fd);
    return static_cast<long>(got);
}

const char* openssl_reason(char* buffer, std::size_t capacity, const char* fallback) {
    const unsigned long code = ERR_peek_last_error();
    ERR_clear_error();
    if (code == 0) return fallback;
    const char* reason = ERR_reason_error_string(code);
    std::snprintf(buffer, capacity, "%s", reason != nullptr ? reason : fallback);
    return buffer;
}

}  // namespace parry::detail
