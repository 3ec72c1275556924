#pragma once
// Table authenticity: an Ed25519 signature over a table file's exact bytes, kept in a detached
// file next to it (tables/FORMAT.md, "Signature"), checked by parryd at load and by parry-flash.
//
// Why Ed25519 and not HMAC-SHA-256: with HMAC the box would have to hold the same secret that
// makes tables, so whoever gets into one box could forge tables for every cell sharing that key.
// With a signature the private key never leaves the build host (`parry-table keygen`/`sign`);
// the box holds only the public key, which can verify but not sign, so a compromised box cannot
// forge a table. The signature covers every byte of the file, the header with its cell_hash
// included, so a signed table for another cell still fails the cell-hash check.
//
// The signature file `<table>.sig` is one line of text, exactly kSignatureFileBytes bytes:
//   "ed25519 " + 128 lowercase hex digits (the 64-byte signature) + "\n"
//
// Firmware use: load the key (TablePublicKey::load) and verify at start-up only, never on a
// real-time thread: OpenSSL allocates while it parses and verifies. Errors are values with an
// ErrorText naming the file and what is wrong.
#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>

#include "parry/error_text.hpp"
#include "parry/table_loader.hpp"

namespace parry {

inline constexpr std::size_t kEd25519SignatureBytes = 64;
inline constexpr char kSignatureSuffix[] = ".sig";
inline constexpr char kSignaturePrefix[] = "ed25519 ";
inline constexpr std::size_t kSignatureFileBytes = (sizeof kSignaturePrefix - 1) + 2 * kEd25519SignatureBytes + 1;
// A PEM public key of any common algorithm is far below this; a bigger file is not a key.
inline constexpr std::size_t kMaxKeyFileBytes = 16384;
inline constexpr std::size_t kSignaturePathCapacity = kSlotPathCapacity + sizeof kSignatureSuffix;

// "<table_path>.sig"; false if it does not fit.
[[nodiscard]] bool signature_file_path(const char* table_path, char* out, std::size_t capacity);

// The signature file's text for `signature`, not NUL-terminated.
void format_signature_file(const unsigned char (&signature)[kEd25519SignatureBytes], char (&out)[kSignatureFileBytes]);

// The inverse of format_signature_file: false unless `text` is exactly such a line.
[[nodiscard]] bool parse_signature_file(const char* text, std::size_t size,
                                        unsigned char (&signature)[kEd25519SignatureBytes]);

namespace detail {

// Reads at most `capacity` bytes of `path`; -1 with errno set if it cannot, capacity + 1 if the
// file holds more.
long read_small_file(const char* path, char* buffer, std::size_t capacity);

// OpenSSL's reason for the last failure (its error queue), or `fallback`.
const char* openssl_reason(char* buffer, std::size_t capacity, const char* fallback);

}  // namespace detail

// The box's public key ([table] public_key). Verifies `<table>.sig` against the table's bytes.
class TablePublicKey final : public TableAuthenticator {
public:
    TablePublicKey() = default;
    ~TablePublicKey() override { EVP_PKEY_free(key_); }
    TablePublicKey(const TablePublicKey&) = delete;
    TablePublicKey& operator=(const TablePublicKey&) = delete;

    // Loads an Ed25519 public key in PEM ("BEGIN PUBLIC KEY"). false with `error` = "<path>:
    // <what is wrong>" for an unreadable, empty, oversized or malformed file, a private key (the
    // box must hold only the public one) or a key of another algorithm.
    [[nodiscard]] bool load(const char* path, ErrorText& error) {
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

    // The same from the file's bytes; `name` is the file the errors name.
    [[nodiscard]] bool load_pem(const char* text, std::size_t length, const char* name, ErrorText& error) {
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

    [[nodiscard]] bool loaded() const { return key_ != nullptr; }
    [[nodiscard]] const char* path() const { return path_; }

    // true iff `signature` is this key's Ed25519 signature of data[0, size).
    [[nodiscard]] bool verify(const unsigned char* data, std::size_t size,
                              const unsigned char (&signature)[kEd25519SignatureBytes]) const {
        if (key_ == nullptr) return false;
        EVP_MD_CTX* context = EVP_MD_CTX_new();
        const bool ok = context != nullptr && EVP_DigestVerifyInit(context, nullptr, nullptr, nullptr, key_) == 1 &&
                        EVP_DigestVerify(context, signature, sizeof signature, data, size) == 1;
        EVP_MD_CTX_free(context);
        ERR_clear_error();
        return ok;
    }

    // Reads `<path>.sig` and verifies it against the table's bytes.
    [[nodiscard]] LoadStatus authenticate(const char* path, const unsigned char* data, std::size_t size,
                                          ErrorText& error) const override {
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

private:
    EVP_PKEY* key_ = nullptr;
    char path_[kSlotPathCapacity] = {};

    static bool contains(const char* text, std::size_t size, const char* needle) {
        const std::size_t n = std::strlen(needle);
        for (std::size_t i = 0; i + n <= size; ++i) {
            if (std::memcmp(text + i, needle, n) == 0) return true;
        }
        return false;
    }
};

}  // namespace parry
