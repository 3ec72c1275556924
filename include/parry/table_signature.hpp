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
#include <openssl/types.h>

#include <cstddef>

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
    ~TablePublicKey() override;
    TablePublicKey(const TablePublicKey&) = delete;
    TablePublicKey& operator=(const TablePublicKey&) = delete;

    // Loads an Ed25519 public key in PEM ("BEGIN PUBLIC KEY"). false with `error` = "<path>:
    // <what is wrong>" for an unreadable, empty, oversized or malformed file, a private key (the
    // box must hold only the public one) or a key of another algorithm.
    [[nodiscard]] bool load(const char* path, ErrorText& error);

    // The same from the file's bytes; `name` is the file the errors name.
    [[nodiscard]] bool load_pem(const char* text, std::size_t length, const char* name, ErrorText& error);

    [[nodiscard]] bool loaded() const { return key_ != nullptr; }
    [[nodiscard]] const char* path() const { return path_; }

    // true iff `signature` is this key's Ed25519 signature of data[0, size).
    [[nodiscard]] bool verify(const unsigned char* data, std::size_t size,
                              const unsigned char (&signature)[kEd25519SignatureBytes]) const;

    // Reads `<path>.sig` and verifies it against the table's bytes.
    [[nodiscard]] LoadStatus authenticate(const char* path, const unsigned char* data, std::size_t size,
                                          ErrorText& error) const override;

private:
    EVP_PKEY* key_ = nullptr;
    char path_[kSlotPathCapacity] = {};
};

}  // namespace parry
