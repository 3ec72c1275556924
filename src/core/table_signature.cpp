// Table signatures, include/parry/table_signature.hpp: the signature file, the public key,
// verification.
#include "parry/table_signature.hpp"

#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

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

namespace parry {

namespace {

bool contains(const char* text, std::size_t size, const char* needle) {
    const std::size_t n = std::strlen(needle);
    for (std::size_t i = 0; i + n <= size; ++i) {
        if (std::memcmp(text + i, needle, n) == 0) return true;
    }
    return false;
}

}  // namespace

TablePublicKey::~TablePublicKey() { EVP_PKEY_free(key_); }

bool TablePublicKey::load(const char* path, ErrorText& error) {
    char text[kMaxKeyFileBytes];
    const long size = detail::read_small_file(path, text, sizeof text);
    if (size < 0) {
        error.set("%s: cannot read the public key: %s", path, std::strerror(errno));
        return false;
    }
    if (size == 0) {
        error.set("%s: empty, expected an Ed25519 public key in PEM (parry-table keygen writes one)", path);
        return false;
    }
    if (static_cast<std::size_t>(size) > sizeof text) {
        error.set("%s: more than %zu bytes, not a PEM public key", path, sizeof text);
        return false;
    }
    return load_pem(text, static_cast<std::size_t>(size), path, error);
}

bool TablePublicKey::load_pem(const char* text, std::size_t length, const char* name, ErrorText& error) {
    if (length == 0 || length > kMaxKeyFileBytes) {
        error.set("%s: %zu bytes, not a PEM public key", name, length);
        return false;
    }
    if (contains(text, length, "PRIVATE KEY-----")) {
        error.set(
            "%s: holds a private key; the box gets only the public key (parry-table keygen writes "
            "table-signing.pub.pem), the private one stays on the build host",
            name);
        return false;
    }
    BIO* bio = BIO_new_mem_buf(text, static_cast<int>(length));
    EVP_PKEY* key = bio != nullptr ? PEM_read_bio_PUBKEY(bio, nullptr, nullptr, nullptr) : nullptr;
    BIO_free(bio);
    char reason[128];
    if (key == nullptr) {
        error.set("%s: not a PEM public key (expected a BEGIN PUBLIC KEY block; OpenSSL: %s)", name,
                  detail::openssl_reason(reason, sizeof reason, "no key found"));
        return false;
    }
    if (EVP_PKEY_get_base_id(key) != EVP_PKEY_ED25519) {
        const char* algorithm = EVP_PKEY_get0_type_name(key);
        error.set("%s: key type %s; table signatures need an Ed25519 key", name,
                  algorithm != nullptr ? algorithm : "unknown");
        EVP_PKEY_free(key);
        return false;
    }
    EVP_PKEY_free(key_);
    key_ = key;
    std::snprintf(path_, sizeof path_, "%s", name);
    return true;
}

bool TablePublicKey::verify(const unsigned char* data, std::size_t size,
                            const unsigned char (&signature)[kEd25519SignatureBytes]) const {
    if (key_ == nullptr) return false;
    EVP_MD_CTX* context = EVP_MD_CTX_new();
    const bool ok = context != nullptr && EVP_DigestVerifyInit(context, nullptr, nullptr, nullptr, key_) == 1 &&
                    EVP_DigestVerify(context, signature, sizeof signature, data, size) == 1;
    EVP_MD_CTX_free(context);
    ERR_clear_error();
    return ok;
}

LoadStatus TablePublicKey::authenticate(const char* path, const unsigned char* data, std::size_t size,
                                        ErrorText& error) const {
    char sig_path[kSignaturePathCapacity];
    if (!signature_file_path(path, sig_path, sizeof sig_path)) {
        error.set("%s: bad signature: signature path too long", path);
        return LoadStatus::kBadSignature;
    }
    char text[kSignatureFileBytes + 1];
    const long got = detail::read_small_file(sig_path, text, sizeof text);
    if (got < 0 && errno == ENOENT) {
        error.set(
            "%s: unsigned: no signature file %s, and tables must be signed with the key %s "
            "(parry-table sign)",
            path, sig_path, path_);
        return LoadStatus::kUnsigned;
    }
    if (got < 0) {
        error.set("%s: bad signature: cannot read %s: %s", path, sig_path, std::strerror(errno));
        return LoadStatus::kBadSignature;
    }
    unsigned char signature[kEd25519SignatureBytes];
    if (!parse_signature_file(text, static_cast<std::size_t>(got), signature)) {
        error.set("%s: bad signature: %s is malformed (%ld bytes; expected one line \"ed25519 <128 hex>\")", path,
                  sig_path, got);
        return LoadStatus::kBadSignature;
    }
    if (!verify(data, size, signature)) {
        error.set(
            "%s: bad signature: %s does not verify with the public key %s (table changed after signing, "
            "or signed with another key)",
            path, sig_path, path_);
        return LoadStatus::kBadSignature;
    }
    return LoadStatus::kOk;
}

}  // namespace parry
